"""The cost model of one error source's spec (:class:`SourceBudget`) and its TOML table
(``[sources.NAME]``), shared by the budget's study files (:mod:`inspro.budget`, where it is
public) and the aided mission files (:mod:`inspro.aided`), below both so that reading a
mission does not import the budget layer."""

from __future__ import annotations

import dataclasses
import math

from ._files import check_keys, parse_value

__all__ = ["COST_KEYS", "SourceBudget", "parse_source"]

#: The keys of a ``[sources.NAME]`` table that set its cost model (a study's may also tie
#: sources together and give a correlation time).
COST_KEYS = ("fixed", "reference", "cost", "exponent", "lower", "upper")


@dataclasses.dataclass(frozen=True)
class SourceBudget:
    """Cost model and limits of one error source (SI units).

    cost(s) = cost x (reference / s)^exponent for lower <= s <= upper; or a fixed spec.

    Attributes:
        reference: spec at which ``cost`` applies [SI unit of the source].
        cost: cost at the reference (any currency; the tool asserts none).
        exponent: p > 0; 1 means ten times better costs ten times more.
        lower: best spec available (technology limit) [SI]; default reference / 1e3.
        upper: worst acceptable spec [SI]; default reference x 1e3.
        fixed: a given spec [SI] (e.g. a chosen accelerometer): not allocated, but it
            consumes part of the budget.
        tie: the sources this one spec applies to, for a part that carries several (e.g.
            ``("eps_g", "eps_gz")``: one gyro-triad spec for the level and azimuth gyros);
            the entry's key is then the part's name, and the tied sources are independent
            errors of that one sigma (or bound).
        correlation_time: [s] of a bias-instability source (``gyro_instability``,
            ``accel_instability``; Gauss-Markov); default 1 h.
    """

    reference: float = 1.0
    cost: float = 0.0
    exponent: float = 1.0
    lower: float | None = None
    upper: float | None = None
    fixed: float | None = None
    tie: tuple[str, ...] | None = None
    correlation_time: float | None = None

    def __post_init__(self):
        if self.tie is not None and (
            isinstance(self.tie, str) or len(self.tie) < 2 or len(set(self.tie)) != len(self.tie)
        ):
            raise ValueError(f"tie={self.tie!r} must name two or more different sources")
        if self.correlation_time is not None and not (
            math.isfinite(self.correlation_time) and self.correlation_time > 0
        ):
            raise ValueError(f"correlation_time={self.correlation_time!r} s must be positive")
        if self.fixed is not None:
            if not (math.isfinite(self.fixed) and self.fixed >= 0):
                raise ValueError(f"fixed={self.fixed!r} must be a finite spec >= 0")
            return
        for name in ("reference", "cost", "exponent"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name}={v!r} must be a finite positive number")
        lo, hi = self.limits
        if not (0 < lo <= hi and math.isfinite(hi)):
            raise ValueError(f"limits conflict: lower={lo!r} must be positive and <= upper={hi!r}")

    @property
    def limits(self) -> tuple[float, float]:
        lo = self.reference / 1e3 if self.lower is None else self.lower
        hi = self.reference * 1e3 if self.upper is None else self.upper
        return lo, hi

    def cost_of(self, spec: float) -> float:
        if self.fixed is not None:
            return 0.0
        return self.cost * (self.reference / spec) ** self.exponent


def parse_source(body: dict, dim: str, here: str, where: str, extra: dict | None = None):
    """A :class:`SourceBudget` from a ``[sources.NAME]`` table (values of dimension ``dim``):
    a ``fixed`` spec, or ``reference`` and ``cost`` with ``exponent``, ``lower``, ``upper``."""
    extra = extra or {}
    check_keys(body, COST_KEYS, f"{where}: [{here}]")
    if "fixed" in body and len(body) > 1:
        others = ", ".join(k for k in body if k != "fixed")
        raise ValueError(
            f"{where}: [{here}] has 'fixed' and {others}: a fixed spec has no cost model"
        )
    for key in ("fixed", "reference", "lower", "upper"):  # the user's text, not its SI value
        if key in body and not parse_value(body, key, dim, here) >= (
            0.0 if key == "fixed" else 1e-300
        ):
            need = ">= 0" if key == "fixed" else "> 0"
            raise ValueError(f"{where}: [{here}] {key} = {body[key]!r} must be {need}")
    if "fixed" in body:
        return SourceBudget(fixed=parse_value(body, "fixed", dim, here), **extra)
    for key in ("reference", "cost"):
        if key not in body:
            raise ValueError(f"{where}: [{here}] needs {key!r} (or 'fixed')")
    for key in ("cost", "exponent"):
        value = body.get(key, 1.0)
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ValueError(f"{where}: {here}.{key} = {value!r} must be a number")
    try:
        return SourceBudget(
            reference=parse_value(body, "reference", dim, here),
            cost=float(body["cost"]),
            exponent=float(body.get("exponent", 1.0)),
            lower=parse_value(body, "lower", dim, here) if "lower" in body else None,
            upper=parse_value(body, "upper", dim, here) if "upper" in body else None,
            **extra,
        )
    except ValueError as err:
        raise ValueError(f"{where}: [{here}]: {err}") from None
