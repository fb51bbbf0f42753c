"""Benchmark of the single-channel propagator against two plainly written baselines.

    python benchmarks/bench_schuler.py [--quick]

Measures, in one run on this machine:

1. one 24 h propagation at 1 s steps (86,400 steps): first call (compile) and warm call;
2. 10,000 bias sets over 8 h at 60 s steps, ``jax.vmap`` and native batched fields (warm);
3. the accuracy of each method against the closed form at the same step.

Baselines: a NumPy Python-loop explicit Euler integrator, and ``scipy.integrate.solve_ivp``
(RK45, rtol 1e-10). For the 10,000-set case the baselines run a subset and are extrapolated
linearly (they are per-sample loops).
"""

from __future__ import annotations

import argparse
import datetime
import math
import os
import platform
import statistics
import time

import jax
import numpy as np
from scipy.integrate import solve_ivp

import inspro
from inspro import WGS84, schuler, units

LAT = 45 * units.DEG
SOURCES = dict(
    psi0=10 * units.ARCSEC,
    eps_a=50 * units.MICRO_G,
    eps_g=0.01 * units.DEG_PER_HOUR,
    eps_gz=0.01 * units.DEG_PER_HOUR,
)


def _system():
    a, b = (np.asarray(m) for m in schuler.system_matrices(LAT))
    return a, b


def euler_loop(errors: dict, t: np.ndarray) -> np.ndarray:
    """Baseline 1: explicit Euler in a Python loop (the MATLAB-script way)."""
    a, b = _system()
    u = np.array([errors.get("eps_a", 0.0), errors.get("eps_g", 0.0), errors.get("eps_gz", 0.0)])
    x = np.array([0.0, errors.get("v0", 0.0), errors.get("psi0", 0.0), errors.get("psi_z0", 0.0)])
    bu = b @ u
    out = np.empty(t.size)
    out[0] = x[0]
    for k in range(1, t.size):
        x = x + (t[k] - t[k - 1]) * (a @ x + bu)
        out[k] = x[0]
    return out


def scipy_ivp(errors: dict, t: np.ndarray) -> np.ndarray:
    """Baseline 2: adaptive RK45 (solve_ivp), rtol 1e-10, output on the grid."""
    a, b = _system()
    u = np.array([errors.get("eps_a", 0.0), errors.get("eps_g", 0.0), errors.get("eps_gz", 0.0)])
    x0 = np.array([0.0, errors.get("v0", 0.0), errors.get("psi0", 0.0), errors.get("psi_z0", 0.0)])
    bu = b @ u
    scale = np.array([1.0, 1e-3, 1e-9, 1e-9])
    sol = solve_ivp(
        lambda _t, x: a @ x + bu, (t[0], t[-1]), x0, t_eval=t, rtol=1e-10, atol=1e-12 * scale
    )
    return sol.y[0]


def timed(fn, repeat: int) -> float:
    """Median wall time [s] of ``repeat`` calls."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def rel_error(x, ref) -> float:
    return float(np.max(np.abs(np.asarray(x) - ref)) / np.max(np.abs(ref)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--quick", action="store_true", help="fewer repetitions and baseline samples"
    )
    args = parser.parse_args()
    rep = 5 if args.quick else 20

    print(f"inspro {inspro.__version__} benchmark, {datetime.date.today().isoformat()}")
    print(
        f"machine: {platform.machine()}, {os.cpu_count()} cores, {platform.python_implementation()} "
        f"{platform.python_version()}, jax {jax.__version__} on {jax.default_backend()}"
    )
    print()

    # 1. one 24 h propagation at 1 s
    t24 = np.arange(0.0, 86400.0 + 0.5, 1.0)
    errors = schuler.ChannelErrors(**SOURCES)
    ref24 = np.asarray(schuler.closed_form(errors, t24, LAT).position)
    t0 = time.perf_counter()
    schuler.propagate(errors, t24, LAT).position.block_until_ready()
    first = time.perf_counter() - t0
    warm = timed(lambda: schuler.propagate(errors, t24, LAT).position.block_until_ready(), rep * 5)
    acc_inspro = rel_error(schuler.propagate(errors, t24, LAT).position, ref24)
    euler_t = timed(lambda: euler_loop(SOURCES, t24), 1 if args.quick else 3)
    acc_euler = rel_error(euler_loop(SOURCES, t24), ref24)
    ivp_t = timed(lambda: scipy_ivp(SOURCES, t24), 1 if args.quick else 3)
    acc_ivp = rel_error(scipy_ivp(SOURCES, t24), ref24)

    print("1) one 24 h propagation, 1 s steps (86,400 steps), 45 deg N, four sources")
    print(f"   {'method':34s} {'time':>12s} {'ratio':>9s} {'rel. error vs closed form':>27s}")
    print(
        f"   {'inspro.schuler.propagate (warm)':34s} {warm * 1e3:9.2f} ms {'1':>9s} {acc_inspro:27.1e}"
    )
    print(f"   {'  first call (trace + compile)':34s} {first:10.2f} s")
    print(
        f"   {'NumPy Euler loop':34s} {euler_t * 1e3:9.1f} ms {euler_t / warm:8.0f}x {acc_euler:27.1e}"
    )
    print(
        f"   {'scipy solve_ivp RK45 rtol 1e-10':34s} {ivp_t * 1e3:9.1f} ms {ivp_t / warm:8.0f}x {acc_ivp:27.1e}"
    )
    print("   targets: warm <= 5 ms, first call <= 2 s")
    print()

    # 2. 10,000 bias sets, 8 h at 60 s
    n = 10_000
    rng = np.random.default_rng(0)
    batch = schuler.ChannelErrors(
        **{
            s: rng.normal(0.0, SOURCES[s], n) if s in SOURCES else np.zeros(n)
            for s in schuler.SOURCES
        }
    )
    t8 = np.arange(0.0, 8 * units.HOUR + 1, 60.0)
    ref8 = np.asarray(schuler.closed_form(batch, t8, LAT).position)
    vm = jax.jit(jax.vmap(lambda e: schuler.propagate(e, t8, LAT).position))
    vm(batch).block_until_ready()
    vm_t = timed(lambda: vm(batch).block_until_ready(), rep)
    schuler.propagate(batch, t8, LAT).position.block_until_ready()
    nat_t = timed(lambda: schuler.propagate(batch, t8, LAT).position.block_until_ready(), rep)
    acc_vm = rel_error(vm(batch), ref8)
    sub = 20 if args.quick else 50
    rows = [{s: float(getattr(batch, s)[i]) for s in SOURCES} for i in range(sub)]
    t0 = time.perf_counter()
    euler8 = np.array([euler_loop(r, t8) for r in rows])
    euler8_t = (time.perf_counter() - t0) * n / sub
    t0 = time.perf_counter()
    ivp8 = np.array([scipy_ivp(r, t8) for r in rows])
    ivp8_t = (time.perf_counter() - t0) * n / sub
    print(f"2) {n:,} bias sets, 8 h at 60 s ({t8.size} points each)")
    print(f"   {'method':34s} {'time':>12s} {'ratio':>9s} {'rel. error vs closed form':>27s}")
    print(
        f"   {'jax.vmap(propagate), jit (warm)':34s} {vm_t * 1e3:9.1f} ms {'1':>9s} {acc_vm:27.1e}"
    )
    print(f"   {'propagate, batched, all 4 fields':34s} {nat_t * 1e3:9.1f} ms {nat_t / vm_t:8.2f}x")
    print(
        f"   {f'NumPy Euler loop (from {sub} sets)':34s} {euler8_t:10.2f} s  {euler8_t / vm_t:8.0f}x "
        f"{rel_error(euler8, ref8[:sub]):27.1e}"
    )
    print(
        f"   {f'solve_ivp RK45 (from {sub} sets)':34s} {ivp8_t:10.2f} s  {ivp8_t / vm_t:8.0f}x "
        f"{rel_error(ivp8, ref8[:sub]):27.1e}"
    )
    print("   target: <= 0.5 s warm")
    print()

    # 3. step independence (exact discretisation) vs Euler's step dependence
    print("3) accuracy against the closed form at the same step (24 h, position)")
    print(f"   {'step':>6s} {'inspro':>10s} {'Euler':>10s}")
    for step in (1.0, 60.0, 600.0):
        tt = np.arange(0.0, 86400.0 + step / 2, step)
        ref = np.asarray(schuler.closed_form(errors, tt, LAT).position)
        a = rel_error(schuler.propagate(errors, tt, LAT).position, ref)
        e = rel_error(euler_loop(SOURCES, tt), ref)
        print(f"   {step:5.0f}s {a:10.1e} {e:10.1e}")
    print(f"\nSchuler period {WGS84.schuler_period / 60:.2f} min; {math.degrees(LAT):.0f} deg N")


if __name__ == "__main__":
    main()
