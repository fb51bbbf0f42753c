r"""Fast counter-based standard-normal variates for the noise Monte Carlo (pure JAX).

The noise Monte Carlo needs one unit normal per noise direction, per step, per sample: about
4e9 of them for 10,000 samples of 8 h at 1 s. ``jax.random.normal`` (threefry2x32 bits and a
float64 inverse error function) costs ~20 ns per variate on a CPU, which alone would take
minutes. This generator costs ~4 ns:

- **bits**: the SplitMix64 output function (Steele, Lea & Flood, "Fast splittable
  pseudorandom number generators", OOPSLA 2014; the generator of Java's SplittableRandom,
  which passes TestU01 BigCrush) used as a counter-based hash: word i of a call is
  mix64(seed + (i + 1) gamma), gamma = 0x9e3779b97f4a7c15, with ``seed`` drawn from the
  caller's ``jax.random`` key, so calls with different keys give independent streams and the
  result does not depend on how the array is split over devices;
- **normals**: two 24-bit uniforms per 64-bit word on the symmetric lattice
  v = (2k + 1 - 2^24) / 2^24 (exact in float32), then x = sqrt(2) erfinv(v) with XLA's
  vectorised single-precision erfinv (M. Giles, "Approximating the erfinv function", GPU
  Computing Gems, 2011), returned as float64.

Limits, stated: the variates are float32-accurate (relative ~1e-7) and the tails stop at
|x| = sqrt(2) erfinv(1 - 2^-24) = 5.42 (probability 6e-8, a variance deficit of ~2e-6);
the propagation they drive is float64. ``generator="threefry"`` in
:func:`inspro.montecarlo.monte_carlo` uses ``jax.random.normal`` itself.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp

from ._config import DTYPE

_GAMMA = 0x9E3779B97F4A7C15
_M1 = 0xBF58476D1CE4E5B9
_M2 = 0x94D049BB133111EB


def _mix64(x):
    x = (x ^ (x >> 30)) * jnp.uint64(_M1)
    x = (x ^ (x >> 27)) * jnp.uint64(_M2)
    return x ^ (x >> 31)


def lattice(key, size: int) -> jax.Array:
    """The first ``size`` 24-bit integers k of the stream of ``key`` (int32, 0 <= k < 2^24):
    integer arithmetic only, so the same on every machine (the tests pin them)."""
    words = -(-size // 2)
    seed = jax.random.bits(key, (), jnp.uint64)
    counter = jnp.arange(1, words + 1, dtype=jnp.uint64)
    x = _mix64(seed + counter * jnp.uint64(_GAMMA))
    k = jnp.stack([(x >> 40), (x >> 16) & jnp.uint64(0xFFFFFF)], axis=-1).astype(jnp.int32)
    return k.reshape(-1)[:size]


def normal(key, shape) -> jax.Array:
    """Unit normal variates of ``shape`` (float64) from a ``jax.random`` key."""
    k = lattice(key, math.prod(shape))
    v = (2 * k + (1 - (1 << 24))).astype(jnp.float32) * jnp.float32(2.0**-24)
    z = jnp.float32(math.sqrt(2.0)) * jax.scipy.special.erfinv(v)
    return z.reshape(shape).astype(DTYPE)
