"""The live panels (issue 17): driven through their widgets, what they draw equals the API's
numbers computed by another path (the exact propagation for the drift panel, a fresh
run_study for the budget panel), and a redraw is a PNG."""

import dataclasses
import math

import numpy as np
import pytest

from inspro import budget, explore, local_level, schuler, units

PNG = b"\x89PNG"


def _errors(values):
    return schuler.ChannelErrors(
        psi0=values["psi0"] * units.ARCSEC,
        eps_a=values["eps_a"] * units.MICRO_G,
        eps_g=values["eps_g"] * units.DEG_PER_HOUR,
        eps_gz=values["eps_gz"] * units.DEG_PER_HOUR,
    )


def test_the_drift_panel_draws_what_the_propagation_gives():
    p = explore.drift_panel(latitude_deg=30.0, duration_h=3.0)
    p.controls["eps_g"].value = 0.03
    p.controls["psi0"].value = 0.0
    values = {s: p.controls[s].value for s in explore.DRIFT_SOURCES}
    lat = math.radians(30.0)
    ref = schuler.propagate(_errors(values), p.t, lat)
    np.testing.assert_allclose(p.curves["total"], ref.position, rtol=1e-9, atol=1e-6)
    one = schuler.propagate(schuler.ChannelErrors(eps_g=0.03 * units.DEG_PER_HOUR), p.t, lat)
    np.testing.assert_allclose(p.curves["eps_g"], one.position, rtol=1e-9, atol=1e-6)
    assert p.image.value[:4] == PNG
    # the latitude and the model recompute the responses; the 3D curve is the horizontal error
    p.controls["latitude"].value = 60.0
    p.controls["model"].value = "local-level"
    nav = local_level.propagate(local_level.to_ins_errors(_errors(values)), p.t, math.radians(60.0))
    np.testing.assert_allclose(p.curves["total"], nav.horizontal, rtol=1e-9, atol=1e-6)
    assert p.last_update_s > 0
    assert "local-level, 60 deg" in p._ax.get_title()
    with pytest.raises(ValueError, match="model='flat'"):
        explore.drift_panel(model="flat")
    with pytest.raises(ValueError, match="duration_h=30"):
        explore.drift_panel(duration_h=30)


def test_the_budget_panel_re_solves_to_what_run_study_gives():
    study = budget.load_study()
    short = dataclasses.replace(study, mission=dataclasses.replace(study.mission, points=61))
    p = explore.budget_panel(short)
    p.controls["bound"].value = 1.5  # nmi/h
    req = dataclasses.replace(short.requirement, rate=1.5 * units.NMI_PER_HOUR)
    want = budget.run_study(dataclasses.replace(short, requirement=req), pareto_points=None)
    assert p.result.allocation.cost == pytest.approx(want.allocation.cost, rel=1e-6)
    assert p.result.catalog.grades == want.catalog.grades
    assert f"{want.allocation.cost:,.0f}" in p.summary.value
    # a cost slider rebuilds the problem with that cost model
    p.controls["cost eps_g"].value = 60000.0
    src = dict(short.sources) | {"eps_g": dataclasses.replace(short.sources["eps_g"], cost=60000.0)}
    again = budget.run_study(
        dataclasses.replace(short, requirement=req, sources=src), pareto_points=None
    )
    assert p.result.allocation.cost == pytest.approx(again.allocation.cost, rel=1e-6)
    p.controls["model"].value = "single-channel"
    assert p.study.mission.model == "single-channel"
    assert p.result.allocation.cost < again.allocation.cost  # one axis is cheaper
    assert p.image.value[:4] == PNG
    with pytest.raises(ValueError, match=r"study must be an inspro\.budget\.Study"):
        explore.budget_panel("cruise.toml")
