"""Faces of the API: one colour per source in every figure, one time-axis rule, legends off
the axes; progress reported through the meter the caller passes in."""

import jax
import numpy as np
import pytest
from matplotlib.colors import to_hex

from inspro import covariance, montecarlo, plots, progress, sensors, units

LAT = 45 * units.DEG
IMU = sensors.IMUSpec.from_datasheet(
    gyro_bias="0.01 deg/h", accel_bias="50 ug", arw="0.002 deg/sqrt(h)", vrw="0.005 m/s/sqrt(h)"
)


def _stack_colors(fig):
    ax = fig.axes[0]
    legend = ax.get_legend()
    labels = [t.get_text() for t in legend.get_texts()]
    colors = [to_hex(h.get_facecolor()) for h in legend.legend_handles]
    return dict(zip(labels, colors, strict=True)), labels


def test_a_source_keeps_its_colour_when_its_rank_changes():
    """At 1 min the random walks rank differently than at 8 h: the colours follow the name."""
    short = covariance.covariance(IMU, np.arange(0.0, 61.0, 1.0), LAT)
    long = covariance.covariance(IMU, np.arange(0.0, 8 * 3600.0 + 1, 600.0), LAT)
    c1, order1 = _stack_colors(plots.error_budget(short))
    c2, order2 = _stack_colors(plots.error_budget(long))
    assert order1 != order2  # the ranks differ (otherwise the test proves nothing)
    for name in c1:
        assert c1[name] == c2[name] == plots.source_color(name)
    assert len(set(c1.values())) == len(c1)  # distinct sources, distinct colours


def test_one_time_axis_rule_in_every_figure():
    assert plots.time_axis(np.array([0.0, 120.0]))[1] == "s"
    assert plots.time_axis(np.array([0.0, 3600.0]))[1] == "min"
    assert plots.time_axis(np.array([0.0, 4 * 3600.0]))[1] == "h"
    cov = covariance.covariance(IMU, np.arange(0.0, 121.0, 1.0), LAT)
    fig = plots.error_budget(cov)
    assert fig.axes[-1].get_xlabel() == "time [s]"
    t = np.arange(0.0, 121.0, 1.0)
    fig = plots.position_errors(t, {"eps_a": t**2})
    assert fig.axes[0].get_xlabel() == "time [s]"
    assert np.allclose(fig.axes[0].get_lines()[0].get_xdata(), t)


def test_the_schuler_caption_appears_only_when_its_lines_are_drawn():
    from inspro import schuler

    for duration, drawn in ((120.0, False), (4 * 3600.0, True)):
        t = np.linspace(0.0, duration, 121)
        e = schuler.ChannelErrors(eps_g=0.01 * units.DEG_PER_HOUR)
        states = {"eps_g": schuler.propagate(e, t, LAT)}
        fig = plots.channel_responses(t, states)
        dotted = [ln for ln in fig.axes[-1].get_lines() if ln.get_linestyle() == ":"]
        assert bool(dotted) == drawn == ("Schuler period" in fig.axes[-1].get_xlabel())
        fig = plots.position_errors(t, {"eps_g": states["eps_g"].position})
        assert ("Schuler period" in fig.axes[0].get_xlabel()) == drawn


def test_monte_carlo_figure_pairs_each_statistic_with_its_prediction():
    t = np.arange(0.0, 121.0, 5.0)
    mc = montecarlo.monte_carlo(jax.random.PRNGKey(1), IMU, t, LAT, n_samples=400)
    fig = plots.monte_carlo_check(mc, length_unit="m")
    top, bottom = fig.axes[:2]
    lines = {ln.get_label(): ln for ln in top.get_lines()}
    for name, values in (("DRMS", mc.drms), ("R95", mc.r95)):
        sample, pred = lines[f"{name} Monte Carlo"], lines[f"{name} covariance"]
        # the Monte Carlo dashed over the solid prediction (issue 17: it hid under it)
        assert sample.get_color() == pred.get_color() and sample.get_linestyle() == "--"
        assert pred.get_linestyle() == "-" and sample.get_zorder() > pred.get_zorder()
        assert np.allclose(sample.get_ydata(), values)
    assert top.get_xlabel() == "" and bottom.get_xlabel().startswith("time [s]")


def test_legends_stand_beside_the_axes():
    fig = plots.error_budget(covariance.covariance(IMU, np.arange(0.0, 601.0, 10.0), LAT))
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig).draw()
    renderer = fig.canvas.get_renderer()
    for ax in fig.axes:
        legend = ax.get_legend()
        box = legend.get_window_extent(renderer)
        assert box.x0 >= ax.get_window_extent(renderer).x1 - 1  # right of the plotting area


class Recorder:
    def __init__(self):
        self.calls = []

    def start(self, total, desc):
        self.calls.append(("start", total, desc))

    def update(self, n=1):
        self.calls.append(("update", n))

    def close(self):
        self.calls.append(("close",))


def test_monte_carlo_reports_to_the_meter_it_is_given():
    rec = Recorder()
    montecarlo.monte_carlo(
        jax.random.PRNGKey(0), IMU, np.arange(0.0, 65.0, 1.0), LAT, n_samples=64, chunk=32,
        progress=rec,
    )  # fmt: skip
    assert rec.calls[0][0] == "start" and rec.calls[-1] == ("close",)
    total = rec.calls[0][1]
    assert sum(c[1] for c in rec.calls if c[0] == "update") == total > 1


def test_a_bad_progress_argument_is_refused():
    with pytest.raises(ValueError, match="progress='yes'; expected None, a bool or an object"):
        progress.as_meter("yes")
    assert isinstance(progress.as_meter(None), progress.NoProgress)
    assert isinstance(progress.as_meter(True), progress.TqdmProgress)


def test_the_allan_figure_reads_n_at_one_second_on_its_line_and_prints_the_terms():
    """A white-rate gyro log of known N: the N read-out (a diamond) sits at tau = 1 s on the
    fitted N line (N / sqrt(1 s) in deg/h), a dotted slope -1/2 line is drawn, the estimates
    have their interval band, and the panel prints N with its interval in deg/sqrt(h)."""
    from inspro import allan

    n = 0.15 * units.DEG_PER_SQRT_HOUR
    y = allan.simulate(1 << 15, 100.0, random_walk=n, seed=4)
    adev = allan.deviation(y, 100.0, axes=("gx",))
    f = allan.fit(adev, "gx")
    fig = plots.allan_fit(adev, {"gx": f}, {"gx": "gyro"})
    ax = fig.axes[0]
    diamonds = [ln for ln in ax.get_lines() if ln.get_marker() == "D"]
    at_one = [ln for ln in diamonds if ln.get_xdata()[0] == 1.0]
    assert len(at_one) == 1
    got = at_one[0].get_ydata()[0]
    assert got == pytest.approx(units.to(f.values["random_walk"], "deg/h"), rel=1e-12)
    assert got == pytest.approx(units.to(n, "deg/h"), rel=0.05)  # N of the log, in deg/h at 1 s
    dotted = [ln for ln in ax.get_lines() if ln.get_linestyle() == ":"]
    x, v = dotted[0].get_xdata(), dotted[0].get_ydata()
    assert np.polyfit(np.log(x), np.log(v), 1)[0] == pytest.approx(-0.5, abs=1e-9)
    assert ax.collections  # the interval band
    text = "\n".join(t.get_text() for t in ax.texts)
    assert f"N {units.to(f.values['random_walk'], 'deg/sqrt(h)'):.3g} (" in text
    assert "deg/sqrt(h)" in text
