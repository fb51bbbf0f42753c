"""One study pipeline: ``inspro budget``, ``inspro report`` and notebook 04 show the same
result, and the report's figures are drawn from it (model, alignment, achieved curve)."""

import numpy as np
import pytest

from inspro import budget, report, units
from inspro.budget import Mission, Requirement, SourceBudget

DEG_H = units.DEG_PER_HOUR

SHIP = budget.Study(
    mission=Mission(
        duration=24 * units.HOUR, latitude=60 * units.DEG, points=25, alignment="self",
        model="local-level",
    ),
    requirement=Requirement(bound=1 * units.NMI, statistic="95%"),
    sources={
        "eps_g": SourceBudget(0.01 * DEG_H, 30e3, lower=1e-4 * DEG_H, upper=10 * DEG_H),
        "eps_gz": SourceBudget(0.01 * DEG_H, 20e3, lower=1e-4 * DEG_H, upper=10 * DEG_H),
        "eps_a": SourceBudget(fixed=10 * units.MICRO_G),
    },
)  # fmt: skip


@pytest.fixture(scope="module")
def result():
    return budget.run_study(SHIP, name="ship", pareto_points=3, curve_points=60)


def _line(fig, label):
    lines = [ln for ax in fig.axes for ln in ax.get_lines() if ln.get_label() == label]
    assert len(lines) == 1, [ln.get_label() for ax in fig.axes for ln in ax.get_lines()]
    return lines[0]


def test_report_of_a_3d_self_aligned_study_plots_the_allocations_curve(result):
    alloc = result.allocation
    assert alloc.feasible
    (_, fig_alloc), (_, fig_mission) = report.figures(result)
    label = f"achieved ({alloc.statistic})"
    # the allocation figure draws the allocation itself
    assert np.allclose(_line(fig_alloc, label).get_ydata(), alloc.achieved / units.NMI, rtol=1e-12)
    # the mission figure: through every constraint time, on the study's model and alignment
    line = _line(fig_mission, label)
    x, y = np.asarray(line.get_xdata()), np.asarray(line.get_ydata()) * units.NMI
    assert np.allclose(x * units.HOUR, result.curve_times)  # a 24 h span is drawn in hours
    at = np.isin(result.curve_times, alloc.times)
    assert at.sum() == alloc.times.size
    assert np.allclose(y[at], alloc.achieved, rtol=1e-9)
    # the old report drew the single-channel, unaligned response here: 2.75 nmi at 24 h beside
    # a table meeting 1 nmi; and the allocation is now re-checked between constraint times
    assert np.all(y <= 1 * units.NMI * (1 + budget.FEASIBILITY_TOLERANCE))


def test_the_curve_is_the_3d_self_aligned_forward_model(result):
    """Independent re-check between the constraint times: the public 3D propagator with
    self-alignment, one run per source axis at its allocated spec, combined by the DRMS rule
    (k = 1.96): the rows code is not used."""
    from reference_3d import horizontal_at_specs

    t = result.curve_times
    drms = horizontal_at_specs(result.allocation.specs, t, SHIP.mission.latitude, "self")
    k = budget.STATISTICS_RADIAL["95%"]
    assert np.allclose(k * drms, result.curve_achieved, rtol=1e-7)


def test_budget_and_report_agree_on_the_study(tmp_path):
    """The CLI's budget and the report run the same pipeline: same cost, same exit status."""
    import contextlib
    import io
    import json

    from inspro import cli

    study = tmp_path / "s.toml"
    study.write_text(budget.DEFAULT_STUDY)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code_b = cli.main(["budget", str(study), "--json", "--pareto", "2"])
    cost = json.loads(out.getvalue())["cost"]
    html = tmp_path / "r.html"
    with contextlib.redirect_stdout(io.StringIO()):
        code_r = cli.main(["report", str(study), "-o", str(html)])
    assert code_b == code_r == 0
    assert f"<b>{cost:,.0f}</b>" in html.read_text()


def test_an_infeasible_study_fails_in_both(tmp_path, capsys):
    from inspro import cli

    text = budget.DEFAULT_STUDY.replace('rate = "1 nmi/h"', 'rate = "0.001 nmi/h"')
    study = tmp_path / "tight.toml"
    study.write_text(text)
    assert cli.main(["budget", str(study)]) == 1
    assert cli.main(["report", str(study), "-o", str(tmp_path / "t.html")]) == 1
    assert "infeasible" in capsys.readouterr().out
    assert (tmp_path / "t.html").exists()  # the report of why is still written
