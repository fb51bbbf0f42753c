"""Growth class of a linear response, derived from the system matrix (no hard-coded table).

For z' = M z, y = C z, the response y(t) = C exp(M t) z0 is a sum of modal terms. Let Q(M)
be the product of (M - lam I) over the non-zero eigenvalues lam of M. Applying the same
operator Q(d/dt) to y removes every oscillatory / exponential mode and leaves a polynomial,

    Q(d/dt) y = C Q(M) exp(M t) z0 = sum_k  t^k / k!  C Q(M) M^k z0,

whose degree is the degree of the secular (polynomial) part of y (Q(0) != 0, so Q(d/dt) does
not lower the degree). The largest k with C Q(M) M^k z0 != 0 is that degree: 0 bounded,
1 linear, 2 quadratic ("first, second, third kind" of the lecture notes). A mode with
Re(lam) > 0 that y sees makes the response grow exponentially.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

_LABELS = {-1: "bounded", 0: "bounded", 1: "linear", 2: "quadratic", 3: "cubic"}
_KINDS = {-1: "first kind", 0: "first kind", 1: "second kind", 2: "third kind"}


@dataclasses.dataclass(frozen=True)
class Growth:
    """How a response grows with time.

    Attributes:
        degree: degree of the polynomial (secular) part of the response; -1 if it has none
            (purely oscillatory), 0 a constant offset (bounded), 1 linear, 2 quadratic, ...
        exponential: True if an unstable mode (Re(lambda) > 0) is excited.
    """

    degree: int
    exponential: bool = False

    @property
    def label(self) -> str:
        """``"bounded"``, ``"linear"``, ``"quadratic"``, ... or ``"exponential"``."""
        if self.exponential:
            return "exponential"
        return _LABELS.get(self.degree, f"t^{self.degree}")

    @property
    def kind(self) -> str:
        """The lecture notes' name: first kind (bounded), second (linear), third (quadratic)."""
        if self.exponential:
            return "unstable"
        return _KINDS.get(self.degree, f"order {self.degree}")

    def __str__(self) -> str:
        return f"{self.label} ({self.kind})"


def classify(m: np.ndarray, c: np.ndarray, z0: np.ndarray, rel_tol: float = 1e-9) -> Growth:
    """Growth of y(t) = c . exp(m t) z0 (``m`` (n, n), ``c`` (n,), ``z0`` (n,); NumPy, not jitted)."""
    m = np.asarray(m, dtype=float)
    c = np.asarray(c, dtype=float)
    z0 = np.asarray(z0, dtype=float)
    n = m.shape[0]
    scale = float(np.linalg.norm(m, 2))
    if scale == 0.0:
        scale = 1.0
    mn = m / scale  # eigenvalues in units of the largest rate
    lam = np.linalg.eigvals(mn)
    # Zero eigenvalues of a nilpotent block of size k scatter by ~eps^(1/k); 1e-4 separates
    # them from the slowest physical mode of the models here (Earth rate / Schuler ~ 0.06).
    nonzero = lam[np.abs(lam) > 1e-4]
    q = np.eye(n, dtype=complex)
    for lam_i in nonzero:
        q = q @ (mn - lam_i * np.eye(n)) / abs(lam_i)
    q = q.real
    terms = []
    v = q @ z0
    for _ in range(n):
        terms.append(abs(c @ v))
        v = mn @ v
    ref = np.linalg.norm(c) * np.linalg.norm(q, 2) * np.linalg.norm(z0)
    degree = -1
    for k, term in enumerate(terms):
        if ref > 0 and term > rel_tol * ref:
            degree = k
    unstable = lam[lam.real > 1e-4]
    exponential = False
    if unstable.size:
        # Projector-free test: remove every mode but the unstable ones and see what is left.
        q_stable = np.eye(n, dtype=complex)
        for lam_i in lam[lam.real <= 1e-4]:
            q_stable = q_stable @ (mn - lam_i * np.eye(n)) / max(float(abs(lam_i)), 1.0)
        left = abs(c @ (q_stable @ z0))
        exponential = bool(
            left
            > rel_tol
            * np.linalg.norm(c)
            * np.linalg.norm(q_stable, 2)
            * max(float(np.linalg.norm(z0)), math.ulp(1))
        )
    return Growth(degree=degree, exponential=exponential)
