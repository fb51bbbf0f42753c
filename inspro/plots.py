"""Figures (each function returns a :class:`matplotlib.figure.Figure`; nothing is shown or saved).

Figures are built without pyplot, so they work the same in scripts, notebooks and the CLI.
Save one with ``fig.savefig(path)`` (or the CLI's ``--plot``, which writes atomically).

Three rules hold in every figure: a source has one colour wherever it is drawn
(:func:`source_color`, by name, not by rank); the time axis is in s, min or h by the span
drawn (:func:`time_axis`); legends stand beside the axes, never over the curves.
"""

from __future__ import annotations

import math
import zlib

import numpy as np
from matplotlib.figure import Figure

from . import schuler, units
from .earth import WGS84, Earth

__all__ = [
    "aided_errors",
    "allan_fit",
    "budget_allocation",
    "channel_responses",
    "error_budget",
    "filter_tuning",
    "model_comparison",
    "monte_carlo_check",
    "motion_design",
    "ned_errors",
    "position_errors",
    "source_color",
    "study_errors",
    "time_axis",
]

_LENGTH_UNITS = {"m": 1.0, "km": units.KM, "nmi": units.NMI}

# One colour per source name, fixed: the budget and free-inertial sources, the covariance
# groups. Names not listed get a stable colour from their hash.
_PALETTE = (
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
    "#bcbd22", "#17becf", "#aec7e8", "#ffbb78", "#98df8a", "#ff9896", "#c5b0d5", "#c49c94",
    "#f7b6d2", "#dbdb8d", "#9edae5", "#393b79", "#637939", "#8c6d31", "#843c39", "#7b4173",
    "#5254a3", "#bd9e39", "#ad494a", "#a55194", "#6b6ecf", "#8ca252", "#e7ba52", "#d6616b",
)  # fmt: skip
_KNOWN = (
    "psi0", "eps_a", "eps_g", "eps_gz", "v0", "psi_z0",
    "gyro turn-on bias", "accel turn-on bias", "gyro bias instability",
    "accel bias instability", "gyro random walk", "accel random walk",
    "gyro rate random walk", "accel rate random walk", "gyro scale factor",
    "accel scale factor", "gyro misalignment", "accel misalignment", "initial attitude",
    "initial velocity", "initial position",
    "GNSS position noise", "GNSS velocity noise", "ZUPT noise", "non-holonomic constraint noise",
    "odometer noise", "baro noise", "heading noise", "odometer scale factor", "baro bias",
    "GNSS lever arm", "gyro g-sensitivity", "vehicle mounting misalignment",
)  # fmt: skip
_COLORS = {name: _PALETTE[i % len(_PALETTE)] for i, name in enumerate(_KNOWN)}


def source_color(name: str) -> str:
    """The colour of source ``name`` in every figure (a hex string): fixed for the known
    sources and covariance groups (``"eps_g"``, ``"accel misalignment"``, ...), a stable
    hash of the name otherwise. ``"total"`` is black.

    Examples:
        >>> from inspro import plots
        >>> plots.source_color("eps_g") == plots.source_color("eps_g"), plots.source_color("total")
        (True, 'k')
    """
    if name == "total":
        return "k"
    if name in _COLORS:
        return _COLORS[name]
    return _PALETTE[zlib.crc32(name.encode()) % len(_PALETTE)]


def time_axis(t):
    """(values, unit) for a time axis of times ``t`` [s]: seconds under 10 min, minutes
    under 2 h, hours beyond (the one rule of every figure)."""
    t = np.asarray(t, dtype=float)
    span = float(t[-1] - t[0]) if t.size else 0.0
    if span < 600:
        return t, "s"
    if span < 2 * units.HOUR:
        return t / 60.0, "min"
    return t / units.HOUR, "h"


_TIME_SCALE = {"s": 1.0, "min": 60.0, "h": units.HOUR}


_SCHULER_CAPTION = "   (dotted: multiples of the Schuler period)"


def _mark_schuler(ax, t_end: float, earth: Earth, unit: str = "h") -> str:
    """Dotted lines at multiples of the Schuler period (``t_end`` in ``unit``); returns the
    caption for the time axis, empty when the run is shorter than one period or longer than
    a dozen (nothing drawn: 34 lines on a 48 h plot hide the curves)."""
    period = float(earth.schuler_period) / _TIME_SCALE[unit]
    count = int(t_end / period)
    if count > 12:
        return ""
    for k in range(1, count + 1):
        ax.axvline(k * period, color="0.6", lw=0.8, ls=":", zorder=0)
    return _SCHULER_CAPTION if count else ""


def _legend_beside(fig, ax) -> None:
    """The legend of ``ax``'s curves outside the axes, right of the figure."""
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        fig.legend(handles, labels, loc="outside right upper", fontsize=8)


def _label(source: str) -> str:
    return f"{source} ({schuler.SOURCE_INFO[source][0]})"


def channel_responses(
    t,
    states: dict[str, schuler.ChannelState],
    *,
    earth: Earth = WGS84,
    length_unit: str = "nmi",
    title: str | None = None,
) -> Figure:
    """Tilt, velocity error and position error vs time for each source (the lecture notes'
    figures), with multiples of the Schuler period marked by dotted lines.

    Args:
        t: times [s], shape (n,).
        states: ``{source: ChannelState}`` with fields of shape (n,), e.g. from
            :func:`inspro.schuler.contributions`; a key ``"total"`` is drawn in black.
        earth: Earth used (for the Schuler period).
        length_unit: ``"m"``, ``"km"`` or ``"nmi"`` for the position panel.
        title: figure title.
    """
    if length_unit not in _LENGTH_UNITS:
        raise ValueError(f"length_unit={length_unit!r}; expected one of {', '.join(_LENGTH_UNITS)}")
    th, tunit = time_axis(t)
    fig = Figure(figsize=(10.0, 8.0), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    panels = (
        ("tilt", units.ARCSEC, "tilt psi [arcsec]"),
        ("velocity", 1.0, "velocity error [m/s]"),
        ("position", _LENGTH_UNITS[length_unit], f"position error [{length_unit}]"),
    )
    for ax, (field, scale, ylabel) in zip(axes, panels, strict=True):
        for name, state in states.items():
            y = np.asarray(getattr(state, field)) / scale
            if name == "total":
                ax.plot(th, y, color="k", lw=1.6, label="total")
            else:  # psi0 and eps_a coincide at the navigation-grade defaults: dash psi0
                style = "--" if name == "psi0" else "-"
                ax.plot(th, y, style, lw=1.2, color=source_color(name), label=_label(name))
        ax.axhline(0.0, color="0.3", lw=0.5)
        caption = _mark_schuler(ax, th[-1], earth, tunit)
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
    _legend_beside(fig, axes[0])
    axes[-1].set_xlabel(f"time [{tunit}]{caption}")
    axes[-1].set_xlim(th[0], th[-1])
    if title:
        fig.suptitle(title)
    _say_validity(axes[-1], float(np.asarray(t)[-1]), th)
    return fig


def _say_validity(ax, duration: float, th) -> None:
    """Shade the part of a single-channel figure past its range and say so on it."""
    from .local_level import SINGLE_CHANNEL_VALID, single_channel_note

    if single_channel_note(duration) is None:
        return
    start = SINGLE_CHANNEL_VALID / duration * float(th[-1])
    ax.axvspan(start, float(th[-1]), color="0.85", alpha=0.5, lw=0, zorder=0)
    ax.set_xlabel(
        f"{ax.get_xlabel()}\nshaded: the single channel past {SINGLE_CHANNEL_VALID / 3600:g} h,"
        " where the 3D model differs by tens of %"
    )


def position_errors(
    t,
    positions: dict[str, np.ndarray],
    *,
    earth: Earth = WGS84,
    length_unit: str = "nmi",
    log: bool = False,
    title: str | None = None,
    single_channel: bool = False,
) -> Figure:
    """|position error| vs time for several curves (sources, models, methods).

    Args:
        t: times [s], shape (n,).
        positions: ``{label: position error [m], shape (n,)}``.
        log: log-log axes (shows growth orders as slopes).
        single_channel: the curves are the single channel's: the part past its range
            (:data:`inspro.local_level.SINGLE_CHANNEL_VALID`) is shaded and said so.
    """
    if length_unit not in _LENGTH_UNITS:
        raise ValueError(f"length_unit={length_unit!r}; expected one of {', '.join(_LENGTH_UNITS)}")
    th, tunit = time_axis(t)
    fig = Figure(figsize=(9.0, 4.5), layout="constrained")
    ax = fig.subplots()
    for label, x in positions.items():
        y = np.abs(np.asarray(x)) / _LENGTH_UNITS[length_unit]
        color = _COLORS.get(label)  # a source keeps its colour; other curves cycle
        if log:
            ax.loglog(th[1:], y[1:], label=label, color=color)
        else:
            ax.plot(th, y, label=label, color=color)
    caption = "" if log else _mark_schuler(ax, th[-1], earth, tunit)
    ax.set_xlabel(f"time [{tunit}]{caption}")
    ax.set_ylabel(f"|position error| [{length_unit}]")
    ax.grid(alpha=0.3, which="both")
    _legend_beside(fig, ax)
    if title:
        ax.set_title(title)
    if single_channel:
        _say_validity(ax, float(np.asarray(t)[-1]), th)
    return fig


def monte_carlo_check(
    mc, *, earth: Earth = WGS84, length_unit: str = "nmi", title: str | None = None
) -> Figure:
    """DRMS, CEP50 and R95 of a Monte Carlo run (solid) over the covariance's prediction
    (dashed, same colour per statistic), with the sample's relative difference below and,
    shaded, the 2-sigma sampling error of an RMS from N normal samples (2 / sqrt(2 N)).

    Args:
        mc: an :class:`inspro.montecarlo.MonteCarlo` (its ``covariance`` is the prediction).
        earth: the Earth of the run (for the Schuler period marks).
    """
    if length_unit not in _LENGTH_UNITS:
        raise ValueError(f"length_unit={length_unit!r}; expected one of {', '.join(_LENGTH_UNITS)}")
    cov = mc.covariance
    th, tunit = time_axis(mc.t)
    scale = _LENGTH_UNITS[length_unit]
    fig = Figure(figsize=(9.0, 6.0), layout="constrained")
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=(3, 1.3))
    for (name, a, b), color in zip(
        (("DRMS", mc.drms, cov.drms), ("CEP50", mc.cep50, cov.cep50), ("R95", mc.r95, cov.r95)),
        ("C0", "C2", "C3"),
        strict=True,
    ):
        a, b = np.asarray(a), np.asarray(b)
        # the covariance thin and solid, the Monte Carlo dashed on top (they coincide)
        top.plot(th, b / scale, color=color, lw=1.0, label=f"{name} covariance", zorder=2)
        top.plot(th, a / scale, color=color, lw=2.0, ls="--", label=f"{name} Monte Carlo",
                 zorder=3, dashes=(4, 3), alpha=0.8)  # fmt: skip
        ok = b > 0
        bottom.plot(th[ok], 100 * (a[ok] / b[ok] - 1), color=color, lw=1.0, label=name)
    caption = _mark_schuler(top, th[-1], earth, tunit)
    top.set_ylabel(f"horizontal error [{length_unit}]")
    bottom.set_ylabel("MC / cov - 1 [%]")
    bottom.axhline(0.0, color="0.3", lw=0.5)
    band = 200.0 / math.sqrt(2.0 * mc.n_samples)  # 2 sigma of an RMS from N normal samples
    bottom.axhspan(-band, band, color="0.88", zorder=0)
    bottom.set_xlabel(f"time [{tunit}]   (grey: 2-sigma sampling error of the DRMS){caption}")
    for ax in (top, bottom):
        ax.grid(alpha=0.3)
    _legend_beside(fig, top)
    top.set_title(title or f"Monte Carlo ({mc.n_samples:,} samples) vs covariance")
    return fig


def budget_allocation(
    allocation, pareto=None, *, length_unit: str = "nmi", title: str | None = None
) -> Figure:
    """Bound vs achieved error with each source's contribution, and (optionally) the Pareto
    front of cost against the bound.

    Args:
        allocation: an :class:`inspro.budget.Allocation`.
        pareto: ``(bound_scales, costs)`` from :meth:`inspro.budget.Allocator.pareto`.
    """
    if length_unit not in _LENGTH_UNITS:
        raise ValueError(f"length_unit={length_unit!r}; expected one of {', '.join(_LENGTH_UNITS)}")
    scale = _LENGTH_UNITS[length_unit]
    fig = Figure(figsize=(10.0, 7.5 if pareto is not None else 4.5), layout="constrained")
    axes = fig.subplots(2 if pareto is not None else 1, 1, squeeze=False)[:, 0]
    ax = axes[0]
    th, tunit = time_axis(allocation.times)
    tscale = _TIME_SCALE[tunit]
    ax.plot(th, allocation.bound / scale, color="k", lw=2, ls="--", label="bound")
    label = "achieved" if allocation.feasible else "best achievable"
    ax.plot(
        th,
        allocation.achieved / scale,
        color="k",
        lw=1.6,
        label=f"{label} ({allocation.statistic})",
    )
    for name, c in allocation.contributions.items():
        ax.plot(
            th,
            np.asarray(c) / scale,
            lw=1.0,
            color=source_color(name),
            label=f"{name} {allocation.specs_display.get(name, '')}",
        )
    crit = np.asarray(allocation.critical_times, dtype=float)
    if crit.size:  # on the curve, where the bound is met with equality (not on the frame)
        on = np.interp(crit, allocation.times, allocation.achieved)
        ax.plot(crit / tscale, on / scale, "o", color="tab:red", ms=6, zorder=5,
                label="active constraint")  # fmt: skip
    ax.set_xlabel(f"time [{tunit}]")
    ax.set_ylabel(
        f"position error [{length_unit}]\n(sources: each one's share at the {allocation.statistic})"
    )
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    if pareto is not None:
        s, c = (np.asarray(v, dtype=float) for v in pareto)
        ok = np.isfinite(c)
        ax2 = axes[1]
        ax2.semilogy(s[ok], c[ok], "o-", ms=3)
        ax2.axvline(1.0, color="0.5", ls=":")
        ax2.set_xlabel("bound / required bound")
        ax2.set_ylabel("minimum cost\n(the cost models' currency)")
        ax2.set_title("Pareto front (infeasible scales omitted)", fontsize=10)
        ax2.grid(alpha=0.3, which="both")
    if title:
        fig.suptitle(title)
    return fig


def ned_errors(
    t,
    states: dict,
    *,
    earth: Earth = WGS84,
    length_unit: str = "nmi",
    title: str | None = None,
) -> Figure:
    """North, east and horizontal position error vs time for each entry of ``states``
    (``{label: inspro.local_level.NavErrors}`` with fields of shape (T, 3); a ``"total"``
    entry is drawn in black). Dotted: multiples of the Schuler period."""
    if length_unit not in _LENGTH_UNITS:
        raise ValueError(f"length_unit={length_unit!r}; expected one of {', '.join(_LENGTH_UNITS)}")
    scale = _LENGTH_UNITS[length_unit]
    th, tunit = time_axis(t)
    fig = Figure(figsize=(10.0, 8.0), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    others = 0  # curves that are not sources (cases, runs) take the colour cycle in order
    for name, st in states.items():
        pos = np.asarray(st.position) / scale
        hor = np.asarray(st.horizontal) / scale
        if name == "total" or name in _COLORS:
            color = source_color(name)
        else:
            color, others = f"C{others % 10}", others + 1
        style = {"color": color, "lw": 1.6 if name == "total" else 1.1}
        label = _label(name) if name in schuler.SOURCE_INFO else name
        axes[0].plot(th, pos[:, 0], label=label, **style)
        axes[1].plot(th, pos[:, 1], **style)
        axes[2].plot(th, hor, **style)
    for ax, lab in zip(axes, ("north", "east", "horizontal"), strict=True):
        ax.set_ylabel(f"{lab} error [{length_unit}]")
        ax.axhline(0.0, color="0.3", lw=0.5)
        caption = _mark_schuler(ax, th[-1], earth, tunit)
        ax.grid(alpha=0.3)
    _legend_beside(fig, axes[0])
    axes[-1].set_xlabel(f"time [{tunit}]{caption}")
    axes[-1].set_xlim(th[0], th[-1])
    if title:
        fig.suptitle(title)
    return fig


def model_comparison(comparison, *, length_unit: str = "nmi", title: str | None = None) -> Figure:
    """Single-channel vs 3D north error per source (:func:`inspro.compare_models`), with the
    time at which they part by the comparison's fraction marked."""
    scale = _LENGTH_UNITS[length_unit]
    th, tunit = time_axis(comparison.t)
    tscale = _TIME_SCALE[tunit]
    n = len(comparison.sources)
    fig = Figure(figsize=(10.0, 2.4 * n + 0.6), layout="constrained")
    axes = np.atleast_1d(fig.subplots(n, 1, sharex=True, squeeze=False)[:, 0])
    for ax, s in zip(axes, comparison.sources, strict=True):
        ax.plot(th, comparison.single[s] / scale, label="single channel", lw=1.4)
        ax.plot(th, comparison.full[s][:, 0] / scale, label="3D north", lw=1.2)
        ax.plot(th, comparison.full[s][:, 1] / scale, label="3D east", lw=0.9, ls="--")
        td = comparison.divergence_time[s]
        if np.isfinite(td):
            ax.axvline(td / tscale, color="tab:red", lw=0.8)
            ax.text(
                td / tscale,
                ax.get_ylim()[1],
                f" {100 * comparison.fraction:g} % apart",
                color="tab:red",
                fontsize=8,
                va="top",
            )
        ax.set_ylabel(f"{s} [{length_unit}]")
        ax.grid(alpha=0.3)
    _legend_beside(fig, axes[0])
    axes[-1].set_xlabel(f"time [{tunit}]")
    if title:
        fig.suptitle(title)
    return fig


def error_budget(cov, *, length_unit: str = "nmi", title: str | None = None) -> Figure:
    """Stacked contributions of each independent source to the horizontal error variance
    over time (they add), with the DRMS, CEP50 and R95 of the 2-D distribution on top.

    Args:
        cov: an :class:`inspro.covariance.Covariance`.
    """
    if length_unit not in _LENGTH_UNITS:
        raise ValueError(f"length_unit={length_unit!r}; expected one of {', '.join(_LENGTH_UNITS)}")
    scale = _LENGTH_UNITS[length_unit]
    th, tunit = time_axis(cov.t)
    idx = cov.horizontal_index
    fig = Figure(figsize=(10.0, 7.0), layout="constrained")
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    names = sorted(
        cov.contributions, key=lambda g: -sum(float(cov.contributions[g][-1, i, i]) for i in idx)
    )
    var = [sum(np.asarray(cov.contributions[g])[:, i, i] for i in idx) / scale**2 for g in names]
    ax1.stackplot(th, var, labels=names, colors=[source_color(g) for g in names], alpha=0.85)
    ax1.set_ylabel(f"horizontal variance [{length_unit}^2]")
    ax1.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax1.grid(alpha=0.3)
    ax2.plot(th, cov.drms / scale, color="k", label="DRMS (1-sigma radial)")
    ax2.plot(th, cov.cep50 / scale, label="CEP50")
    ax2.plot(th, cov.r95 / scale, label="R95")
    ax2.set_ylabel(f"horizontal error [{length_unit}]")
    ax2.set_xlabel(f"time [{tunit}]")
    ax2.grid(alpha=0.3)
    ax2.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    if title:
        fig.suptitle(title)
    return fig


def study_errors(result, *, length_unit: str = "nmi", title: str | None = None) -> Figure:
    """The error at the study's statistic through the whole mission with the allocated
    specs, each source's contribution and the bound, from a
    :class:`inspro.budget.StudyResult` made with ``curve_points`` (same model, alignment
    and rule as its allocation: the curve passes through the allocation's ``achieved`` at
    every constraint time)."""
    if length_unit not in _LENGTH_UNITS:
        raise ValueError(f"length_unit={length_unit!r}; expected one of {', '.join(_LENGTH_UNITS)}")
    if result.curve_times is None:
        raise ValueError("result has no curves: run_study(..., curve_points=N) makes them")
    scale = _LENGTH_UNITS[length_unit]
    alloc = result.allocation
    th, tunit = time_axis(result.curve_times)
    tscale = _TIME_SCALE[tunit]
    fig = Figure(figsize=(10.0, 4.8), layout="constrained")
    ax = fig.subplots()
    ax.plot(alloc.times / tscale, alloc.bound / scale, color="k", lw=2, ls="--", label="bound")
    ax.plot(th, result.curve_achieved / scale, color="k", lw=1.6,
            label=f"achieved ({alloc.statistic})")  # fmt: skip
    for name, c in result.curve_contributions.items():
        ax.plot(th, np.asarray(c) / scale, lw=1.0, color=source_color(name),
                label=f"{name} {alloc.specs_display.get(name, '')}")  # fmt: skip
    for tc in alloc.critical_times:
        ax.axvline(tc / tscale, color="tab:red", lw=0.6, alpha=0.5)
    m = result.study.mission
    ax.set_xlabel(f"time [{tunit}]   (red: active constraints)")
    ax.set_ylabel(f"position error [{length_unit}]")
    ax.set_xlim(0.0, m.duration / tscale)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.set_title(
        title
        or f"{m.model} model, alignment {m.alignment}: the allocated specs through the mission",
        fontsize=10,
    )
    return fig


def aided_errors(
    run, requirements=(), *, length_unit: str = "m", title: str | None = None
) -> Figure:
    """The filtered INS through a mission: true R95 and DRMS beside the filter's own DRMS
    (dashed), the outages shaded, each requirement's bound; below, each source's share of
    the horizontal variance (stacked; they add to 1).

    Args:
        run: an :class:`inspro.aided.AidedCovariance` (with its per-source budget).
        requirements: :class:`inspro.aided.mission.MissionRequirement` s to draw.
    """
    if length_unit not in _LENGTH_UNITS:
        raise ValueError(f"length_unit={length_unit!r}; expected one of {', '.join(_LENGTH_UNITS)}")
    scale = _LENGTH_UNITS[length_unit]
    th, tunit = time_axis(run.t)
    k = _TIME_SCALE[tunit]
    fig = Figure(figsize=(10.0, 7.0), layout="constrained")
    ax1, ax2 = fig.subplots(2, 1, sharex=True, height_ratios=(3, 2))
    for n, o in enumerate(run.outages):
        for ax in (ax1, ax2):
            ax.axvspan(
                o.start / k,
                o.end / k,
                color="0.9",
                zorder=0,
                label="outage" if n == 0 and ax is ax1 else None,
            )
    ax1.plot(th, run.r95 / scale, color="C3", lw=1.4, label="R95 (true)")
    ax1.plot(th, run.drms / scale, color="k", lw=1.4, label="DRMS (true)")
    ax1.plot(th, run.drms_filter / scale, color="k", lw=1.0, ls="--", label="DRMS (filter's own)")
    for req in requirements:
        if req.kind == "rate":  # a bound that grows from its start on
            on = req.mask(run.t, run.outages)
            ax1.plot(th[on], req.bound_at(run.t[on]) / scale, color="C0", lw=1.0, ls=":",
                     label=req.describe())  # fmt: skip
        else:
            ax1.axhline(req.bound / scale, color="C0", lw=1.0, ls=":", label=req.describe())
    ax1.set_ylabel(f"horizontal error [{length_unit}]")
    ax1.grid(alpha=0.3)
    ax1.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    total = run.drms**2  # the horizontal variance [m^2]
    variance = run.horizontal_variance
    names = sorted(variance, key=lambda g: -float(np.max(variance[g])))
    share = [variance[g] / np.maximum(total, 1e-300) for g in names]
    ax2.stackplot(th, share, labels=names, colors=[source_color(g) for g in names], alpha=0.85)
    ax2.set_ylim(0.0, 1.0)
    handles, labels = ax2.get_legend_handles_labels()  # top of the legend = top of the stack
    ax2.set_ylabel("share of horizontal variance")
    ax2.set_xlabel(f"time [{tunit}]" + ("   (grey: outages)" if run.outages else ""))
    ax2.grid(alpha=0.3)
    ax2.legend(
        handles[::-1], labels[::-1], fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0)
    )
    if title:
        fig.suptitle(title)
    return fig


def motion_design(design, *, length_unit: str = "m", title: str | None = None) -> Figure:
    """A designed manoeuvre (:class:`inspro.aided.MotionDesign`): left, the path as given
    and as designed (north over east, the outages thick); right, the minimised statistic
    through the mission for both, the outages shaded."""
    if length_unit not in _LENGTH_UNITS:
        raise ValueError(f"length_unit={length_unit!r}; expected one of {', '.join(_LENGTH_UNITS)}")
    scale = _LENGTH_UNITS[length_unit]
    before, after = design.covariance_before, design.covariance_after
    th, tunit = time_axis(before.t)
    k = _TIME_SCALE[tunit]
    fig = Figure(figsize=(11.0, 4.8), layout="constrained")
    ax1, ax2 = fig.subplots(1, 2, width_ratios=(1, 1.4))
    out = np.zeros(before.t.shape, bool)
    for o in before.outages:
        out |= (before.t >= o.start) & (before.t <= o.end)
    paths = (("as given", "0.55", design.given), ("designed", "C0", design.legs))
    for label, color, legs in paths:
        env = legs.environment(before.t)
        east, north = np.asarray(env["east"]), np.asarray(env["north"])
        ax1.plot(east, north, color=color, lw=1.2, label=label)
        ax1.plot(np.where(out, east, np.nan), np.where(out, north, np.nan), color=color, lw=3.5)
    ax1.plot([0.0], [0.0], "ko", ms=4, label="start")
    ax1.set_aspect("equal", adjustable="datalim")
    ax1.set_xlabel("east [m]   (thick: outages)")
    ax1.set_ylabel("north [m]")
    ax1.grid(alpha=0.3)
    ax1.legend(fontsize=8)
    for n, o in enumerate(before.outages):
        ax2.axvspan(
            o.start / k, o.end / k, color="0.9", zorder=0, label="outage" * (n == 0) or None
        )
    stat = design.statistic.upper()
    ax2.plot(th, getattr(before, design.statistic) / scale, color="0.55", lw=1.4, label="as given")
    ax2.plot(th, getattr(after, design.statistic) / scale, color="C0", lw=1.4, label="designed")
    ax2.axvline(design.time / k, color="k", lw=0.8, ls=":", label="minimised here")
    ax2.set_xlabel(f"time [{tunit}]")
    ax2.set_ylabel(f"horizontal {stat} [{length_unit}]")
    ax2.grid(alpha=0.3)
    ax2.legend(fontsize=8, loc="upper left")
    if title:
        fig.suptitle(title)
    return fig


def filter_tuning(tuning, *, length_unit: str = "m", title: str | None = None) -> Figure:
    """A tuned filter (:class:`inspro.aided.FilterTuning`), on the first truth: left, the true
    horizontal DRMS (solid) and the filter's own (dashed), as given and tuned, the outages
    shaded; right, their ratio true / filter with the consistency bound."""
    if length_unit not in _LENGTH_UNITS:
        raise ValueError(f"length_unit={length_unit!r}; expected one of {', '.join(_LENGTH_UNITS)}")
    scale = _LENGTH_UNITS[length_unit]
    before, after = tuning.covariance_before, tuning.covariance_after
    th, tunit = time_axis(before.t)
    k = _TIME_SCALE[tunit]
    fig = Figure(figsize=(11.0, 4.6), layout="constrained")
    ax1, ax2 = fig.subplots(1, 2)
    for ax in (ax1, ax2):
        for n, o in enumerate(before.outages):
            ax.axvspan(o.start / k, o.end / k, color="0.9", zorder=0,
                       label="outage" * (n == 0) or None)  # fmt: skip
    for label, color, c in (("given", "0.45", before), ("tuned", "C0", after)):
        ax1.plot(th, c.drms / scale, color=color, lw=1.5, label=f"true, {label}")
        ax1.plot(th, c.drms_filter / scale, color=color, lw=1.2, ls="--",
                 label=f"filter's own, {label}")  # fmt: skip
        ratio = c.drms[1:] / np.maximum(c.drms_filter[1:], 1e-300)
        ax2.plot(th[1:], ratio, color=color, lw=1.4, label=label)
    if tuning.consistency is not None:
        ax2.axhline(1 + tuning.consistency, color="k", lw=0.9, ls=":", label="consistency bound")
    ax1.axvline(tuning.time / k, color="k", lw=0.8, ls=":")
    ax1.set_xlabel(f"time [{tunit}]   (dotted: where the objective is taken)")
    ax1.set_ylabel(f"horizontal DRMS [{length_unit}]")
    ax2.set_xlabel(f"time [{tunit}]")
    ax2.set_ylabel("true / filter DRMS (> 1: overconfident)")
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper left")
    if title:
        fig.suptitle(title)
    return fig


def allan_fit(adev, fits, kinds, spec=None, *, confidence: float = 0.95) -> Figure:
    """Allan deviation of a log, one panel per kind of sensor (gyros in deg/h, accelerometers
    in ug): the estimates with their ``confidence`` intervals (bars), the fitted IEEE 952
    model (dashed) and, when ``spec`` is given, the theoretical curve of the spec made from
    the fit (thin; :func:`inspro.sensors.allan_deviation`, bias instability as Gauss-Markov).

    Args:
        adev: an :class:`inspro.allan.AllanDeviation`.
        fits: ``{axis: NoiseFit}``.
        kinds: ``{axis: "gyro" | "accel"}``.
        spec: an :class:`inspro.sensors.IMUSpec` (axes named gx..gz, ax..az), optional.
    """
    from .allan.spec import RATE_UNITS
    from .sensors import allan_deviation

    groups = [k for k in ("gyro", "accel") if k in kinds.values()]
    fig = Figure(figsize=(6.0 * len(groups) + 1.5, 4.8), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(groups)))
    lo, hi = adev.interval(confidence)
    dense = np.geomspace(adev.tau[0], adev.tau[-1], 200)
    for ax, kind in zip(axes, groups, strict=True):
        scale = units.to(1.0, RATE_UNITS[kind])
        for n, (i, a) in enumerate((i, a) for i, a in enumerate(adev.axes) if kinds[a] == kind):
            c = f"C{n}"
            d = adev.deviation[i] * scale
            err = np.stack([d - lo[i] * scale, hi[i] * scale - d])
            ax.errorbar(adev.tau, d, yerr=err, fmt="o", ms=3, color=c, lw=0.8, label=a)
            if a in fits:
                ax.loglog(dense, fits[a].model(dense) * scale, color=c, ls="--", lw=1.0)
            if spec is not None and a[-1:] in "xyz" and a[:1] in "ga":
                sensor = spec.gyro if kind == "gyro" else spec.accel
                curve = allan_deviation(sensor, dense, axis="xyz".index(a[-1]))
                ax.loglog(dense, curve * scale, color=c, lw=0.6, alpha=0.7)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("averaging time tau [s]")
        ax.set_ylabel(f"Allan deviation [{RATE_UNITS[kind]}]")
        ax.set_title(f"{'gyros' if kind == 'gyro' else 'accelerometers'}")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8, loc="upper right")
    fig.suptitle(
        f"points: estimates with {100 * confidence:g} % intervals; dashed: IEEE 952 fit"
        + ("; thin: the spec (Gauss-Markov instability)" if spec is not None else ""),
        fontsize=9,
    )
    return fig
