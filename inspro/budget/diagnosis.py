"""Why an allocation is infeasible, in words: the prose of :class:`.allocate.Allocation`'s
``diagnosis``, in the units the study speaks (nmi and hours for a free-inertial study,
metres and seconds or minutes for an aided mission)."""

from __future__ import annotations

from .. import units

__all__ = ["infeasible"]


def infeasible(
    t: float, bound: float, errors: dict, total: float, fixed_total: float | None, show,
    fixed: tuple, length: str = "nmi", statistic: str = "",
) -> str:  # fmt: skip
    """The reason at the worst time ``t`` [s]: the bound [m] there, and either the fixed
    sources alone (``fixed_total`` [m], when they exceed it) or every source at its best
    spec (``total`` [m]), with each one's contribution (``errors``: ``{source: m}``) and
    spec (``show(source)``), in ``length`` units; ``statistic`` names what the bound and
    the errors are when they are not the requirement's own (an aided mission's: the DRMS)."""

    def ln(m: float, digits: int = 4) -> str:
        return f"{units.to(m, length):.{digits}g} {length}"

    what = f" {statistic}" if statistic else ""
    where = f"at t = {units.show_time(t)} the bound is {ln(bound)}{what}"
    if fixed_total is not None and fixed_total > bound:
        shares = sorted(fixed, key=lambda s: -errors[s])
        parts = ", ".join(f"{s} = {show(s)}: {ln(errors[s], 3)}" for s in shares)
        return f"infeasible: {where}, but the fixed sources alone give {ln(fixed_total)} ({parts})"
    order = sorted(errors, key=lambda s: -errors[s])[:3]
    parts = ", ".join(
        f"{s} ({'fixed' if s in fixed else 'at limit'} {show(s)}): {ln(errors[s], 3)}"
        for s in order
    )
    return (
        f"infeasible: {where}, but even with every free source at its best available spec "
        f"(its lower limit) the error is {ln(total)}; largest contributions: {parts}"
    )
