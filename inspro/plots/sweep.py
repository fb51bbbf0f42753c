"""The figure of a trade study (:mod:`inspro.sweep`): its answer over two swept fields."""

from __future__ import annotations

import itertools
import json
import math
import textwrap
from pathlib import Path

import numpy as np
from matplotlib.colors import LogNorm, Normalize
from matplotlib.figure import Figure

from .style import source_color

#: The answer drawn, the first a sweep's table has.
METRICS = ("R95 at its end [m]", "R95 at the end [m]", "cost")
#: Panels at most (one per combination of the swept fields beyond the first two).
MAX_PANELS = 6


def _label(value) -> str:
    """A swept value, short: a list of spans as 'a to b', other lists comma-separated."""
    if isinstance(value, tuple):
        if all(isinstance(v, tuple) and len(v) == 2 for v in value):
            return "; ".join(f"{a} to {b}" for a, b in value)
        return ", ".join(_label(v) for v in value)
    if isinstance(value, dict):
        return json.dumps(value)
    return str(value)


def sweep_map(table, plan, *, title: str | None = None) -> Figure:
    """A heat map of the sweep's answer (the R95 at the end of the worst outage, or the
    budget's cost) over its first two swept fields with more than one value, one panel per
    combination of the others; each cell names its dominant source (its colour the
    source's everywhere) and a case that gave no answer is grey. One swept field: the
    answer over its values."""
    metric = next((m for m in METRICS if m in table.columns), None)
    if metric is None:
        raise ValueError("the sweep's table has no answer to draw (every case failed?)")
    axes = [(k, p, vals) for k, (p, vals) in enumerate(plan.axes) if len(vals) > 1]
    if not axes:
        raise ValueError("--plot needs a swept field with two or more values")
    shape = [len(v) for _p, v in plan.axes]
    value = np.asarray(table.columns[metric], dtype=float).reshape(shape)
    ok = (np.asarray(table.columns["status"]) == "ok").reshape(shape)
    source = np.asarray(table.columns.get("dominant source", ["-"] * len(table))).reshape(shape)
    unmet = np.zeros(len(table), dtype=bool)
    for name, col in table.columns.items():
        if name.endswith(" met"):
            unmet |= np.asarray(col) == False  # noqa: E712  (a text column: '-' where failed)
    unmet = unmet.reshape(shape)
    x_axis = axes[0]
    y_axis = axes[1] if len(axes) > 1 else None
    rest = axes[2:]
    panels = list(itertools.product(*(range(len(v)) for _k, _p, v in rest)))
    if len(panels) > MAX_PANELS:
        raise ValueError(
            f"--plot draws two swept fields and one panel per value of the others: "
            f"{len(panels)} panels; sweep at most {MAX_PANELS} combinations beyond two fields"
        )
    finite = value[ok & np.isfinite(value)]
    span = finite.max() / finite.min() if finite.size and finite.min() > 0 else 1.0
    norm = (
        LogNorm(finite.min(), finite.max())
        if span > 10
        else Normalize(finite.min() if finite.size else 0.0, finite.max() if finite.size else 1.0)
    )
    cols = min(len(panels), 3)
    rows = math.ceil(len(panels) / cols)
    fig = Figure(figsize=(5.2 * cols + 1.2, 4.2 * rows), layout="constrained")
    grid = fig.subplots(rows, cols, squeeze=False)
    image = None
    for n, panel in enumerate(panels):
        ax = grid[n // cols][n % cols]
        index: list = [0] * len(shape)
        for (k, _p, _v), j in zip(rest, panel, strict=True):
            index[k] = j
        ny = len(y_axis[2]) if y_axis else 1
        cells = np.full((ny, len(x_axis[2])), np.nan)
        for i, j in itertools.product(range(ny), range(len(x_axis[2]))):
            index[x_axis[0]] = j
            if y_axis:
                index[y_axis[0]] = i
            at = tuple(index)
            if ok[at]:
                cells[i, j] = value[at]
                name = str(source[at])
                words = textwrap.fill(name, 16)
                ax.text(j, i, f"{value[at]:.4g}\n{words}", ha="center", va="center", fontsize=8,
                        color="#b00000" if unmet[at] else "black",
                        fontweight="bold" if unmet[at] else "normal", bbox=dict(boxstyle="round,pad=0.2", fc="white",
                                                 ec=source_color(name), lw=2, alpha=0.85))  # fmt: skip
            else:
                ax.text(j, i, "no answer", ha="center", va="center", fontsize=8, color="0.3")
        image = ax.imshow(
            np.ma.masked_invalid(cells), norm=norm, cmap="viridis", origin="lower", aspect="auto"
        )
        ax.set_facecolor("0.85")
        ax.set_xticks(range(len(x_axis[2])), [_label(v) for v in x_axis[2]])
        ax.set_xlabel(plan.name_of(x_axis[1]))
        if y_axis:
            ax.set_yticks(range(ny), [_label(v) for v in y_axis[2]])
            ax.set_ylabel(plan.name_of(y_axis[1]))
        else:
            ax.set_yticks([])
        if rest:
            ax.set_title(
                ", ".join(
                    f"{plan.name_of(p)} = {_label(v[j])}"
                    for (_k, p, v), j in zip(rest, panel, strict=True)
                ),
                fontsize=9,
            )
    for n in range(len(panels), rows * cols):
        grid[n // cols][n % cols].set_visible(False)
    if image is not None:
        fig.colorbar(image, ax=grid.ravel().tolist(), label=metric, shrink=0.9)
    note = ", red where a requirement is not met" if unmet.any() else ""
    name = Path(plan.where).name
    fig.suptitle(title or f"{name}: {metric}, each case's dominant source{note}")
    return fig
