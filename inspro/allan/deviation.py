"""Overlapping Allan deviation of a rate series, with confidence intervals from the EDF.

The estimator (IEEE Std 952-1997, annex C; Riley, *Handbook of Frequency Stability
Analysis*, NIST SP 1065, 2008, eq. 14): with the integrated series ``x_k = tau0 sum_{j<k}
y_j`` (angle or velocity from rate samples ``y``) and ``tau = m tau0``,

    AVAR(tau) = sum_i (x_{i+2m} - 2 x_{i+m} + x_i)^2 / (2 tau^2 (N - 2m)),

over every start ``i`` (overlapping), ``N`` the number of x points. It is computed one axis at
a time, in fixed-size chunks: memory is the log itself plus two series of its length, whatever
the number of averaging times. Gaps are NaN samples: a second difference whose span touches a
gap is left out, the others are kept (so a gap costs the terms across it, not the log).

Confidence: the estimate is chi-square distributed with ``edf`` degrees of freedom, the
equivalent degrees of freedom of the overlapping estimator for the noise type at that tau
(the simple formulas of NIST SP 1065, table 5, after Howe, Allan & Barnes 1981 and Stein
1985). The noise type is read from the local slope of the curve unless it is given; the fit
(:mod:`inspro.allan.fit`) recomputes it from the fitted terms.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..progress import as_meter

__all__ = ["AllanDeviation", "chi2_interval", "deviation", "edf", "slope_alpha", "tau_grid"]

_CHUNK = 1 << 16
#: alpha (the frequency-PSD exponent of S_y ~ f^alpha) of each power-law noise type.
_ALPHAS = (2, 1, 0, -1, -2)


#: The most averaging times per octave (IEEE 952 plots use a few; 64 is smooth to the eye).
MAX_PER_OCTAVE = 64


def tau_grid(samples: int, per_octave: int = 1) -> np.ndarray:
    """Averaging factors ``m`` (tau = m tau0) of a log of ``samples`` rate samples:
    ``per_octave`` points per octave from 1 up to the largest m that leaves one second
    difference (``m <= samples // 2``).

    Examples:
        >>> tau_grid(20).tolist()
        [1, 2, 4, 8]
        >>> tau_grid(20, per_octave=2).tolist()
        [1, 2, 3, 4, 6, 8]
    """
    if not isinstance(per_octave, int) or not 1 <= per_octave <= MAX_PER_OCTAVE:
        raise ValueError(
            f"per_octave={per_octave!r}; expected an integer from 1 to {MAX_PER_OCTAVE} (more "
            "averaging times per octave repeat their neighbours' estimates, at the cost of a "
            "pass over the log each)"
        )
    top = samples // 2  # x has samples + 1 points: 2m <= samples leaves >= 1 term
    if top < 1:
        raise ValueError(f"samples={samples}: an Allan deviation needs at least 2 samples")
    k = np.arange(0, int(per_octave * math.log2(top)) + 1)
    m = np.unique(np.round(2.0 ** (k / per_octave)).astype(np.int64))
    return m[m <= top]


def edf(points: np.ndarray | int, m: np.ndarray | int, alpha: np.ndarray | int) -> np.ndarray:
    """Equivalent degrees of freedom of the overlapping Allan variance (NIST SP 1065 table 5).

    Args:
        points: number of phase points N (rate samples + 1) that the estimate used.
        m: averaging factor.
        alpha: power-law type of the dominant noise, S_y ~ f^alpha: 2 white PM (gyro
            quantization), 1 flicker PM, 0 white FM (angle / velocity random walk), -1 flicker
            FM (bias instability), -2 random-walk FM (rate random walk; also used for a ramp).
    """
    n = np.asarray(points, dtype=float)
    m = np.asarray(m, dtype=float)
    alpha = np.asarray(alpha)
    bad = ~np.isin(alpha, _ALPHAS)
    if np.any(bad):
        raise ValueError(f"alpha={alpha[bad].tolist()}; expected one of {_ALPHAS}")
    with np.errstate(divide="ignore", invalid="ignore"):
        wpm = (n + 1) * (n - 2 * m) / (2 * (n - m))
        a, b = (n - 1) / (2 * m), (2 * m + 1) * (n - 1) / 4
        fpm = np.exp(np.sqrt(np.log(np.maximum(a, 1.0)) * np.log(np.maximum(b, 1.0))))
        wfm = (3 * (n - 1) / (2 * m) - 2 * (n - 2) / n) * (4 * m**2 / (4 * m**2 + 5))
        ffm = np.where(m == 1, 2 * (n - 2) / (2.3 * n - 4.9), 5 * n**2 / (4 * m * (n + 3 * m)))
        rwfm = (n - 2) / (m * (n - 3) ** 2) * ((n - 1) ** 2 - 3 * m * (n - 1) + 4 * m**2)
    out = np.select(
        [alpha == 2, alpha == 1, alpha == 0, alpha == -1], [wpm, fpm, wfm, ffm], default=rwfm
    )
    return np.maximum(np.nan_to_num(out, nan=1.0), 1.0)  # at least one degree of freedom


def chi2_interval(edf_: np.ndarray, confidence: float) -> tuple[np.ndarray, np.ndarray]:
    """Factors (lo, hi) that multiply a variance estimate with ``edf_`` degrees of freedom into
    its two-sided ``confidence`` interval: ``edf / chi2_{(1+c)/2}`` and ``edf / chi2_{(1-c)/2}``.
    """
    if not 0 < confidence < 1:
        raise ValueError(f"confidence={confidence!r}; expected a probability in (0, 1)")
    from scipy.special import gammaincinv  # the chi-square quantile: 2 P^-1(k/2, p)

    k = np.asarray(edf_, dtype=float)
    upper_q = 2 * gammaincinv(k / 2, (1 + confidence) / 2)
    lower_q = 2 * gammaincinv(k / 2, (1 - confidence) / 2)
    return k / upper_q, k / lower_q


@dataclasses.dataclass(frozen=True)
class AllanDeviation:
    """Allan deviations of one log, per axis.

    Attributes:
        tau: averaging times [s], shape (K,).
        m: averaging factors (tau = m / rate_hz), shape (K,).
        deviation: overlapping Allan deviation [rate unit of the input, SI], shape (A, K).
        terms: number of second differences each estimate used, shape (A, K).
        alpha: noise type used for the EDF at each point (see :func:`edf`), shape (A, K).
        edf: equivalent degrees of freedom, shape (A, K).
        axes: axis names, e.g. ``("gx", "gy", "gz")``.
        rate_hz: sample rate [Hz].
        samples: rate samples per axis (gaps included).
        gaps: NaN samples per axis.
    """

    tau: np.ndarray
    m: np.ndarray
    deviation: np.ndarray
    terms: np.ndarray
    alpha: np.ndarray
    edf: np.ndarray
    axes: tuple[str, ...]
    rate_hz: float
    samples: int
    gaps: tuple[int, ...]

    def interval(self, confidence: float = 0.683) -> tuple[np.ndarray, np.ndarray]:
        """Two-sided interval (lo, hi) of the deviation at ``confidence`` (chi-square, EDF)."""
        lo, hi = chi2_interval(self.edf, confidence)
        return self.deviation * np.sqrt(lo), self.deviation * np.sqrt(hi)

    def axis(self, name: str) -> int:
        """Index of axis ``name``."""
        if name not in self.axes:
            raise ValueError(f"axis={name!r}; this log has {', '.join(self.axes)}")
        return self.axes.index(name)

    def with_alpha(self, alpha: np.ndarray) -> AllanDeviation:
        """The same estimates with the EDF recomputed for noise types ``alpha`` (A, K)."""
        alpha = np.broadcast_to(np.asarray(alpha), self.deviation.shape)
        e = edf(self.terms + 2 * self.m, self.m, alpha)
        return dataclasses.replace(self, alpha=np.array(alpha), edf=e)


def slope_alpha(tau: np.ndarray, avar: np.ndarray) -> np.ndarray:
    """Noise type (alpha of S_y ~ f^alpha, per point) from the local log-log slope mu of the Allan variance (AVAR ~ tau^mu,
    alpha = -mu - 1 for flicker PM to random-walk FM; mu = -2 read as white PM, the gyro's
    quantization; slopes above +1, a ramp, as random-walk FM)."""
    if len(tau) < 2:
        return np.zeros(avar.shape, dtype=int)
    logv = np.log(np.maximum(np.nan_to_num(avar, nan=1.0), np.finfo(float).tiny))
    mu = np.gradient(logv, np.log(tau), axis=-1)
    a = np.nan_to_num(-mu - 1)
    return np.where(a > 0.5, 2, np.clip(np.round(a), -2, 0)).astype(int)


def _axis_avar(y: np.ndarray, m_grid: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """Sum of squared second differences / (2 m^2 terms) per m, and the terms used."""
    bad = np.isnan(y)
    n_bad = int(bad.sum())
    if n_bad == len(y):
        raise ValueError("an axis of the log has no valid sample (all NaN)")
    mean = float(np.mean(y[~bad])) if n_bad else float(np.mean(y))
    z = np.where(bad, 0.0, y - mean) if n_bad else y - mean
    x = np.empty(len(y) + 1)
    x[0] = 0.0
    np.cumsum(z, out=x[1:])
    c = None
    if n_bad:
        c = np.empty(len(y) + 1, dtype=np.int64)
        c[0] = 0
        np.cumsum(bad, out=c[1:])
    out = np.empty(len(m_grid))
    used = np.zeros(len(m_grid), dtype=np.int64)
    buf = np.empty(_CHUNK)
    for j, m in enumerate(int(v) for v in m_grid):
        total, count = 0.0, 0
        length = len(x) - 2 * m
        for i0 in range(0, length, _CHUNK):
            i1 = min(length, i0 + _CHUNK)
            d = buf[: i1 - i0]
            np.add(x[i0 + 2 * m : i1 + 2 * m], x[i0:i1], out=d)
            d -= x[i0 + m : i1 + m]
            d -= x[i0 + m : i1 + m]
            if c is not None:
                keep = c[i0 + 2 * m : i1 + 2 * m] == c[i0:i1]
                d *= keep
                count += int(keep.sum())
            else:
                count += i1 - i0
            total += float(np.einsum("i,i->", d, d))  # not BLAS: its threads cost more here
        used[j] = count
        out[j] = total / (2.0 * m * m * count) if count else np.nan
    return out, used, n_bad


def deviation(
    data,
    rate_hz: float,
    *,
    axes: tuple[str, ...] | None = None,
    per_octave: int = 1,
    m: np.ndarray | None = None,
    alpha: int | np.ndarray | None = None,
    progress=None,
) -> AllanDeviation:
    """Overlapping Allan deviation of rate samples, per axis.

    Args:
        data: rate samples [SI: rad/s or m/s^2], shape (n,) or (n, A) (one column per axis);
            NaN marks a gap. Increments (delta-angle, delta-velocity) divide by the interval
            first (:func:`inspro.allan.read_log` does it).
        rate_hz: sample rate [Hz].
        axes: axis names (default ``"0", "1", ...``).
        per_octave: averaging times per octave (1: tau0, 2 tau0, 4 tau0, ...).
        m: explicit averaging factors instead (tau = m / rate_hz), integers >= 1.
        alpha: noise type for the EDF (see :func:`edf`), one for all or (A, K); default: read
            from the local slope of each curve.
        progress: a progress meter (:mod:`inspro.progress`), one unit per axis.

    Examples:
        >>> import numpy as np
        >>> y = np.random.default_rng(1).standard_normal(100_000)   # white rate, 1 Hz
        >>> adev = deviation(y, 1.0)
        >>> round(float(adev.deviation[0, 4] * np.sqrt(adev.tau[4])), 1)  # N = sigma(tau) sqrt(tau)
        1.0
    """
    if not (isinstance(rate_hz, int | float) and math.isfinite(rate_hz) and rate_hz > 0):
        raise ValueError(f"rate_hz={rate_hz!r}; expected a sample rate > 0 [Hz]")
    arr = np.asarray(data, dtype=np.float64)
    if arr.ndim == 1:
        arr = arr[:, None]
    if arr.ndim != 2:
        raise ValueError(f"data has shape {arr.shape}; expected (samples,) or (samples, axes)")
    n, count = arr.shape
    if np.any(np.isinf(arr)):
        raise ValueError("data has infinite values; mark gaps with NaN")
    names = tuple(axes) if axes is not None else tuple(str(k) for k in range(count))
    if len(names) != count:
        raise ValueError(f"axes={names!r} names {len(names)} axes; data has {count} columns")
    if m is None:
        m_grid = tau_grid(n, per_octave)
    else:
        m_grid = np.asarray(m)
        if (
            m_grid.ndim != 1
            or not np.all(m_grid == np.round(m_grid))
            or np.any(m_grid < 1)
            or np.any(m_grid > n // 2)
        ):
            raise ValueError(f"m={m!r}; expected integers in [1, {n // 2}] (samples // 2)")
        m_grid = np.unique(m_grid.astype(np.int64))
    meter = as_meter(progress)
    meter.start(count, "Allan deviation")
    avar = np.empty((count, len(m_grid)))
    used = np.empty((count, len(m_grid)), dtype=np.int64)
    gaps = []
    try:
        for a in range(count):
            avar[a], used[a], n_bad = _axis_avar(arr[:, a], m_grid)
            gaps.append(n_bad)
            meter.update(1)
    finally:
        meter.close()
    some = np.any(used > 0, axis=0)  # the longest taus can lie across a gap on every axis
    m_grid, avar, used = m_grid[some], avar[:, some], used[:, some]
    tau = m_grid / float(rate_hz)
    if alpha is None:
        alphas = slope_alpha(tau, avar)
    else:
        alphas = np.broadcast_to(np.asarray(alpha), avar.shape)
    with np.errstate(invalid="ignore"):
        dev = np.sqrt(avar)
    return AllanDeviation(
        tau=tau,
        m=m_grid,
        deviation=dev,
        terms=used,
        alpha=np.array(alphas),
        edf=edf(used + 2 * m_grid, m_grid, alphas),
        axes=names,
        rate_hz=float(rate_hz),
        samples=n,
        gaps=tuple(gaps),
    )
