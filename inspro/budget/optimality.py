"""The allocation's optimum to round-off, and duals that do not depend on it.

The program (normalised variables u, see :mod:`.allocate`) is

    minimise sum_i c_i u_i^-q_i  subject to  W u <= rhs,  lo <= u <= hi,

convex with a diagonal Hessian. The interior-point solver stops ~1e-8 from its optimum (the
same rows, equal to the last bit, gave costs 5e-8 apart on two CPU code paths, and specs
1e-4 apart along flat directions); :func:`newton_polished` takes its answer to the round-off
of the optimality (KKT) conditions. :func:`merged_duals` keeps one row a peak where the
dense re-check put several constraint times on the same peak of error / bound;
:func:`peaks_above` finds the times the re-check adds; :func:`compiled_problem` keeps one
compiled cvxpy problem per shape and cost model for every allocator that has them.
"""

from __future__ import annotations

import threading
from typing import NamedTuple

import cvxpy as cp
import numpy as np
import scipy.optimize

__all__ = ["Program", "compiled_problem", "merged_duals", "newton_polished", "peaks_above"]


class Program(NamedTuple):
    """The cost and the limits of the normalised variables: cost sum_i c_i u_i^-q_i,
    lo <= u <= hi ((n,) arrays each)."""

    cost: np.ndarray
    exponent: np.ndarray
    lo: np.ndarray
    hi: np.ndarray

    def inside(self, u: np.ndarray) -> np.ndarray:
        """The variables strictly inside their limits (to 1e-9)."""
        return (u > self.lo * (1 + 1e-9)) & (u < self.hi * (1 - 1e-9))


def merged_duals(times, grid, u, w, slack, lam, active, program: Program):
    """``(lam, active)`` with one row a peak of error / bound.

    The refinement chases the peak of error / bound between the mission's constraint times
    ``grid``, so several active rows (added times and the mission's times beside them) may
    sit on the same peak, closer than the mission's spacing: nearly equal rows, whose
    interior-point duals split in a way set by round-off (even their sum moved by ~5e-3).
    Each such cluster keeps one row, the tightest; the duals of the kept rows come from the
    stationarity condition at the solution, sum_t lam_t w_t = -grad cost(u) on the
    variables inside their limits (non-negative least squares). Where that is not
    determined (more kept rows than such variables, or a residual above 1e-6 of the
    gradient) the clusters' summed duals are kept. Unchanged where no time was added."""
    idx = np.flatnonzero(active)
    if grid.size < 2 or np.all(np.isin(times[idx], grid)):
        return lam, active
    gap = 0.999 * float(np.min(np.diff(grid)))  # two mission times are two rows
    groups = np.split(idx, np.flatnonzero(np.diff(times[idx]) >= gap) + 1)
    if all(g.size == 1 for g in groups):
        return lam, active
    reps = np.array([g[np.argmin(slack[g])] for g in groups])
    c, q = program.cost, program.exponent
    grad = c * q * u ** (-q - 1.0)  # -d cost / d u
    inside = program.inside(u)
    merged = np.array([lam[g].sum() for g in groups])
    if reps.size <= int(inside.sum()):
        sol, resid = scipy.optimize.nnls(w[reps][:, inside].T, grad[inside])
        if resid <= 1e-6 * float(np.linalg.norm(grad[inside])):
            merged = sol
    out = np.zeros_like(lam)
    out[reps] = merged
    return out, out > 0


def newton_polished(u, w, rhs, lam, active, program: Program, iterations: int = 12):
    """``(u, lam, active)``: the solver's answer taken to the round-off of its optimality
    conditions.

    With the active rows that carry a dual above 1e-9 of the largest held as equalities and
    the variables at their limits held there, Newton's method on the stationarity and
    equality conditions (a diagonal Hessian; the least-squares step, so equal rows share
    their dual) converges quadratically from the solver's answer. The result replaces it
    only when Newton converged (a step below 1e-13 of u within ``iterations``) and is still
    a KKT point: u within its limits, duals >= 0, every row met to 1e-12; else the solver's
    answer is returned as it was."""
    rows = np.flatnonzero(active & (lam > 1e-9 * float(np.max(lam, initial=0.0))))
    inside = program.inside(u)
    nf, nr = int(inside.sum()), rows.size
    if nr == 0 or nr > nf:
        return u, lam, active
    c, q = program.cost[inside], program.exponent[inside]
    x, mu = u.copy(), lam[rows].copy()
    a = w[rows][:, inside]
    for _ in range(iterations):
        xi = x[inside]
        grad = -c * q * xi ** (-q - 1.0)
        hess = c * q * (q + 1.0) * xi ** (-q - 2.0)
        kkt = np.block([[np.diag(hess), a.T], [a, np.zeros((nr, nr))]])
        res = np.concatenate([grad + a.T @ mu, w[rows] @ x - rhs[rows]])
        try:  # least squares: equal rows (a repeated time) leave the system singular
            step = np.linalg.lstsq(kkt, -res, rcond=None)[0]
        except np.linalg.LinAlgError:
            return u, lam, active
        if not np.all(np.isfinite(step)):
            return u, lam, active
        x[inside] = xi + step[:nf]
        mu = mu + step[nf:]
        if np.max(np.abs(step[:nf]) / x[inside]) < 1e-13:
            break
    else:
        return u, lam, active
    ok = (
        np.all(x >= program.lo * (1 - 1e-12))
        and np.all(x <= program.hi * (1 + 1e-12))
        and np.all(mu >= 0)
        and np.all(w @ x <= rhs + 1e-12 * np.maximum(np.abs(rhs), 1.0))
    )
    if not ok:
        return u, lam, active
    out = np.zeros_like(lam)
    out[rows] = mu
    return x, out, out > 0


def peaks_above(t, ratio, level: float, most: int) -> np.ndarray:
    """Times [s] to add to the constraint set: the peaks of ``ratio`` (error / bound on the
    uniform re-check grid ``t``) whose top exceeds ``level`` (the ``most`` highest), and an
    end of the grid where the ratio there does. The parabola through the three grid values
    around a peak puts it between grid points, and its top may exceed ``level`` where no
    grid value does."""
    inner = np.arange(1, len(t) - 1)
    peak = inner[(ratio[inner] >= ratio[inner - 1]) & (ratio[inner] >= ratio[inner + 1])]
    y0, y1, y2 = ratio[peak - 1], ratio[peak], ratio[peak + 1]
    den = y0 - 2 * y1 + y2
    frac = np.clip(np.where(den < 0, 0.5 * (y0 - y2) / np.where(den < 0, den, -1.0), 0.0),
                   -0.5, 0.5)  # fmt: skip
    top = np.maximum(y1 + 0.25 * (y2 - y0) * frac, y1)
    keep = top > level
    peak, frac, top = peak[keep], frac[keep], top[keep]
    order = np.argsort(-top)[:most]
    out = t[peak[order]] + frac[order] * (t[1] - t[0])
    ends = [t[i] for i in (0, len(t) - 1) if ratio[i] > level]
    return np.unique(np.concatenate([out, ends]))


#: Compiled problems by shape and cost model, shared by the allocators that have them (a
#: sweep's rows): cvxpy compiles a DPP problem's canonical form once (~70 ms) and a re-solve
#: only sets its Parameters. What the solver returns then differs from a fresh compile's in
#: its last digits (3e-8 of the cost: the same rows, another canonical ordering), which
#: optimality.newton_polished takes to the round-off of the optimality conditions, so an
#: answer does not depend on what ran before it (tests/test_budget.py).
_PROBLEMS: dict = {}
_MAX_PROBLEMS = 64
_PROBLEMS_LOCK = threading.Lock()


def compiled_problem(rows: int, cost, exponent, lo, hi) -> tuple:
    """(u, A, rhs, the rows' constraint, the problem, its lock) of minimise sum_i c_i
    u_i^-q_i subject to A u <= rhs, lo <= u <= hi, with ``rows`` constraint rows."""
    key = (rows, *(np.asarray(x, dtype=float).tobytes() for x in (cost, exponent, lo, hi)))
    with _PROBLEMS_LOCK:
        if key in _PROBLEMS:
            return _PROBLEMS[key]
    n = len(cost)
    u = cp.Variable(n, pos=True)
    a = cp.Parameter((rows, n), nonneg=True)
    rhs = cp.Parameter(rows)
    total = cp.sum(
        cp.hstack(
            [
                c * cp.power(u[i], -float(qi))
                for i, (c, qi) in enumerate(zip(cost, exponent, strict=True))
            ]
        )
    )
    constraint = a @ u <= rhs
    problem = cp.Problem(cp.Minimize(total), [constraint, u >= lo, u <= hi])
    entry = (u, a, rhs, constraint, problem, threading.Lock())
    with _PROBLEMS_LOCK:
        if len(_PROBLEMS) >= _MAX_PROBLEMS:
            _PROBLEMS.pop(next(iter(_PROBLEMS)))  # the oldest
        return _PROBLEMS.setdefault(key, entry)
