"""A small table type shared by the sweeps: columns named with their units, a structured
array (``pandas.DataFrame(table.array())``) and aligned text."""

from __future__ import annotations

import dataclasses
import math

import numpy as np


@dataclasses.dataclass(frozen=True)
class Table:
    """One row per case; ``columns`` ``{name with unit: (N,) array}``; ``diagnoses`` (N,)
    a note per row ('' when there is nothing to say)."""

    columns: dict
    diagnoses: tuple

    def __len__(self) -> int:
        return len(self.diagnoses)

    def array(self) -> np.ndarray:
        """The table as a NumPy structured array (``pandas.DataFrame(t.array())`` works)."""
        dtype = [(k, v.dtype) for k, v in self.columns.items()]
        out = np.empty(len(self), dtype=dtype)
        for k, v in self.columns.items():
            out[k] = v
        return out

    def text(self) -> str:
        """The table as aligned text."""
        heads = list(self.columns)
        rows = []
        for i in range(len(self)):
            row = []
            for k in heads:
                v = self.columns[k][i]
                if isinstance(v, (bool, np.bool_)):
                    row.append("yes" if v else "no")
                elif isinstance(v, (float, np.floating)):
                    row.append("-" if not math.isfinite(v) else fmt(k, float(v)))
                else:
                    row.append(str(v))
            rows.append(row)
        return "\n".join(aligned(heads, rows))


def aligned(heads: list[str], rows: list[list[str]], right_from: int | None = None) -> list[str]:
    """Text columns under a rule of dashes, trailing blanks stripped: the one text-table
    writer. Columns left-aligned, those from index ``right_from`` on right-aligned (numbers).
    """
    width = [max(len(h), *(len(r[j]) for r in rows)) for j, h in enumerate(heads)]
    cut = len(heads) if right_from is None else right_from

    def line(cells):
        a = [c.ljust(w) for c, w in zip(cells[:cut], width[:cut], strict=True)]
        b = [c.rjust(w) for c, w in zip(cells[cut:], width[cut:], strict=True)]
        return "  ".join(a + b).rstrip()

    return [line(heads), "  ".join("-" * w for w in width), *(line(r) for r in rows)]


def fmt(name: str, v: float) -> str:
    """A cell: costs with thousands separators, a margin at the solver's round-off as 0."""
    if "cost" in name:
        return f"{v:,.0f}"
    if name.startswith("margin") and abs(v) < 1e-6:
        return "0"  # met with equality where active (the solver's last digits)
    return f"{v:.4g}"


def column(values: list) -> np.ndarray:
    """A column from Python values: bool, float, or text ('-' for None)."""
    if all(isinstance(v, bool) for v in values):
        return np.array(values, dtype=bool)
    if all(isinstance(v, (int, float)) for v in values):
        return np.array(values, dtype=float)
    return np.array(["-" if v is None else str(v) for v in values])
