"""Synthetic static logs with known IEEE 952 terms (for checks, benchmarks and notebooks).

Each term is generated so that its Allan variance is the one of :mod:`inspro.allan.fit`:

- quantization Q: white angle noise of sigma Q, differenced (white PM: AVAR = 3 Q^2 / tau^2
  at every m, exactly);
- random walk N: white rate samples of sigma N / sqrt(tau0) (AVAR = N^2 / tau, exactly);
- bias instability B: flicker rate noise shaped in the frequency domain to the one-sided
  PSD ``B^2 / (pi f)`` (IEEE 952's two-sided ``B^2 / (2 pi f)``) from 1 / (4 x record
  length) to Nyquist, whose AVAR is (2 ln 2 / pi) B^2 from a few samples to half the record;
- rate random walk K: the sample means of a continuous Brownian rate K W(t), drawn exactly
  (the endpoints' random walk plus the Brownian bridge's mean, variance K^2 tau0 / 12), so
  AVAR = K^2 tau / 3 at every m;
- rate ramp R: the deterministic ramp R t (AVAR = R^2 tau^2 / 2).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["simulate"]


def simulate(
    samples: int,
    rate_hz: float,
    *,
    quantization: float = 0.0,
    random_walk: float = 0.0,
    bias_instability: float = 0.0,
    rate_random_walk: float = 0.0,
    rate_ramp: float = 0.0,
    axes: int = 1,
    seed: int = 0,
) -> np.ndarray:
    """A static rate log [SI] with the given terms (Q, N, B, K, R in the units of
    :mod:`inspro.allan.fit`), shape (samples, axes); the axes are independent draws.

    Examples:
        >>> y = simulate(1000, 100.0, random_walk=1e-3, seed=1)
        >>> y.shape, round(float(y.std() * math.sqrt(0.01)), 4)   # N ~ sigma sqrt(tau0)
        ((1000, 1), 0.001)
    """
    if not isinstance(samples, int) or samples < 2:
        raise ValueError(f"samples={samples!r}; expected an integer >= 2")
    if not rate_hz > 0:
        raise ValueError(f"rate_hz={rate_hz!r}; expected a sample rate > 0 [Hz]")
    for name, v in (
        ("quantization", quantization),
        ("random_walk", random_walk),
        ("bias_instability", bias_instability),
        ("rate_random_walk", rate_random_walk),
    ):
        if not (math.isfinite(v) and v >= 0):
            raise ValueError(f"{name}={v!r}; expected a finite value >= 0")
    rng = np.random.default_rng(seed)
    tau0 = 1.0 / rate_hz
    shape = (samples, axes)
    y = np.zeros(shape)
    if quantization:
        theta = quantization * rng.standard_normal((samples + 1, axes))
        y += np.diff(theta, axis=0) / tau0
    if random_walk:
        y += random_walk / math.sqrt(tau0) * rng.standard_normal(shape)
    if bias_instability:
        # shaped over 4 record lengths, of which the first is kept: the 1 / f band then
        # reaches 4 times below 1 / record, so even tau = record / 2 sees the full floor
        length = 4 * samples
        f = np.fft.rfftfreq(length, tau0)
        gain = np.zeros_like(f)
        gain[1:] = np.sqrt(bias_instability**2 / (math.pi * f[1:]) * rate_hz / 2)
        for a in range(axes):
            white = rng.standard_normal(length)
            y[:, a] += np.fft.irfft(np.fft.rfft(white) * gain, n=length)[:samples]
    if rate_random_walk:
        k = rate_random_walk
        ends = np.cumsum(k * math.sqrt(tau0) * rng.standard_normal((samples + 1, axes)), axis=0)
        bridge = k * math.sqrt(tau0 / 12) * rng.standard_normal(shape)
        y += (ends[:-1] + ends[1:]) / 2 + bridge
    if rate_ramp:
        y += rate_ramp * (np.arange(samples) + 0.5)[:, None] * tau0
    return y
