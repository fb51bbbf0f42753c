"""One run of the truth and filter error recursions, assembled (private).

The truth is the 3D error model augmented with every error source of an IMU spec and each
aid's own error states; the filter carries the navigation errors, one bias per sensor axis
and the aids' states. :func:`prepare_run` turns a checked :class:`inspro.Scenario`, the
aids (duck-typed: :mod:`inspro.aided.measurements`) and the filter's assumptions into a
typed run: its structure (:class:`Spec`, static: one compiled program per structure), its
numbers (:class:`RunArrays`, traced) and its state layout (:class:`~inspro._assembly.layout.
Layout`). :func:`step_matrices` assembles one IMU step (exact discretisation at the step's
midpoint), :func:`run_steps` scans them through ``inspro._linear.filtered``. With no aids it
is the free-inertial analysis of a moving vehicle; the aided analysis is the same run with
aids.
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax

from .. import _linear, _programs, local_level
from .._config import DTYPE, ensure_x64
from .._uncertainty import radial_quantile
from ..earth import Earth
from ..local_level.augmented import AugmentedModel, GroupNoise, SensorState
from ..local_level.dynamics import STATE_INDEX
from ..scenario import Scenario
from ..sensors import IMUSpec
from .inputs import bias_model, check_memory, environment, schedule
from .layout import Layout, horizontal_variance


class Spec(NamedTuple):
    """The static part of a run (a jit static argument): structure, not numbers."""

    vertical: str
    sensors: tuple[SensorState, ...]
    correlation_time: tuple[float, ...]
    measurements: tuple[tuple[type, tuple], ...]
    aid_counts: tuple[int, ...]
    aid_decay: tuple[float, ...]
    n_truth_groups: int
    noisy: tuple[int, ...]
    constant: bool
    squarings: int
    order: int
    #: each group's truth states (:func:`inspro._linear.restricted`; () all of them)
    support: tuple[tuple[int, ...], ...] = ()

    @property
    def layout(self) -> Layout:
        """Where each state lives in the truth and the filter."""
        return Layout(self.vertical, len(self.sensors), len(self.aid_decay))


class RunArrays(NamedTuple):
    """The numbers of a run (a pytree of JAX arrays, traced: new values, same program).
    Scaled coordinates: a state x is stored as d * x (``d``, ``d_f`` the truth's and the
    filter's scales); the truth has one batch member per source group."""

    earth: Earth
    tau: jax.Array  # the baro loop's time constant [s]
    dt: jax.Array  # the step [s]
    d: jax.Array  # (n,) the truth's state scales
    d_f: jax.Array  # (m,) the filter's
    p0: jax.Array  # (groups, n, n) each group's initial covariance (scaled)
    qc: jax.Array  # (noise groups, n, n) continuous process noise of the sensor states
    arw2: jax.Array  # (noise groups, 3) angle random walk^2 [rad^2/s] of each group
    vrw2: jax.Array  # (noise groups, 3) velocity random walk^2 [m^2/s^3]
    r: jax.Array  # (groups, rows, rows) each group's measurement noise
    p0_f: jax.Array  # (m, m) the filter's prior (scaled)
    qc_f: jax.Array  # (m, m) its bias states' process noise
    arw2_f: jax.Array  # (3,) its assumed angle random walk^2
    vrw2_f: jax.Array  # (3,) its assumed velocity random walk^2
    decay_f: jax.Array  # (m - n_nav,) 1/tau of its bias and aid states [1/s]
    r_f: jax.Array  # (rows, rows) its assumed measurement noise
    tmap: jax.Array  # (m, n): filter state i estimates (T x)_i


class Prepared(NamedTuple):
    """A run ready to scan: its structure, its steps' environments and its numbers."""

    spec: Spec
    xs: tuple  # (env at the step midpoints, env at the step ends, omega_nb, measured masks)
    arrays: RunArrays
    t: np.ndarray  # (T,) times [s]
    names: tuple  # the navigation states' names
    groups: list  # the truth's source groups' names (the aids' noises follow)
    measurements: tuple  # the aids
    d: np.ndarray  # (n,) the truth's state scales
    d_f: np.ndarray  # (m,) the filter's
    step: float  # [s]
    aid_names: tuple  # the aids' states' names

    @property
    def layout(self) -> Layout:
        return self.spec.layout

    @property
    def n_nav(self) -> int:
        return self.spec.layout.n_nav


# --- the model of one step --------------------------------------------------------------


def _truth_model(spec: Spec) -> AugmentedModel:
    return _truth_model_of(spec.vertical, spec.sensors, spec.correlation_time)


def _truth_model_of(vertical: str, sensors: tuple, correlation_time: tuple) -> AugmentedModel:
    """The truth model's structure (what :func:`inspro.local_level.augmented_matrix` reads)
    from hashable parts: the static of a compiled program."""
    nav = STATE_INDEX[vertical]
    return AugmentedModel(
        vertical,  # type: ignore[arg-type]
        nav,
        (),
        sensors,
        np.asarray(correlation_time, dtype=float),
        {},
        np.ones(len(nav) + len(sensors)),
    )


def _nav_noise(g_gyro, g_acc, arw2, vrw2):
    """G diag(N^2) G^T on the navigation block, batched over groups (G, n_nav, n_nav)."""
    return jnp.einsum("ia,ga,ja->gij", g_gyro, arw2, g_gyro) + jnp.einsum(
        "ia,ga,ja->gij", g_acc, vrw2, g_acc
    )


def step_matrices(spec: Spec, x, a, restrict: bool = False):
    """The :class:`inspro._linear.FilteredSteps` of one step from its environment ``x`` and
    the run's arrays ``a`` (scaled coordinates); ``restrict``: on each group's own truth
    states (:attr:`Spec.support`, :func:`inspro._linear.restricted`: each noisy group's
    process noise discretised on its own subsystem)."""
    model = _truth_model(spec)
    lay = spec.layout
    nav, n, m = lay.nav, lay.n, lay.m
    env, end, omega, mask = x
    f_core, gm = local_level.augmented_matrix(model, env, a.earth, a.tau, omega)
    aid = np.arange(lay.n_core, n)
    f = jnp.zeros((n, n), DTYPE).at[: lay.n_core, : lay.n_core].set(f_core)
    f = f.at[aid, aid].set(-jnp.asarray(spec.aid_decay, DTYPE))
    d, df = a.d, a.d_f
    fs = d[:, None] * f / d[None, :]
    g_gyro, g_acc = gm[:, 0:3], gm[:, 3:6]  # G's columns: gyro x y z, accel x y z
    # process noise only for the groups that have some (random constants have none)
    idx = np.asarray(spec.noisy, dtype=int)
    nav_q = _nav_noise(g_gyro, g_acc, a.arw2[idx], a.vrw2[idx])
    qc = a.qc[idx].at[:, nav, nav].add(nav_q)
    qcs = d[None, :, None] * qc * d[None, None, :]
    cut = restrict and bool(spec.support)
    if cut:  # each noisy group on its own states: F and Q_c there, the series there
        sup = np.asarray(spec.support, dtype=int)[idx]
        f_own = _linear.restricted_covariance(jnp.broadcast_to(fs, qcs.shape), sup)
        _, qd = _linear.discretize_series(
            f_own, _linear.restricted_covariance(qcs, sup), a.dt, spec.squarings, spec.order
        )
        phi, _ = _linear.discretize_series(
            fs, jnp.zeros((0, n, n), DTYPE), a.dt, spec.squarings, spec.order
        )
    else:
        phi, qd = _linear.discretize_series(fs, qcs, a.dt, spec.squarings, spec.order)
    ff = jnp.zeros((m, m), DTYPE).at[nav, nav].set(f[nav, nav])
    ff = ff.at[nav, lay.gyro_bias].set(g_gyro).at[nav, lay.accel_bias].set(g_acc)
    extra = jnp.arange(lay.n_nav, m)
    ff = ff.at[extra, extra].set(-a.decay_f)
    qf = a.qc_f.at[nav, nav].add(_nav_noise(g_gyro, g_acc, a.arw2_f[None], a.vrw2_f[None])[0])
    ffs = df[:, None] * ff / df[None, :]
    phi_f, qd_f = _linear.discretize_series(
        ffs, (df[:, None] * qf * df[None, :])[None], a.dt, spec.squarings, spec.order
    )
    nav_cols = jnp.array(lay.nav_index)
    blocks, col = [], 0
    for (cls, geometry), count in zip(spec.measurements, spec.aid_counts, strict=True):
        mz = cls(**dict(geometry))  # the aid rebuilt from its class and geometry (static)
        h_nav = mz.rows(end, a.earth, spec.vertical)[:, nav_cols]
        h_aid = jnp.zeros((h_nav.shape[0], lay.n_aid), DTYPE)
        if count:
            h_aid = h_aid.at[:, col : col + count].set(mz.state_rows(end, a.earth, spec.vertical))
        col += count
        blocks.append((h_nav, h_aid))
    r = sum(b[0].shape[0] for b in blocks)
    h_nav = jnp.concatenate([b[0] for b in blocks]) if blocks else jnp.zeros((0, lay.n_nav), DTYPE)
    h_aid = jnp.concatenate([b[1] for b in blocks]) if blocks else jnp.zeros((0, lay.n_aid), DTYPE)
    h = jnp.zeros((r, n), DTYPE).at[:, nav].set(h_nav).at[:, lay.truth_aids].set(h_aid)
    h_f = jnp.zeros((r, m), DTYPE).at[:, nav].set(h_nav).at[:, lay.filter_aids].set(h_aid)
    h, h_f = h / d[None, :], h_f / df[None, :]
    s = _linear.FilteredSteps(phi, qd, phi_f, qd_f[0], h, h_f, a.r, a.r_f, mask)
    return _linear.restricted(s, spec.support) if cut else s


def run_steps(spec: Spec, xs, a, n_keep: int, remat: bool = False):
    """Scan the steps; returns :func:`inspro._linear.report`'s outputs stacked, and the gains.
    ``remat``: recompute the steps' matrices in a reverse-mode derivative instead of keeping
    them (memory of the carry per step on constant dynamics, per chunk of steps otherwise,
    not of the series' terms)."""
    maybe = jax.checkpoint if remat else (lambda f: f)
    sup = spec.support
    tmap = _linear.restricted_map(a.tmap, sup) if sup else a.tmap
    p0 = _linear.restricted_covariance(a.p0, sup) if sup else a.p0
    carry = _linear.initial(p0, a.p0_f, tmap)
    first = _linear.report(carry, n_keep)

    def steps_of(x):  # one step's matrices, on each group's own states
        return step_matrices(spec, x, a, restrict=True)

    if spec.constant:  # the same step every time: build it once
        fixed = steps_of((xs[0], xs[1], xs[2], xs[3][0]))
        pre = _linear.step_products(fixed, tmap, spec.noisy)

        @maybe
        def body(c, mask):
            c, k = _linear.advance(c, fixed._replace(mask=mask), tmap, spec.noisy, pre)
            return c, (_linear.report(c, n_keep), k)

        _, (outs, ks) = lax.scan(body, carry, xs[3])
    else:
        outs, ks = _scan_in_chunks(steps_of, xs, tmap, spec.noisy, carry, n_keep, maybe)
    stacked = tuple(jnp.concatenate([f[None], o], axis=0) for f, o in zip(first, outs, strict=True))
    return (*stacked, ks)


#: Steps whose matrices are built together (one batched exact discretisation), then scanned.
CHUNK = 32


def _scan_in_chunks(steps_of, xs, tmap, noisy, carry, n_keep: int, maybe):
    """The recursion over time-varying steps, their matrices built ``CHUNK`` steps at a time
    (vmapped: the truth's series of one step is small matrix products, batched they run at
    the machine's speed), with the products of each that do not depend on the covariances
    (:func:`inspro._linear.step_products`), and the filter recursion scanned over them; the
    last chunk is padded with copies of the last step, which leave the carry as it is. The
    same numbers as building each step inside the scan, to the bit (measured on the 1 h car:
    one run 0.54 -> 0.31 s, its per-source budget 2.2 -> 1.7 s; chunks of 8-64 compared, 32
    fastest). With ``remat`` a chunk's steps are recomputed in the reverse pass (memory: one
    carry a chunk and one chunk's steps)."""
    steps = jax.tree.leaves(xs)[0].shape[0]
    pad = -steps % CHUNK
    n = (steps + pad) // CHUNK
    valid = (jnp.arange(steps + pad) < steps).reshape(n, CHUNK)
    chunks = jax.tree.map(
        lambda v: jnp.concatenate([v, jnp.repeat(v[-1:], pad, axis=0)]).reshape(
            n, CHUNK, *v.shape[1:]
        ),
        xs,
    )

    @maybe
    def chunk_body(c, inputs):
        x, ok = inputs
        built = jax.vmap(steps_of)(x)
        pre = jax.vmap(lambda s: _linear.step_products(s, tmap, noisy))(built)

        def body(c, step):
            s, p, keep = step
            new, k = _linear.advance(c, s, tmap, noisy, p)
            new = jax.tree.map(lambda n_, o_: jnp.where(keep, n_, o_), new, c)
            return new, (_linear.report(new, n_keep), k)

        return lax.scan(body, c, (built, pre, ok))

    _, (outs, ks) = lax.scan(chunk_body, carry, (chunks, valid))
    outs = tuple(o.reshape(n * CHUNK, *o.shape[2:])[:steps] for o in outs)
    return outs, ks.reshape(n * CHUNK, *ks.shape[2:])[:steps]


run_jit = jax.jit(run_steps, static_argnames=("spec", "n_keep", "remat"))


def prepare_run(scenario: Scenario, measurements: tuple = (), assumed=None) -> Prepared:
    """The run of a checked scenario (shared by the covariances, the Monte Carlos and the
    gradients): with no ``measurements``, the free-inertial INS on its motion; with aids,
    the filtered INS, whose filter assumes ``assumed`` (``.imu``, ``.initial``,
    ``.measurement_sigma``, each None for the truth's: an :class:`inspro.aided.FilterDesign`;
    None: the truth's throughout)."""
    ensure_x64()
    imu, earth, vertical, step = scenario.imu, scenario.earth, scenario.vertical, scenario.step
    measurements = tuple(measurements)
    init = scenario.initial
    truth = local_level.augmented_model(imu, init, vertical, earth)
    aid = [st for mz in measurements for st in mz.aid_states(earth)]
    lay = Layout(vertical, len(truth.sensors), len(aid))
    labels = dict.fromkeys(st.label for st in aid)  # the aids' own error states, a group each
    check_memory(scenario, len(truth.groups) + len(labels) + len(measurements), lay)
    t = scenario.times
    f_imu = getattr(assumed, "imu", None) or imu
    f_init = getattr(assumed, "initial", None) or init
    n_nav, n, m = lay.n_nav, lay.n, lay.m
    # --- groups: the truth's, then one per aid's measurement noise
    sig_true = [mz.sigmas(vertical) for mz in measurements]
    sigma_f = getattr(assumed, "measurement_sigma", None) or {}
    sig_filt = [
        np.broadcast_to(
            np.asarray(sigma_f.get(mz.name, mz.sigma), float), (mz.row_count(vertical),)
        )
        for mz in measurements
    ]
    r_rows = sum(len(s) for s in sig_true)
    groups = [(name, _padded(grp, n)) for name, grp in truth.groups.items()]
    for label in labels:
        p0_a, qc_a = np.zeros((n, n)), np.zeros((n, n))
        for k, st in enumerate(aid):
            if st.label == label:
                j = lay.n_core + k
                p0_a[j, j] = st.sigma**2
                if math.isfinite(st.tau):
                    qc_a[j, j] = _linear.gauss_markov_psd(st.sigma, st.tau)
        groups.append((label, GroupNoise(p0_a, qc_a, np.zeros(3), np.zeros(3))))
    n_groups = len(groups) + len(measurements)
    if n_groups == 0:
        raise ValueError("nothing to analyse: the IMU spec, initial errors and aids are all zero")
    d = np.concatenate([truth.scale, [st.scale for st in aid]])
    e64 = jax.device_put(_linear.as_f64(earth))  # numbers: a transfer, not a conversion
    p0 = np.zeros((n_groups, n, n))
    qc = np.zeros((n_groups - len(measurements), n, n))
    arw2 = np.zeros((n_groups - len(measurements), 3))
    vrw2 = np.zeros_like(arw2)
    for g, (_name, grp) in enumerate(groups):
        p0[g] = d[:, None] * grp.p0 * d[None, :]
        qc[g], arw2[g], vrw2[g] = grp.qc, grp.arw2, grp.vrw2
    r = np.zeros((n_groups, r_rows, r_rows))
    row = 0
    for j, s in enumerate(sig_true):
        sl = slice(row, row + len(s))
        r[len(groups) + j, sl, sl] = np.diag(s**2)
        row += len(s)
    r_f = np.diag(np.concatenate(sig_filt) ** 2) if measurements else np.zeros((0, 0))
    # --- the filter
    b_p0, b_decay, b_q = bias_model(f_imu)
    aid_decay = np.array([1 / st.tau if math.isfinite(st.tau) else 0.0 for st in aid])
    b_p0 = np.concatenate([b_p0, [st.sigma**2 for st in aid]])
    b_q = np.concatenate(
        [
            b_q,
            [
                _linear.gauss_markov_psd(st.sigma, st.tau) if dk else 0.0
                for st, dk in zip(aid, aid_decay, strict=True)
            ],
        ]
    )
    b_decay = np.concatenate([b_decay, aid_decay])
    w0, gr = float(earth.schuler_frequency), float(earth.gravity)
    d_f = np.concatenate([d[lay.nav], [1 / w0] * 3, [1 / gr] * 3, [st.scale for st in aid]])
    nav_init = local_level.augmented_model(IMUSpec(), f_init, vertical, earth).groups
    p0_f = np.zeros((m, m))
    for grp in nav_init.values():
        p0_f[lay.nav, lay.nav] += grp.p0[lay.nav, lay.nav]
    p0_f[lay.filter_extra, lay.filter_extra] = np.diag(b_p0)
    qc_f = np.zeros((m, m))
    qc_f[lay.filter_extra, lay.filter_extra] = np.diag(b_q)
    p0_f = d_f[:, None] * p0_f * d_f[None, :]
    # --- T: filter state i estimates (T x)_i
    tmap = np.zeros((m, n))
    tmap[lay.nav, lay.nav] = np.eye(n_nav)
    for j, s in enumerate(truth.sensors):
        if s.process in ("bias", "instability", "rate_random_walk"):
            triad = lay.gyro_bias if s.triad == "gyro" else lay.accel_bias
            i, js = triad.start + s.axis, lay.sensors.start + j
            tmap[i, js] = d_f[i] / d[js]
    aids_f, aids_t = lay.filter_aids, lay.truth_aids
    tmap[aids_f, aids_t] = np.eye(lay.n_aid)  # the filter carries the aids' states as they are
    # --- the environment and the exact-discretisation plan
    constant, env, end, omega = environment(scenario.motion, t, scenario.attitude, earth)
    masks = schedule(measurements, t, vertical)
    # float64 NumPy, then transferred: jnp.asarray of NumPy without a dtype, or of a Python
    # number, compiles a small program for each new shape
    numbers = dict(
        tau=scenario.baro_time_constant, dt=step, d=d, d_f=d_f, p0=p0, qc=qc, arw2=arw2,
        vrw2=vrw2, r=r, p0_f=p0_f, qc_f=qc_f, arw2_f=f_imu.gyro.axes("random_walk") ** 2,
        vrw2_f=f_imu.accel.axes("random_walk") ** 2, decay_f=b_decay, r_f=r_f, tmap=tmap,
    )  # fmt: skip
    arrays = RunArrays(earth=e64, **jax.device_put(_linear.as_f64(numbers)))
    structure = (vertical, truth.sensors, tuple(float(x) for x in truth.correlation_time))
    norm = _plan_norm(structure, lay.n_core, env, omega, constant, arrays, b_decay)
    squarings, order = _linear.series_plan(norm, step)
    spec = Spec(
        *structure,
        tuple((type(mz), mz.geometry()) for mz in measurements),
        tuple(len(mz.aid_states(earth)) for mz in measurements),
        tuple(float(x) for x in aid_decay),
        len(groups),
        tuple(
            g
            for g, (_n, grp) in enumerate(groups)
            if np.any(grp.qc) or np.any(grp.arw2) or np.any(grp.vrw2)
        ),
        constant,
        squarings,
        order,
        supports(p0, qc, n_nav),
    )
    xs = (env, end, omega, jnp.asarray(masks, DTYPE))
    return Prepared(
        spec, xs, arrays, t, truth.names, [name for name, _ in groups], measurements, d, d_f,
        step, _aid_names(aid),
    )  # fmt: skip


def _aid_names(aid) -> tuple[str, ...]:
    """Labels of the aids' states, with x / y / z where a label has three."""
    counts = {lb: sum(st.label == lb for st in aid) for lb in {st.label for st in aid}}
    seen: dict[str, int] = {}
    out = []
    for st in aid:
        k = seen.get(st.label, 0)
        seen[st.label] = k + 1
        out.append(f"{st.label} {'xyz'[k]}" if counts[st.label] == 3 else st.label)
    return tuple(out)


def supports(p0: np.ndarray, qc: np.ndarray, n_nav: int) -> tuple[tuple[int, ...], ...]:
    """Each group's truth states for :func:`inspro._linear.restricted`: the navigation errors
    and the sensor and aid states its initial covariance ``p0`` (G, n, n) or its noise ``qc``
    (G', n, n, the first G' groups) excites; nothing else drives a sensor or an aid state
    (F's rows for them hold only their own decay), so the rest stays zero in that group.
    Padded with n to the largest; () where that would save nothing (one group, or a group
    that reaches nearly every state)."""
    n = p0.shape[1]
    own = []
    for g in range(p0.shape[0]):
        hit = np.any(p0[g] != 0, axis=0)
        if g < qc.shape[0]:
            hit = hit | np.any(qc[g] != 0, axis=0)
        own.append(tuple(range(n_nav)) + tuple(int(j) for j in np.flatnonzero(hit[n_nav:]) + n_nav))
    k = max(len(o) for o in own)
    if len(own) < 2 or 4 * k > 3 * n:
        return ()
    return tuple(o + (n,) * (k - len(o)) for o in own)


def _padded(grp: GroupNoise, n: int) -> GroupNoise:
    """A truth group widened to n states (the aids' states after the IMU's)."""
    k = grp.p0.shape[0]
    p0, qc = np.zeros((n, n)), np.zeros((n, n))
    p0[:k, :k], qc[:k, :k] = grp.p0, grp.qc
    return GroupNoise(p0, qc, grp.arw2, grp.vrw2)


def merged(run: Prepared) -> Prepared:
    """The same run with every source in one group (the total only)."""
    a = run.arrays
    n = a.p0.shape[1]

    def one(x, shape):
        return x.sum(0, keepdims=True) if x.shape[0] else jnp.zeros(shape, DTYPE)

    a = a._replace(
        p0=a.p0.sum(0, keepdims=True), r=a.r.sum(0, keepdims=True), qc=one(a.qc, (1, n, n)),
        arw2=one(a.arw2, (1, 3)), vrw2=one(a.vrw2, (1, 3)),
    )  # fmt: skip
    noisy = (0,) if run.spec.noisy else ()
    return run._replace(
        spec=run.spec._replace(n_truth_groups=1, noisy=noisy, support=()),
        arrays=a,
        groups=["total"],
    )


def _step_norms(structure, env, omega, earth, tau, d):
    """||F||_1 in scaled coordinates at each step (a leading step axis on ``env``, ``omega``);
    ``structure`` = (vertical, sensors, correlation times), static; ``d`` the truth core's
    state scales (without the aids' states, so that every aiding shares the program)."""
    truth = _truth_model_of(*structure)

    def norm_at(e, w):
        f, _ = local_level.augmented_matrix(truth, e, earth, tau, w)
        return jnp.max(jnp.sum(jnp.abs(d[:, None] * f / d[None, :]), axis=0))

    return jax.vmap(norm_at)(env, omega)


# one compiled program per truth structure: the numbers are arguments, so a new run of the
# same structure (another grade, duration, step or motion) reuses it
_step_norms_jit = jax.jit(_step_norms, static_argnames=("structure",))


def _plan_norm(structure, n_core, env, omega, constant, arrays, b_decay) -> float:
    """||F||_1 in scaled coordinates, the largest over the steps (truth and filter);
    ``structure`` as :func:`_step_norms` takes it, ``n_core`` the truth's states before
    the aids'."""
    if constant:
        env, omega = jax.tree.map(lambda x: x[None], (env, omega))
    d = arrays.d[:n_core]
    args = (env, omega, arrays.earth, arrays.tau, d)
    norms = _programs.call(
        "step-norms", functools.partial(_step_norms, structure), repr(structure), args,
        lambda: _step_norms_jit(structure, *args),
    )  # fmt: skip
    nf = float(np.max(np.asarray(norms)))  # in NumPy: not a small program to compile
    return max(nf, float(np.max(b_decay)) if b_decay.size else 0.0) * 1.5


class Solution(NamedTuple):
    """The scanned run, unscaled (SI); T times, n navigation states, k = m - n."""

    t: np.ndarray  # (T,) times [s]
    outputs: tuple  # the navigation states' names
    P: np.ndarray  # (T, n, n) true covariance of the navigation errors
    contributions: dict  # {group: (T, n, n)}: they add to ``P``
    P_filter: np.ndarray  # (T, n, n) the filter's own
    sigma: np.ndarray  # (T, k) true 1-sigma of the filter's bias and aid states
    sigma_filter: np.ndarray  # (T, k) the filter's own
    drms: np.ndarray  # (T,) horizontal DRMS [m] (true)
    cep50: np.ndarray  # (T,) horizontal CEP50 [m]
    r95: np.ndarray  # (T,) horizontal R95 [m]
    drms_filter: np.ndarray  # (T,) the filter's own DRMS [m]
    gains: np.ndarray  # (T - 1, m, r) the filter's gains (scaled coordinates)


def solve(run: Prepared, *, budget: bool = True) -> Solution:
    """Scan a prepared run (merged into one group by :func:`merged` when ``budget`` is
    False: ``contributions`` then holds the truth's total under its one group's name)."""
    lay = run.layout
    nav, extra, h = lay.nav, lay.filter_extra, lay.horizontal
    true, filt_p, diag, diag_f, ks = _programs.call(
        "run",
        functools.partial(run_steps, run.spec, n_keep=lay.n_nav),
        f"{run.spec!r} {lay.n_nav}",
        (run.xs, run.arrays),
        lambda: run_jit(run.spec, run.xs, run.arrays, n_keep=lay.n_nav),
    )
    dn = run.d[nav]
    unscale = 1.0 / (dn[:, None] * dn[None, :])
    true = np.asarray(true) * unscale
    contributions = {name: true[:, g] for g, name in enumerate(run.groups)}
    if budget:
        for j, mz in enumerate(run.measurements):
            contributions[mz.name] = true[:, len(run.groups) + j]
    total = true.sum(axis=1)
    p_f = np.asarray(filt_p) * unscale
    sig = np.sqrt(np.maximum(np.asarray(diag)[:, extra], 0.0)) / run.d_f[extra]
    sig_f = np.sqrt(np.maximum(np.asarray(diag_f)[:, extra], 0.0)) / run.d_f[extra]
    cov2 = total[:, h, h]
    drms = np.sqrt(np.maximum(horizontal_variance(cov2), 0.0))
    cep50 = np.asarray(radial_quantile(cov2, 0.5))
    r95 = np.asarray(radial_quantile(cov2, 0.95))
    drms_f = np.sqrt(np.maximum(horizontal_variance(p_f), 0.0))
    return Solution(
        run.t, run.names, total, contributions, p_f, sig, sig_f, drms, cep50, r95, drms_f,
        np.asarray(ks),
    )  # fmt: skip
