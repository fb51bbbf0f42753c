"""Budget allocation: feasibility re-checked by the forward model, optimality against a
closed-form Lagrangian and brute force, duals against finite differences."""

import dataclasses
import itertools
import json
import math

import numpy as np
import pytest

from inspro import budget, catalog, covariance, local_level, schuler, units
from inspro.budget import Mission, Requirement, SourceBudget
from inspro.sensors import IMUSpec, SensorSpec

DEG_H = units.DEG_PER_HOUR
MISSION = Mission(duration=4 * units.HOUR, latitude=45 * units.DEG, points=61)
RATE = Requirement(rate=1 * units.NMI_PER_HOUR, statistic="95%")


def sources(**fixed):
    src = {
        "eps_g": SourceBudget(0.01 * DEG_H, 30e3, lower=1e-4 * DEG_H, upper=10 * DEG_H),
        "eps_gz": SourceBudget(0.01 * DEG_H, 20e3, lower=1e-4 * DEG_H, upper=10 * DEG_H),
        "eps_a": SourceBudget(
            50 * units.MICRO_G, 10e3, lower=1 * units.MICRO_G, upper=1e4 * units.MICRO_G
        ),
        "psi0": SourceBudget(fixed=5 * units.ARCSEC),
        "psi_z0": SourceBudget(fixed=0.5 * units.ARCMIN),
    }
    src.update({k: SourceBudget(fixed=v) for k, v in fixed.items()})
    return src


@pytest.fixture(scope="module")
def allocator():
    return budget.Allocator(MISSION, RATE, sources())


@pytest.fixture(scope="module")
def solved(allocator):
    return allocator.solve()


def forward_error(specs, t, statistic, mission=MISSION):
    """Independent re-check: unit responses from the propagator (uniform-grid path)."""
    k = budget.STATISTICS[statistic]
    x = {
        s: np.asarray(
            schuler.propagate(schuler.ChannelErrors(**{s: v}), t, mission.latitude).position
        )
        for s, v in specs.items()
    }
    if k is None:
        return sum(np.abs(v) for v in x.values())
    return k * np.sqrt(sum(v**2 for v in x.values()))


def test_allocation_meets_the_bound_everywhere_and_is_tight(solved):
    assert solved.feasible
    t = solved.times
    err = forward_error(solved.specs, t, "95%")
    assert np.all(err <= solved.bound * (1 + 1e-6))
    active = np.isin(t, solved.critical_times)
    assert np.all(solved.shadow_prices[~active] == 0) and np.all(solved.shadow_prices[active] < 0)
    assert active.any()
    assert np.allclose(err[active], solved.bound[active], rtol=1e-4)
    # between the grid points too (a 60 s grid over the constrained span)
    fine = np.arange(RATE.grace, MISSION.duration + 1, 60.0)
    err_fine = forward_error(solved.specs, fine, "95%")
    assert np.all(err_fine <= RATE.bound_at(fine) * 1.02)


def test_closed_form_lagrangian_one_active_time():
    """Worst case, one constraint time T: s_i = (p c_i r_i^p / (lam a_i))^(1/(p+1))."""
    T = 3 * units.HOUR
    m = Mission(duration=T, latitude=0.6, points=2)
    b = 2 * units.NMI
    req = Requirement(profile=((T, b),), statistic="worst-case")
    src = {
        "eps_g": SourceBudget(0.01 * DEG_H, 30e3, exponent=1.5),
        "eps_gz": SourceBudget(0.01 * DEG_H, 20e3, exponent=1.5),
        "eps_a": SourceBudget(50 * units.MICRO_G, 10e3, exponent=1.5),
    }
    alloc = budget.allocate(m, req, src)
    sens = schuler.sensitivity(T, 0.6)
    p = 1.5
    a = {s: abs(float(getattr(sens, s))) for s in src}
    w = {s: (p * src[s].cost * src[s].reference ** p / a[s]) ** (1 / (p + 1)) for s in src}
    lam = (sum(a[s] * w[s] for s in src) / b) ** (p + 1)
    spec = {s: w[s] / lam ** (1 / (p + 1)) for s in src}
    cost = sum(src[s].cost * (src[s].reference / spec[s]) ** p for s in src)
    # the interior-point answer (~1e-8) is taken to the round-off by Newton's method
    for s in src:
        assert alloc.specs[s] == pytest.approx(spec[s], rel=1e-12), s
    assert alloc.cost == pytest.approx(cost, rel=1e-12)
    assert alloc.shadow_price == pytest.approx(-lam, rel=1e-10)  # d cost*/d b = -lambda


def test_the_allocation_is_the_optimum_to_round_off_by_weak_duality(allocator, solved):
    """A certificate that does not use the solver: for any duals mu >= 0 the Lagrangian's
    minimum over the box (separable, in closed form) is a lower bound on the optimal cost,
    and the allocation's cost an upper one. With the allocation's own duals (from its
    shadow prices) the two meet to 1e-11 (the interior-point answer alone: ~1e-8)."""
    k = budget.STATISTICS["95%"]
    b = solved.bound
    mu = -np.asarray(solved.shadow_prices) * k**2 / (2 * b)  # duals of the rows in v = s^2
    fixed = sum((allocator.sens[s] * solved.specs[s]) ** 2 for s in allocator.fixed)
    rhs = (b / k) ** 2 - fixed  # sum_s sens_s(t)^2 v_s <= rhs_t
    lower = -float(mu @ rhs)
    for s in allocator.free:
        src = allocator.sources[s]
        c, p, ref = src.cost, src.exponent, src.reference
        g = float(mu @ allocator.sens[s] ** 2)  # d L / d v_s of the rows
        lo, hi = src.limits[0] ** 2, src.limits[1] ** 2
        # min over v in [lo, hi] of c (ref^2 / v)^(p/2) + g v
        v = np.clip((c * p / 2 * ref**p / g) ** (1 / (p / 2 + 1)), lo, hi)
        lower += c * (ref**2 / v) ** (p / 2) + g * v
    assert np.all(mu >= 0) and lower <= solved.cost * (1 + 1e-12)
    assert solved.cost - lower <= 1e-11 * solved.cost


def test_shadow_price_matches_finite_differences(allocator, solved):
    h = 1e-3
    up, down = allocator.solve(1 + h).cost, allocator.solve(1 - h).cost
    # uniform relaxation delta: here the bound is scaled, so d cost/d scale = sum_t dc/db_t b_t
    fd = (up - down) / (2 * h)
    assert float(np.sum(solved.shadow_prices * solved.bound)) == pytest.approx(fd, rel=2e-3)


def test_cost_derivative_against_finite_differences(allocator, solved):
    d = allocator.cost_derivative(solved)
    h_lat, h_dur = 1e-4, 30.0

    def cost(**kw):
        m = Mission(
            **{"duration": MISSION.duration, "latitude": MISSION.latitude, "points": MISSION.points}
            | kw
        )
        return budget.allocate(m, RATE, sources()).cost

    fd_lat = (cost(latitude=MISSION.latitude + h_lat) - cost(latitude=MISSION.latitude - h_lat)) / (
        2 * h_lat
    )
    fd_dur = (cost(duration=MISSION.duration + h_dur) - cost(duration=MISSION.duration - h_dur)) / (
        2 * h_dur
    )
    assert d["latitude"] == pytest.approx(fd_lat, rel=1e-2)
    assert d["duration"] == pytest.approx(
        fd_dur, rel=1e-2, abs=1e-3 * abs(solved.cost) / MISSION.duration
    )


def test_cost_derivative_belongs_to_its_allocation(allocator, solved):
    """A later solve of the same allocator (another bound) must not change the derivative of
    an earlier allocation (it once used the allocator's last solve: wrong after a Pareto)."""
    d1 = allocator.cost_derivative(solved)
    other = allocator.solve(bound_scale=2.0)
    assert allocator.cost_derivative(solved) == d1
    assert allocator.cost_derivative(other)["latitude"] != pytest.approx(d1["latitude"], rel=0.1)


def test_monotonic_in_bound_and_duration(allocator):
    _scales, costs = allocator.pareto(np.linspace(0.7, 3.0, 8))
    finite = np.isfinite(costs)
    assert finite.sum() >= 6
    assert np.all(np.diff(costs[finite]) <= 1e-6 * costs[finite][:-1])
    req = Requirement(bound=3 * units.NMI, statistic="1-sigma")
    durations = np.array([2.0, 3.0, 4.0, 5.0]) * units.HOUR
    c = [
        budget.allocate(Mission(duration=d, latitude=0.8, points=41), req, sources()).cost
        for d in durations
    ]
    assert np.all(np.diff(c) >= -1e-6 * np.array(c[:-1]))


def test_catalog_milp_equals_brute_force():
    cat = catalog.load()
    slots = {"gyro": ("eps_g", "eps_gz"), "accelerometer": ("eps_a",)}
    fixed = {"psi0": 5 * units.ARCSEC, "psi_z0": 0.5 * units.ARCMIN}
    for req in (RATE, Requirement(bound=1.5 * units.NMI, statistic="worst-case")):
        result = budget.allocate_catalog(MISSION, req, cat, slots, fixed)
        best = (math.inf, None)
        t = result.times
        for g_gyro, g_acc in itertools.product(cat.grades, repeat=2):
            specs = {
                "eps_g": cat.spec(g_gyro, "eps_g"),
                "eps_gz": cat.spec(g_gyro, "eps_gz"),
                "eps_a": cat.spec(g_acc, "eps_a"),
            } | fixed
            err = forward_error(specs, t, req.statistic)
            cost = cat.cost(g_gyro, "gyro") + cat.cost(g_acc, "accelerometer")
            if np.all(err <= req.bound_at(t) * (1 + 1e-9)) and cost < best[0]:
                best = (cost, {"gyro": g_gyro, "accelerometer": g_acc})
        assert result.feasible
        assert result.cost == best[0] and result.grades == best[1]


def test_alignment_couplings_cancel_in_the_single_channel():
    """Levelling cancels eps_a; gyrocompassing cancels eps_g (single-channel physics)."""
    lev = budget.Allocator(
        Mission(duration=4 * units.HOUR, latitude=0.7, alignment="levelled", points=11),
        RATE,
        {"eps_a": SourceBudget(1e-4, 1.0)},
    )
    assert np.max(np.abs(lev.sens["eps_a"])) < 1e-9 * np.max(
        np.abs(budget.Allocator(MISSION, RATE, {"eps_a": SourceBudget(1e-4, 1.0)}).sens["eps_a"])
    )
    slf = budget.Allocator(
        Mission(duration=4 * units.HOUR, latitude=0.7, alignment="self", points=11),
        RATE,
        {"eps_g": SourceBudget(1e-7, 1.0)},
    )
    given = budget.Allocator(MISSION, RATE, {"eps_g": SourceBudget(1e-7, 1.0)})
    assert np.max(np.abs(slf.sens["eps_g"])) < 1e-12 * np.max(np.abs(given.sens["eps_g"]))


def test_infeasible_gets_a_diagnosis_naming_the_cause(allocator):
    bad = allocator.solve(0.05)
    assert not bad.feasible and math.isinf(bad.cost)
    assert "fixed sources alone give" in bad.diagnosis and "psi_z0" in bad.diagnosis
    tight = budget.Allocator(
        MISSION, Requirement(bound=0.01 * units.NMI), sources(psi_z0=0.0, psi0=0.0)
    ).solve()
    assert not tight.feasible
    assert "even with every free source at its best available spec" in tight.diagnosis
    assert np.all(tight.best_achievable > 0)


@pytest.mark.parametrize(
    ("build", "match"),
    [
        (lambda: Requirement(bound=-1.0), r"bound=-1.0 m must be a finite positive"),
        (lambda: Requirement(), r"give exactly one of bound, rate or profile; got none"),
        (lambda: Requirement(bound=1.0, rate=1.0), r"got bound, rate"),
        (lambda: Requirement(bound=1.0, statistic="99%"), r"statistic='99%'; expected one of"),
        (
            lambda: SourceBudget(1.0, 10.0, lower=2.0, upper=1.0),
            r"limits conflict: lower=2.0 must be positive and <= upper=1.0",
        ),
        (lambda: SourceBudget(1.0, -5.0), r"cost=-5.0 must be a finite positive"),
        (lambda: Mission(duration=3600.0, latitude=45.0), r"latitude=45.0 rad is outside"),
        (lambda: Mission(duration=3600.0, latitude=0.1, alignment="magic"), r"alignment='magic'"),
        (
            lambda: budget.allocate(MISSION, RATE, {"eps_q": SourceBudget(1.0, 1.0)}),
            r"unknown source 'eps_q'",
        ),
        (
            lambda: budget.allocate(
                Mission(duration=3600.0, latitude=0.1, alignment="levelled"),
                RATE,
                {"psi0": SourceBudget(1.0, 1.0)},
            ),
            r"alignment='levelled' determines it",
        ),
        (
            lambda: budget.allocate(MISSION, RATE, {"eps_a": SourceBudget(fixed=1e-4)}),
            r"every source is fixed",
        ),
        (
            lambda: budget.allocate_catalog(
                MISSION,
                RATE,
                catalog.Catalog("empty", {"gyro": (("eps_g",), "gyro_bias")}, {}),
                {"gyro": ("eps_g",)},
            ),
            r"the catalog has no grades",
        ),
        (
            lambda: budget.allocate_catalog(MISSION, RATE, catalog.load(), {"laser": ("eps_g",)}),
            r"unknown slot 'laser'",
        ),
    ],
)
def test_bad_inputs(build, match):
    with pytest.raises(ValueError, match=match):
        build()


def test_catalog_file_errors(tmp_path):
    with pytest.raises(ValueError, match=r"does not exist"):
        catalog.load(tmp_path / "none.toml")
    p = tmp_path / "c.toml"
    p.write_text('[slots]\ngyro = { sources = ["eps_g"], spec = "gyro_bias" }\n')
    with pytest.raises(ValueError, match=r"the catalog is empty"):
        catalog.load(p)
    p.write_text(
        '[slots]\ngyro = { sources = ["eps_g"], spec = "gyro_bias" }\n[grades.a]\ngyro_bias = "1 ug"\ngyro_cost = 1\n'
    )
    with pytest.raises(
        ValueError,
        match=r"grades.a.gyro_bias: '1 ug' has dimension acceleration, expected angular rate",
    ):
        catalog.load(p)


def test_3d_sensitivities_allocation_rechecked_by_the_3d_forward_model():
    """Allocator.from_sensitivities on hypot(S_N, S_E) of the 3D model: the DRMS error with
    the allocated specs, recomputed by local_level.propagate, meets the bound."""
    from inspro import local_level

    lat, duration = 45 * units.DEG, 4 * units.HOUR
    t = np.linspace(duration / 40, duration, 40)
    sens = local_level.sensitivity(t, lat)
    names = {
        "gyro_x": ("gyro_bias", 0),
        "gyro_y": ("gyro_bias", 1),
        "accel_x": ("accel_bias", 0),
        "accel_y": ("accel_bias", 1),
    }
    rows = {
        n: np.hypot(np.asarray(getattr(sens, f))[:, 0, j], np.asarray(getattr(sens, f))[:, 1, j])
        for n, (f, j) in names.items()
    }
    src = {
        n: SourceBudget(0.01 * DEG_H, 2e4)
        if n.startswith("gyro")
        else SourceBudget(50 * units.MICRO_G, 5e3)
        for n in names
    }
    req = Requirement(bound=2 * units.NMI, statistic="1-sigma")
    alloc = budget.Allocator.from_sensitivities(t, rows, req, src).solve()
    assert alloc.feasible
    var = np.zeros(t.size)
    for n, (f, j) in names.items():
        vec = np.zeros(3)
        vec[j] = alloc.specs[n]
        pos = np.asarray(local_level.propagate(local_level.INSErrors(**{f: vec}), t, lat).position)
        var += pos[:, 0] ** 2 + pos[:, 1] ** 2
    assert np.all(np.sqrt(var) <= alloc.bound * (1 + 1e-6))
    assert np.max(np.sqrt(var) / alloc.bound) > 1 - 1e-4  # tight somewhere
    with pytest.raises(ValueError, match=r"cost_derivative needs a Mission"):
        budget.Allocator.from_sensitivities(t, rows, req, src).cost_derivative(alloc)
    with pytest.raises(ValueError, match=r"sensitivities\['gyro_x'\] has shape"):
        budget.Allocator.from_sensitivities(
            t, {"gyro_x": rows["gyro_x"][:3]}, req, {"gyro_x": src["gyro_x"]}
        )


def test_noise_terms_from_the_covariance_enter_the_statistical_budget():
    """Budget ARW and bias instability with the covariance's exact variance rows; the
    allocated IMU, re-analysed by the covariance, meets the 1-sigma DRMS bound."""
    import dataclasses

    from inspro import covariance
    from inspro.sensors import IMUSpec

    lat = 45 * units.DEG
    t = np.arange(1800.0, 4 * units.HOUR + 1, 600.0)
    ref = IMUSpec.from_datasheet(
        gyro_bias="0.01 deg/h",
        arw="0.002 deg/sqrt(h)",
        gyro_instability="0.005 deg/h",
        accel_bias="50 ug",
    )
    cov = covariance.covariance(ref, t, lat)
    rows = budget.covariance_sensitivities(cov, ref)
    assert set(rows) == {
        "gyro turn-on bias",
        "gyro random walk",
        "gyro bias instability",
        "accel turn-on bias",
    }
    src = {
        "gyro turn-on bias": SourceBudget(0.01 * DEG_H, 3e4),
        "gyro random walk": SourceBudget(0.002 * units.DEG_PER_SQRT_HOUR, 1e4),
        "gyro bias instability": SourceBudget(0.005 * DEG_H, 1e4),
        "accel turn-on bias": SourceBudget(50 * units.MICRO_G, 5e3),
    }
    req = Requirement(bound=1.5 * units.NMI, statistic="1-sigma")
    alloc = budget.Allocator.from_sensitivities(t, rows, req, src).solve()
    assert alloc.feasible
    g = dataclasses.replace(
        ref.gyro,
        bias=alloc.specs["gyro turn-on bias"],
        random_walk=alloc.specs["gyro random walk"],
        instability=alloc.specs["gyro bias instability"],
    )
    a = dataclasses.replace(ref.accel, bias=alloc.specs["accel turn-on bias"])
    check = covariance.covariance(IMUSpec(gyro=g, accel=a), t, lat)
    assert np.all(check.drms <= alloc.bound * (1 + 1e-6))
    assert np.max(check.drms / alloc.bound) > 1 - 1e-4


# --- the 3D model inside the mission --------------------------------------------------------

M3 = Mission(duration=4 * units.HOUR, latitude=45 * units.DEG, points=7, model="local-level")
# (every 3D test uses 7 constraint times: one compiled sensitivity function serves them all)
AXES_3D = {  # budget source -> (INSErrors field, axes), restated here from the physics
    "psi0": ("attitude0", (0, 1)),
    "eps_a": ("accel_bias", (0, 1)),
    "eps_g": ("gyro_bias", (0, 1)),
    "eps_gz": ("gyro_bias", (2,)),
    "v0": ("velocity0", (0, 1)),
    "psi_z0": ("attitude0", (2,)),
}


def _unit_errors(field, axis):
    e = np.zeros(3)
    e[axis] = 1.0
    return local_level.INSErrors(**{field: e})


@pytest.mark.parametrize("alignment", ["given", "levelled", "self"])
def test_local_level_mission_rows_from_the_public_propagator(alignment):
    """The 3D rows against local_level.propagate of unit errors (its own grid path and, for
    "self", its own alignment option): h = |(N, E)| per axis, RSS (statistical) or sum
    (worst case) over the axes that share a spec."""
    m = Mission(
        duration=2 * units.HOUR, latitude=0.7, points=7, alignment=alignment, model="local-level"
    )
    stat = budget.Allocator(
        m, Requirement(bound=1e4, statistic="1-sigma"), {"eps_gz": sources()["eps_gz"]}
    )
    worst = (  # the combination rule does not depend on the alignment: checked once
        budget.Allocator(
            m, Requirement(bound=1e4, statistic="worst-case"), {"eps_gz": sources()["eps_gz"]}
        )
        if alignment == "given"
        else None
    )
    for name in m.sources:
        field, axes = AXES_3D[name]
        h = []
        for a in axes:
            e = _unit_errors(field, a)
            if alignment == "levelled":  # tilts from the accelerometers, heading as given
                att = np.array(e.attitude0, dtype=float)
                att[:2] = np.asarray(local_level.align(e, 0.7).attitude0)[:2]
                e = dataclasses.replace(e, attitude0=att)
            pos = np.asarray(
                local_level.propagate(
                    e, stat.times, 0.7, alignment="self" if alignment == "self" else "given"
                ).position
            )
            h.append(np.hypot(pos[:, 0], pos[:, 1]))
        h = np.array(h)
        scale = np.max(h) + 1e-30
        assert np.max(np.abs(stat.sens[name] - np.sqrt(np.sum(h**2, 0)))) < 1e-9 * scale, name
        if worst is not None:
            assert np.max(np.abs(worst.sens[name] - np.sum(h, 0))) < 1e-9 * scale, name


def test_local_level_rows_reduce_to_two_single_channels_at_short_times():
    """Minutes after the start the Earth-rate coupling is negligible and the two horizontal
    channels are independent Schuler loops: a two-axis source has sqrt(2) x the single
    channel's |S| (RSS of two equal channels), a one-axis source (vertical gyro, azimuth)
    the single channel's."""
    kw = dict(duration=600.0, latitude=45 * units.DEG, points=7)
    req = Requirement(bound=1e4, statistic="1-sigma")
    src = {"eps_g": sources()["eps_g"]}
    a3 = budget.Allocator(Mission(model="local-level", **kw), req, src)
    a1 = budget.Allocator(Mission(**kw), req, src)
    for name in a3.sens:
        ratio = a3.sens[name] / np.abs(a1.sens[name])
        want = math.sqrt(2.0) if len(AXES_3D[name][1]) == 2 else 1.0
        assert np.allclose(ratio, want, rtol=2e-3), (name, ratio)


def test_local_level_budget_meets_its_statistic_by_covariance():
    """Allocate at 95 % on the 3D model, then run the linear covariance analysis of an IMU
    with the allocated specs (an independent path: augmented system, response factors, the
    2-D radial distribution): k DRMS equals the achieved error and R95 stays under the bound
    at every constraint time (k = 1.96 is conservative for any ellipse)."""
    req = Requirement(bound=2 * units.NMI, statistic="95%")
    alloc = budget.Allocator(M3, req, sources()).solve()
    assert alloc.feasible
    s = alloc.specs
    imu = IMUSpec(
        gyro=SensorSpec(bias=np.array([s["eps_g"], s["eps_g"], s["eps_gz"]])),
        accel=SensorSpec(bias=np.array([s["eps_a"], s["eps_a"], 0.0])),
    )
    init = covariance.InitialUncertainty(attitude=np.array([s["psi0"], s["psi0"], s["psi_z0"]]))
    cov = covariance.covariance(imu, alloc.times, M3.latitude, initial=init)
    k = budget.STATISTICS_RADIAL["95%"]
    assert np.allclose(k * cov.drms, alloc.achieved, rtol=1e-6)
    assert np.all(cov.r95 <= alloc.bound * (1 + 1e-6))
    assert np.max(alloc.achieved / alloc.bound) > 1 - 1e-4  # the bound is active somewhere


def test_local_level_cost_derivative_against_finite_differences():
    m = Mission(duration=2 * units.HOUR, latitude=0.7, points=7, model="local-level")
    req = Requirement(bound=1.5 * units.NMI, statistic="1-sigma")
    a = budget.Allocator(m, req, sources())
    d = a.cost_derivative(a.solve())
    h = 1e-4

    def cost(lat):
        mm = Mission(duration=m.duration, latitude=lat, points=m.points, model="local-level")
        return budget.allocate(mm, req, sources()).cost

    assert d["latitude"] == pytest.approx((cost(0.7 + h) - cost(0.7 - h)) / (2 * h), rel=1e-2)


def test_feasible_means_the_bound_holds_everywhere_by_an_independent_model():
    """Issue 11's case: a 3D self-aligned ship, 24 h at 60 deg N, 1 nmi/day from t = 0 at
    95 %, gyros free, accelerometers fixed at 10 ug. It used to report 'feasible' with the
    bound 0.57 % exceeded between constraint times (and a raw solver warning). Now the
    allocation is re-checked and refined; the public 3D propagator with self-alignment, on
    a grid of its own, finds the bound met to 1e-6 everywhere."""
    import warnings

    m = Mission(duration=24 * units.HOUR, latitude=60 * units.DEG, points=241,
                alignment="self", model="local-level")  # fmt: skip
    req = Requirement(rate=1 * units.NMI / units.DAY, grace=0.0, statistic="95%")
    src = {
        "eps_g": SourceBudget(0.01 * DEG_H, 30e3, lower=1e-4 * DEG_H, upper=10 * DEG_H),
        "eps_gz": SourceBudget(0.01 * DEG_H, 20e3, lower=1e-4 * DEG_H, upper=10 * DEG_H),
        "eps_a": SourceBudget(fixed=10 * units.MICRO_G),
    }
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no raw solver warning reaches the user
        a = budget.Allocator(m, req, src)
        alloc = a.solve()
    assert alloc.feasible and alloc.max_ratio <= 1 + budget.FEASIBILITY_TOLERANCE
    assert len(a.times) > m.points  # the constraint set was refined where it was violated
    from reference_3d import horizontal_at_specs

    t = np.linspace(a.times[0], m.duration, 7919)  # not the re-check's grid
    drms = horizontal_at_specs(alloc.specs, t, m.latitude, "self")
    err = budget.STATISTICS_RADIAL["95%"] * drms
    assert np.max(err / req.bound_at(t)) <= 1 + 1e-6
    # the refinement put several times on the same peak of error / bound; one row a peak
    # carries its dual, and the shadow prices are the derivative of the optimal cost (here
    # by re-solving at 1 -+ 1e-3 of the bound: d cost / d scale = sum_t shadow_t b_t)
    crit = np.asarray(alloc.critical_times)
    assert np.all(np.diff(crit) >= 0.999 * (m.duration - a.times[0]) / (m.points - 1))
    h = 1e-3
    fd = (a.solve(1 + h).cost - a.solve(1 - h).cost) / (2 * h)
    assert float(alloc.shadow_prices @ alloc.bound) == pytest.approx(fd, rel=1e-3)


# --- sweeps and what-ifs (issue 17) ------------------------------------------------------
def test_a_sweep_row_is_the_study_run_with_those_values():
    """Every row equals run_study on the study with the same fields replaced (an independent
    path: a fresh Allocator per combination), and the 3D default bounds more than one axis:
    the single channel of the same study is cheaper at every latitude."""
    import dataclasses

    from inspro import budget, units

    study = budget.load_study()
    short = dataclasses.replace(study, mission=dataclasses.replace(study.mission, points=61))
    lats = [0.0, 60 * units.DEG]
    s = budget.sweep(short, latitude=lats, model=["single-channel", "local-level"], catalog=False)
    assert len(s) == 4 and list(s.columns["model"]) == ["single-channel"] * 2 + ["local-level"] * 2
    for i, (model, lat) in enumerate(
        [(m, la) for m in ("single-channel", "local-level") for la in lats]
    ):
        m = dataclasses.replace(short.mission, latitude=lat, model=model)
        one = budget.run_study(dataclasses.replace(short, mission=m), pareto_points=None)
        assert s.columns["cost"][i] == pytest.approx(one.allocation.cost, rel=1e-9)
        assert s.columns["eps_g [deg/h]"][i] == pytest.approx(
            one.allocation.specs["eps_g"] / units.DEG_PER_HOUR, rel=1e-9
        )
    cost = s.columns["cost"]
    assert np.all(cost[:2] < cost[2:])  # one axis is cheaper to bound than the radial error
    arr = s.array()
    assert arr.shape == (4,) and "margin [nmi]" in arr.dtype.names
    assert "latitude [deg]" in s.text().splitlines()[0]


def test_a_sweep_refuses_bad_values_by_name():
    from inspro import budget

    study = budget.load_study()
    with pytest.raises(ValueError, match="give rate or bound, not both"):
        budget.sweep(study, rate=[1.0], bound=[1000.0])
    with pytest.raises(ValueError, match="latitude=\\[\\]"):
        budget.sweep(study, latitude=[])
    with pytest.raises(ValueError, match="within the requirement's grace"):
        budget.sweep(study, duration=[1800.0])
    with pytest.raises(ValueError, match=r"sweep .*'model': 'spherical'"):
        budget.sweep(study, model=["spherical"])


def test_budget_what_ifs_on_the_command_line(capsys, tmp_path):
    from inspro import budget, cli, units

    # one value: the study with it replaced, printed as a normal budget
    assert cli.main(["budget", "--latitude", "60", "--duration", "2h", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    import dataclasses

    study = budget.load_study()
    m = dataclasses.replace(study.mission, latitude=60 * units.DEG, duration=2 * units.HOUR)
    want = budget.run_study(dataclasses.replace(study, mission=m), pareto_points=None)
    assert data["cost"] == pytest.approx(want.allocation.cost, rel=1e-9)
    assert data["mission"]["latitude_deg"] == pytest.approx(60.0)
    # several values: a sweep table, a CSV of it, exit 0 when all are feasible
    csv = tmp_path / "sweep.csv"
    code = cli.main(["budget", "--bound", "2 nmi,4 nmi", "--statistic", "1-sigma",
                     "--model", "single-channel", "--csv", str(csv)])  # fmt: skip
    out = capsys.readouterr().out
    assert code == 0 and "2 combinations" in out and "bound [nmi]" in out
    lines = csv.read_text().splitlines()
    assert lines[0].startswith("model,statistic,latitude [deg]") and len(lines) == 3
    # an impossible what-if exits 1, a bad one 2 with one line naming the flag
    assert cli.main(["budget", "--rate", "0.0001 nmi/h,1 nmi/h"]) == 1
    capsys.readouterr()
    for argv, msg in (
        (["--latitude", "95"], "--latitude: '95' is outside"),
        (["--model", "flat"], "--model: 'flat'; expected one of"),
        (["--rate", "1 nmi/h", "--bound", "2 nmi"], "--rate and --bound: give one"),
        (["--duration", "2 deg"], "--duration:"),
        (["--statistic", "99%,90%"], "--statistic: "),
        (["--latitude", "0,30", "--plot", str(tmp_path / "x.png")], "--plot: a sweep prints"),
    ):
        assert cli.main(["budget", *argv]) == 2, argv
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and msg in err[0], (argv, err)


def test_the_dense_re_checks_uniform_path_equals_the_per_interval_one():
    """rows_at(uniform=True) (one transition and its powers) against the per-interval
    propagation of the same times: the same exact solution, to round-off."""
    study = budget.load_study()
    t = np.linspace(1800.0, 4 * 3600.0, 257)
    a = np.asarray(budget.rows_at(study.mission, t, study.mission.latitude, statistical=True))
    b = np.asarray(
        budget.rows_at(study.mission, t, study.mission.latitude, statistical=True, uniform=True)
    )
    np.testing.assert_allclose(b, a, rtol=1e-11, atol=1e-12 * np.abs(a).max())
    with pytest.raises(ValueError, match="uniform=1 must be an integer >= 2"):
        local_level.stationary_response(local_level.INSErrors(), (0.0, 1.0), 0.5, uniform=1)


def test_the_shares_of_an_allocation_add_to_one_at_its_tightest_time(solved):
    """Variance shares (statistical) of the error at the tightest constraint add to 1 and are
    the contributions' squares over the error's; the worst-case shares are the linear ones."""
    i = solved.tightest_index()
    shares = solved.shares()
    assert solved.tightest_time == solved.times[i]
    assert math.isclose(sum(shares.values()), 1.0, rel_tol=1e-9)
    for s, c in solved.contributions.items():
        assert shares[s] == pytest.approx((c[i] / solved.achieved[i]) ** 2, rel=1e-12)
    worst = budget.Allocator(MISSION, Requirement(bound=5 * units.NMI, statistic="worst-case"),
                             sources()).solve()  # fmt: skip
    assert math.isclose(sum(worst.shares().values()), 1.0, rel_tol=1e-9)


def test_the_allocator_knows_no_physics():
    """The allocation takes rows from a forward model (budget/forward.py) and imports no
    model or analysis: a new model is a new forward model, not a branch in the allocator."""
    import ast
    from pathlib import Path

    src = (Path(budget.__file__).parent / "allocate.py").read_text()
    imported = {
        n.module or ""
        for n in ast.walk(ast.parse(src))
        if isinstance(n, ast.ImportFrom) and n.level
    }  # fmt: skip
    assert not imported & {"schuler", "local_level", "covariance", "rows", "aided"}, imported
    rows = budget.forward.MissionRows(MISSION, RATE, sources())
    a, b = (
        budget.Allocator(rows, RATE, sources()).solve(),
        budget.Allocator(MISSION, RATE, sources()).solve(),
    )
    assert a.cost == pytest.approx(b.cost, rel=1e-12)


def test_an_answer_does_not_depend_on_what_the_shared_problem_solved_before():
    """Allocators of one shape and cost model share one compiled cvxpy problem (a sweep's
    rows re-use its canonical form). The solver's answer on it differs from a fresh
    compile's in the last digits; the Newton polish takes both to the optimum's round-off,
    so the allocation is the same whether the problem is fresh or has solved others first."""
    from inspro.budget import optimality

    optimality._PROBLEMS.clear()
    fresh = budget.Allocator(MISSION, RATE, sources()).solve()
    for lat in (0.0, 30.0, 75.0):  # the shared problem solves other rows in between
        other = dataclasses.replace(MISSION, latitude=lat * units.DEG)
        budget.Allocator(other, RATE, sources()).solve()
    shared = budget.Allocator(MISSION, RATE, sources())
    assert shared._problem is budget.Allocator(MISSION, RATE, sources())._problem
    again = shared.solve()
    assert again.cost == pytest.approx(fresh.cost, rel=1e-12)
    for s, v in fresh.specs.items():
        assert again.specs[s] == pytest.approx(v, rel=1e-9), s
    assert again.specs_display == fresh.specs_display
    assert again.tightest_time == fresh.tightest_time
