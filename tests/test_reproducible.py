"""Same seed, same numbers, on any machine.

A fresh clone on an AMD EPYC printed other Monte Carlo numbers than the machine that wrote
the goldens (DRMS 26.18 for 26.2 nmi). The cause, measured: the noise factor L (Q_d = L L^T)
came from an eigen-decomposition, and three identical gyro (accelerometer) axes give Q_d
degenerate eigenvalues whose eigenvectors LAPACK may return in any orthonormal mix; OpenBLAS
picks its kernels by CPU (``OPENBLAS_CORETYPE=Prescott`` or ``Sandybridge`` on one machine
reproduced the change), so the same unit normals were turned into other samples. The factor
is now the Cholesky factor (unique). What is left between CPUs is round-off: the float32
erfinv of the normals rounds 4 % of them 1 ulp differently with and without FMA
(``--xla_cpu_max_isa``), which moves the statistics at ~1e-11 relative.

Checked here without a second machine: the generator's integers against pure-Python
integer arithmetic, its normals against SciPy's float64 erfinv, the factor against its
definition, and small seeded runs in processes on other BLAS kernels and vector ISAs.
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
import textwrap

import jax
import jax.numpy as jnp
import numpy as np
import scipy.special
from conftest import SUITE_XLA_FLAGS

from inspro import _linear, _rng

_MASK = (1 << 64) - 1


def _mix64_python(x: int) -> int:
    x = ((x ^ (x >> 30)) * 0xBF58476D1CE4E5B9) & _MASK
    x = ((x ^ (x >> 27)) * 0x94D049BB133111EB) & _MASK
    return x ^ (x >> 31)


def test_the_generator_is_its_integer_definition_and_its_normals_the_inverse_cdf():
    """The first 10^4 lattice integers equal SplitMix64 written in Python integers (exact:
    no floating point), and the normals equal sqrt(2) erfinv of the lattice points in
    SciPy's float64 to the float32 accuracy of the approximation (2.2e-5 absolute in the
    far tail, measured; 3e-5 allowed)."""
    key = jax.random.PRNGKey(2026)
    n = 10_000
    seed = int(jax.random.bits(key, (), jnp.uint64))
    expected = []
    for i in range(1, n // 2 + 1):
        x = _mix64_python((seed + i * 0x9E3779B97F4A7C15) & _MASK)
        expected += [x >> 40, (x >> 16) & 0xFFFFFF]
    k = np.asarray(_rng.lattice(key, n))
    np.testing.assert_array_equal(k, np.array(expected))
    v = (2.0 * k + 1.0 - 2.0**24) / 2.0**24
    z = np.asarray(_rng.normal(key, (100, 100))).ravel()
    assert z.dtype == np.float64
    np.testing.assert_allclose(z, np.sqrt(2.0) * scipy.special.erfinv(v), rtol=1e-5, atol=3e-5)


def test_the_noise_factor_is_the_unique_cholesky_factor():
    """For a PSD matrix with zero rows (noise-free states) and a degenerate spectrum: L is
    lower triangular with a non-negative diagonal, L L^T = m, the noise-free states get zero
    columns, and it equals NumPy's Cholesky of the noisy block, whatever the eigenbasis."""
    rng = np.random.default_rng(0)
    a = rng.standard_normal((5, 5))
    block = a @ a.T + np.diag([0.0, 0.0, 3.0, 3.0, 3.0])  # PD
    q, _ = np.linalg.qr(rng.standard_normal((3, 3)))
    block[2:, 2:] += q @ np.diag([2.0, 2.0, 2.0]) @ q.T  # a degenerate part
    noisy = [0, 2, 3, 5, 6]
    m = np.zeros((7, 7))
    m[np.ix_(noisy, noisy)] = block
    lf = _linear.psd_factor(m)
    np.testing.assert_allclose(lf @ lf.T, m, rtol=0, atol=1e-13 * np.abs(m).max())
    assert np.all(np.triu(lf, 1) == 0) and np.all(np.diagonal(lf) >= 0)
    np.testing.assert_array_equal(lf[:, [1, 4]], 0.0)
    np.testing.assert_allclose(lf[np.ix_(noisy, noisy)], np.linalg.cholesky(block), atol=1e-13)
    reduced = _linear.psd_factor(m, reduced=True)
    np.testing.assert_array_equal(reduced, lf[:, noisy])
    # the same factor in JAX, batched; scale-free (D m D has the factor D L)
    d = np.array([1e3, 1.0, 1e-6, 1.0, 1.0, 1e-4, 10.0])
    batched = np.asarray(jax.vmap(_linear.cholesky_factor)(jnp.stack([m, d[:, None] * m * d])))
    np.testing.assert_allclose(batched[0], lf, atol=1e-13)
    np.testing.assert_allclose(batched[1], d[:, None] * lf, rtol=1e-12, atol=1e-300)


_RUNS = textwrap.dedent(
    """
    import json, jax, numpy as np
    from inspro import aided, montecarlo, sensors, units
    imu = sensors.IMUSpec.from_datasheet(
        gyro_bias="20 deg/h", gyro_instability="5 deg/h", gyro_correlation_time="300 s",
        arw="0.3 deg/sqrt(h)", accel_bias="2000 ug",
        accel_instability="100 ug", accel_correlation_time="300 s",
        vrw="0.1 m/s/sqrt(h)")
    mc = montecarlo.monte_carlo(jax.random.PRNGKey(7), imu, np.arange(0.0, 65.0),
                                45 * units.DEG, n_samples=512)
    am = aided.aided_monte_carlo(
        jax.random.PRNGKey(9), imu, 0.7, n_samples=200, duration=40.0,
        measurements=[aided.GNSSPosition(sigma=2.0, rate=1.0, outages=[(20.0, 40.0)])],
        initial=aided.InitialUncertainty(attitude=1e-3, velocity=0.1))
    print(json.dumps({
        "drms": mc.drms.tolist(), "cep50": mc.cep50.tolist(), "r95": mc.r95.tolist(),
        "aided_P": np.asarray(am.P[:, 0, 0]).tolist(), "aided_nees": am.nees.tolist()}))
    """
)


def _other_cpu_paths() -> list[dict]:
    """Environments that take other machine code paths on this machine: another OpenBLAS
    kernel (LAPACK's eigen-solver changed the samples through it) and XLA's code without
    AVX2 / FMA (which rounds the float32 erfinv differently), compiled as the product is
    (without the suite's fast-compile flags, conftest.SUITE_XLA_FLAGS: the tests' numbers
    are the product's)."""
    flags = os.environ.get("XLA_FLAGS", "").replace(SUITE_XLA_FLAGS, "").strip()
    if platform.machine() in ("x86_64", "AMD64"):
        isa = {"XLA_FLAGS": f"{flags} --xla_cpu_max_isa=SSE4_2".strip()}
        return [{"OPENBLAS_CORETYPE": "Prescott"}, isa]
    # ARM: XLA has no ISA cap for it; two OpenBLAS kernels
    return [{"OPENBLAS_CORETYPE": "ARMV8"}, {"OPENBLAS_CORETYPE": "NEOVERSEN1"}]


def test_a_seeded_monte_carlo_gives_the_same_numbers_on_other_cpu_code_paths():
    """The free-inertial (noise simulation path) and aided Monte Carlo of one seed, in three
    processes: the default, another BLAS kernel, another vector ISA (compiled with XLA's
    default passes, as the product is, not the suite's fast-compile ones). Every statistic agrees
    to 1e-7 relative, the bound that a one-ulp change of float32 variates (6e-8) allows
    (measured: 1e-15 across BLAS kernels; across ISAs 1e-11 free-inertial, 1e-8 for the
    200-sample aided run; before the Cholesky factor the BLAS kernel moved DRMS by 1e-3).
    The trajectory path's factor is the same ``cholesky_factor`` (tested above)."""
    base = {k: v for k, v in os.environ.items() if k != "OPENBLAS_CORETYPE"}

    def start(extra):
        return subprocess.Popen(
            [sys.executable, "-c", _RUNS],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env={**base, "JAX_PLATFORMS": "cpu", **extra},
        )

    def result(p):
        out, err = p.communicate(timeout=600)
        assert p.returncode == 0, err[-2000:]
        return json.loads(out.strip().splitlines()[-1])

    # XLA's flags are part of the compilation cache's key: the ISA run compiles its own
    # programs, the BLAS-kernel run (after the default one) reuses the default's
    blas, isa = _other_cpu_paths()
    first = [start({}), start(isa)]
    default, other_isa = (result(p) for p in first)
    other_blas = result(start(blas))
    for other in (other_blas, other_isa):
        for name, values in default.items():
            np.testing.assert_allclose(other[name], values, rtol=1e-7, atol=0, err_msg=name)
