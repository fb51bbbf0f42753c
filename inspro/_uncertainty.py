"""How uncertain the navigation is, in the terms every analysis shares: the true initial
1-sigma errors (:class:`InitialUncertainty`) and the radius that holds a share of a 2-D
normal horizontal error (:func:`radial_quantile`). Public as ``inspro.covariance.*`` and
``inspro.aided.InitialUncertainty``; here, below both analyses, so that neither imports the
other for them."""

from __future__ import annotations

import dataclasses
import math

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax

from . import _programs
from ._config import DTYPE

__all__ = ["RADIAL_STATISTICS", "InitialUncertainty", "radial_quantile", "statistic_name"]

#: The horizontal statistics of the analyses, one spelling each (DRMS, CEP50, R95).
RADIAL_STATISTICS = ("drms", "cep50", "r95")
#: Every spelling the faces accept (mission files, the budget's requirement names), case
#: aside, for its one name.
_SPELLINGS = {"drms": "drms", "1-sigma": "drms", "cep50": "cep50", "r95": "r95", "95%": "r95"}


def statistic_name(name, argument: str = "statistic", allowed=RADIAL_STATISTICS) -> str:
    """The one spelling (``"drms"``, ``"cep50"``, ``"r95"``) of a statistic given in any
    accepted one (``"R95"``, ``"95%"``, ``"DRMS"``, ``"1-sigma"``, ``"CEP50"``, any case);
    a ValueError naming ``argument`` otherwise (or for a statistic not in ``allowed``)."""
    canon = _SPELLINGS.get(name.strip().lower()) if isinstance(name, str) else None
    if canon is None or canon not in allowed:
        eq = "=" if argument.isidentifier() else " = "  # an argument, or a file's key
        raise ValueError(
            f"{argument}{eq}{name!r}; expected one of {', '.join(s.upper() for s in allowed)}"
        )
    return canon


@dataclasses.dataclass(frozen=True)
class InitialUncertainty:
    """1-sigma initial errors (SI): NED attitude [rad], velocity [m/s], position [m]
    (scalars or (3,) arrays). The single channel uses attitude[1] (tilt), attitude[2]
    (azimuth) and velocity[0]."""

    attitude: object = 0.0
    velocity: object = 0.0
    position: object = 0.0

    def __post_init__(self):
        for name in ("attitude", "velocity", "position"):
            value = getattr(self, name)
            if isinstance(value, jax.core.Tracer):
                continue  # differentiated through: checked where it is concrete
            try:
                sigma = np.broadcast_to(np.asarray(value, dtype=float), (3,))
            except (TypeError, ValueError):
                raise ValueError(
                    f"InitialUncertainty.{name}={value!r} must be one 1-sigma value or three "
                    "(N, E, D)"
                ) from None
            if not np.all(np.isfinite(sigma) & (sigma >= 0)):
                raise ValueError(
                    f"InitialUncertainty.{name}={value!r} must be finite 1-sigma values >= 0"
                )

    def axes(self, name):
        return np.broadcast_to(np.asarray(getattr(self, name), dtype=float), (3,)).copy()


def radial_quantile(cov2, p: float, n_theta: int = 32, iters: int = 12):
    """Radius r with P(|e| <= r) = p for a zero-mean 2-D normal of covariance ``cov2``
    (..., 2, 2) [m^2] (the CEP for p = 0.5). Pure JAX (jit-compiled, vectorised).

    With principal variances v1 >= v2 and the eccentric angle phi (tan(theta) = (s2 / s1)
    tan(phi)) the cdf of the radial error is the average over a turn

        P(|e| <= r) = mean_phi [1 - exp(-r^2 / (2 v(phi)))],  v(phi) = v1 cos^2 + v2 sin^2,

    whose integrand stays smooth however elongated the ellipse (down to a 1-D error,
    v2 = 0, where it gives erf(r / (s1 sqrt 2))). It is integrated over a quarter turn by the
    midpoint rule and solved by Newton's method from the circular-error guess (the pdf is
    mean_phi [r / v exp(-r^2 / (2 v))])."""
    if not 0 < p < 1:
        raise ValueError(f"p={p!r} must be in (0, 1)")
    # one compiled program per size bucket (a power of two), not per series length: a new
    # duration or step reuses it; the padding is zero covariance, whose radius is 0. Given
    # numbers (not traced), the padding and the cut are NumPy's (JAX would compile each
    # small operation for each new shape)
    xp = jnp if isinstance(cov2, jax.core.Tracer) else np
    cov2 = xp.asarray(cov2, DTYPE)
    batch = cov2.shape[:-2]
    flat = cov2.reshape(-1, 2, 2)
    size = max(64, 1 << max(flat.shape[0] - 1, 0).bit_length())
    flat = xp.concatenate([flat, xp.zeros((size - flat.shape[0], 2, 2), DTYPE)])
    args, static = (flat, np.float64(p)), dict(n_theta=n_theta, iters=iters)
    if xp is jnp:
        return _radial_jit(*args, **static)[: math.prod(batch)].reshape(batch)
    # the CLI keeps the traced program (a repeat command skips tracing it)
    r = _programs.call_jitted("radial-quantile", _radial_quantile, _radial_jit, args, **static)
    return jnp.asarray(np.asarray(r)[: math.prod(batch)].reshape(batch), DTYPE)


def _radial_quantile(cov2, p, n_theta: int, iters: int):
    # principal variances of the symmetric 2 x 2 (closed form; a batched eigvalsh is slow)
    a, b, c = cov2[..., 0, 0], 0.5 * (cov2[..., 0, 1] + cov2[..., 1, 0]), cov2[..., 1, 1]
    mid, rad = 0.5 * (a + c), jnp.sqrt(0.25 * (a - c) ** 2 + b**2)
    big = mid + rad
    zero = big <= 1e-200  # no error at all (e.g. t = 0)
    v1 = jnp.where(zero, 1.0, big)
    v2 = jnp.clip(jnp.where(zero, 0.0, (a * c - b**2) / v1), 0.0, v1)  # det / v1
    phi = (jnp.arange(n_theta, dtype=DTYPE) + 0.5) * (0.5 * jnp.pi / n_theta)
    v = v1[..., None] * jnp.cos(phi) ** 2 + v2[..., None] * jnp.sin(phi) ** 2
    r = jnp.sqrt(-2.0 * jnp.log1p(-p) * 0.5 * (v1 + v2))

    def newton(_, r):
        x = r[..., None] ** 2 / (2 * v)
        cdf = -jnp.mean(jnp.expm1(-x), axis=-1)
        pdf = jnp.mean(r[..., None] / v * jnp.exp(-x), axis=-1)
        return jnp.clip(r - (cdf - p) / jnp.maximum(pdf, 1e-300), 0.05 * r, 4.0 * r)

    r = lax.fori_loop(0, iters, newton, r)  # a fixed count: a scan, differentiable both ways
    return jnp.where(zero, 0.0, r)


_radial_jit = jax.jit(_radial_quantile, static_argnames=("n_theta", "iters"))
