"""Figures (each function returns a :class:`matplotlib.figure.Figure`; nothing is shown or saved).

Figures are built without pyplot, so they work the same in scripts, notebooks and the CLI.
Save one with ``fig.savefig(path)`` (or the CLI's ``--plot``, which writes atomically).
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from . import schuler, units
from .earth import WGS84, Earth

__all__ = ["channel_responses", "position_errors"]

_LENGTH_UNITS = {"m": 1.0, "km": units.KM, "nmi": units.NMI}


def _mark_schuler(ax, t_end_h: float, earth: Earth) -> None:
    period_h = float(earth.schuler_period) / units.HOUR
    for k in range(1, int(t_end_h / period_h) + 1):
        ax.axvline(k * period_h, color="0.6", lw=0.8, ls=":", zorder=0)


def _time_axis(t):
    """(values, unit) for a time axis: minutes under 2 h, seconds under 10 min, else hours."""
    t = np.asarray(t, dtype=float)
    span = float(t[-1] - t[0]) if t.size else 0.0
    if span < 600:
        return t, "s"
    if span < 2 * units.HOUR:
        return t / 60.0, "min"
    return t / units.HOUR, "h"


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
    th = np.asarray(t) / units.HOUR
    fig = Figure(figsize=(8.5, 8.0), layout="constrained")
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
            else:
                ax.plot(th, y, lw=1.2, label=_label(name))
        ax.axhline(0.0, color="0.3", lw=0.5)
        _mark_schuler(ax, th[-1], earth)
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
    axes[-1].legend(fontsize=8, loc="upper left")
    axes[-1].set_xlabel("time [h]   (dotted: multiples of the Schuler period)")
    axes[-1].set_xlim(th[0], th[-1])
    if title:
        fig.suptitle(title)
    return fig


def position_errors(
    t,
    positions: dict[str, np.ndarray],
    *,
    earth: Earth = WGS84,
    length_unit: str = "nmi",
    log: bool = False,
    title: str | None = None,
) -> Figure:
    """|position error| vs time for several curves (sources, models, methods).

    Args:
        t: times [s], shape (n,).
        positions: ``{label: position error [m], shape (n,)}``.
        log: log-log axes (shows growth orders as slopes).
    """
    if length_unit not in _LENGTH_UNITS:
        raise ValueError(f"length_unit={length_unit!r}; expected one of {', '.join(_LENGTH_UNITS)}")
    th = np.asarray(t) / units.HOUR
    fig = Figure(figsize=(7.5, 4.5), layout="constrained")
    ax = fig.subplots()
    for label, x in positions.items():
        y = np.abs(np.asarray(x)) / _LENGTH_UNITS[length_unit]
        if log:
            ax.loglog(th[1:], y[1:], label=label)
        else:
            ax.plot(th, y, label=label)
    if not log:
        _mark_schuler(ax, th[-1], earth)
    ax.set_xlabel("time [h]")
    ax.set_ylabel(f"|position error| [{length_unit}]")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title)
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
    fig = Figure(figsize=(8.5, 7.5 if pareto is not None else 4.5), layout="constrained")
    axes = fig.subplots(2 if pareto is not None else 1, 1, squeeze=False)[:, 0]
    ax = axes[0]
    th = np.asarray(allocation.times) / units.HOUR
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
            label=f"{name} {allocation.specs_display.get(name, '')}",
        )
    for tc in allocation.critical_times:
        ax.axvline(tc / units.HOUR, color="tab:red", lw=0.6, alpha=0.5)
    ax.set_xlabel("time [h]   (red: active constraints)")
    ax.set_ylabel(f"position error [{length_unit}]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    if pareto is not None:
        s, c = (np.asarray(v, dtype=float) for v in pareto)
        ok = np.isfinite(c)
        ax2 = axes[1]
        ax2.semilogy(s[ok], c[ok], "o-", ms=3)
        ax2.axvline(1.0, color="0.5", ls=":")
        ax2.set_xlabel("bound / required bound")
        ax2.set_ylabel("minimum cost")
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
    th = np.asarray(t) / units.HOUR
    fig = Figure(figsize=(8.5, 8.0), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    for name, st in states.items():
        pos = np.asarray(st.position) / scale
        hor = np.asarray(st.horizontal) / scale
        style = {"color": "k", "lw": 1.6} if name == "total" else {"lw": 1.1}
        axes[0].plot(th, pos[:, 0], label=name, **style)
        axes[1].plot(th, pos[:, 1], **style)
        axes[2].plot(th, hor, **style)
    for ax, lab in zip(axes, ("north", "east", "horizontal"), strict=True):
        ax.set_ylabel(f"{lab} error [{length_unit}]")
        ax.axhline(0.0, color="0.3", lw=0.5)
        _mark_schuler(ax, th[-1], earth)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, loc="upper left")
    axes[-1].set_xlabel("time [h]")
    axes[-1].set_xlim(th[0], th[-1])
    if title:
        fig.suptitle(title)
    return fig


def model_comparison(comparison, *, length_unit: str = "nmi") -> Figure:
    """Single-channel vs 3D north error per source (:func:`inspro.compare_models`), with the
    time at which they part by the comparison's fraction marked."""
    scale = _LENGTH_UNITS[length_unit]
    th = np.asarray(comparison.t) / units.HOUR
    n = len(comparison.sources)
    fig = Figure(figsize=(8.5, 2.4 * n + 0.6), layout="constrained")
    axes = np.atleast_1d(fig.subplots(n, 1, sharex=True, squeeze=False)[:, 0])
    for ax, s in zip(axes, comparison.sources, strict=True):
        ax.plot(th, comparison.single[s] / scale, label="single channel", lw=1.4)
        ax.plot(th, comparison.full[s][:, 0] / scale, label="3D north", lw=1.2)
        ax.plot(th, comparison.full[s][:, 1] / scale, label="3D east", lw=0.9, ls="--")
        td = comparison.divergence_time[s]
        if np.isfinite(td):
            ax.axvline(td / units.HOUR, color="tab:red", lw=0.8)
            ax.text(
                td / units.HOUR,
                ax.get_ylim()[1],
                f" {100 * comparison.fraction:g} % apart",
                color="tab:red",
                fontsize=8,
                va="top",
            )
        ax.set_ylabel(f"{s} [{length_unit}]")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, loc="upper left")
    axes[-1].set_xlabel("time [h]")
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
    th, tunit = _time_axis(cov.t)
    idx = cov._horizontal_idx()
    fig = Figure(figsize=(8.5, 7.0), layout="constrained")
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    names = sorted(
        cov.contributions, key=lambda g: -sum(float(cov.contributions[g][-1, i, i]) for i in idx)
    )
    var = [sum(np.asarray(cov.contributions[g])[:, i, i] for i in idx) / scale**2 for g in names]
    ax1.stackplot(th, var, labels=names, alpha=0.85)
    ax1.set_ylabel(f"horizontal variance [{length_unit}^2]")
    ax1.legend(fontsize=8, loc="upper left")
    ax1.grid(alpha=0.3)
    ax2.plot(th, cov.drms / scale, color="k", label="DRMS (1-sigma radial)")
    ax2.plot(th, cov.cep50 / scale, label="CEP50")
    ax2.plot(th, cov.r95 / scale, label="R95")
    ax2.set_ylabel(f"horizontal error [{length_unit}]")
    ax2.set_xlabel(f"time [{tunit}]")
    ax2.grid(alpha=0.3)
    ax2.legend(fontsize=8, loc="upper left")
    if title:
        fig.suptitle(title)
    return fig
