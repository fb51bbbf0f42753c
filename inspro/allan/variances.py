r"""The deviations of the time and frequency field, of a rate series: non-overlapping and
overlapping Allan, modified Allan, time, Hadamard (non-overlapping and overlapping) and
total deviations (NIST SP 1065, Riley 2008, section 5.2), each checked against the
handbook's NBS14 test values (tests/test_allan_deviations.py).

With the rate samples ``y_k`` (their mean removed: no deviation depends on it), the
integrated series ``x_0 = 0, x_{k+1} = x_k + y_k`` (angle or velocity in units of the rate
times the sample interval tau0, N = n + 1 points) and ``tau = m tau0``:

- ``adev`` / ``oadev``: AVAR = sum (x_{i+2m} - 2 x_{i+m} + x_i)^2 / (2 m^2 count), over the
  starts i = 0, m, 2m, ... (non-overlapping) or every i (overlapping);
- ``mdev``: MVAR = sum_j (sum_{i=j}^{j+m-1} (x_{i+2m} - 2 x_{i+m} + x_i))^2 / (2 m^4 count),
  j = 0 ... N - 3m (the second differences averaged over m starts: white and flicker phase
  noise told apart); ``tdev`` = tau MDEV / sqrt(3), in the integrated unit (rad, m/s);
- ``hdev`` / ``ohdev``: HVAR = sum (x_{i+3m} - 3 x_{i+2m} + 3 x_{i+m} - x_i)^2 / (6 m^2 count)
  (a third difference: blind to a rate ramp, a linear drift of the bias);
- ``totdev``: the overlapping second differences over the points i = 1 ... N - 2 of the
  series extended by reflection at both ends (x*_{-j} = 2 x_0 - x_j, x*_{N-1+j} = 2 x_{N-1}
  - x_{N-1-j}, j = 1 ... N - 2), / (2 m^2 (N - 2)): every tau up to half the log uses
  N - 2 terms, so the long taus are less uncertain than the plain overlapping estimate's.

Averaging factors go up to what each estimator allows: 2m <= n (Allan, total), 3m <= n
(modified, time, Hadamard). No gaps: a log with NaN samples is refused here
(:func:`inspro.allan.deviation` handles gaps for the overlapping Allan deviation).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .deviation import chi2_interval, edf, slope_alpha, tau_grid

__all__ = ["KINDS", "Deviations", "deviation_edf", "deviations"]

#: The deviations: name -> (difference order d, overlapping, what it is).
KINDS = {
    "adev": (2, False, "Allan deviation (non-overlapping)"),
    "oadev": (2, True, "overlapping Allan deviation"),
    "mdev": (2, True, "modified Allan deviation"),
    "tdev": (2, True, "time deviation (tau MDEV / sqrt(3))"),
    "hdev": (3, False, "Hadamard deviation (non-overlapping)"),
    "ohdev": (3, True, "overlapping Hadamard deviation"),
    "totdev": (2, True, "total deviation"),
}


_CAP = 128  # larger averaging factors are computed at this one (power-law noise is self-similar)


@dataclasses.dataclass(frozen=True)
class Deviations:
    """One kind of deviation of a log, per axis.

    Attributes:
        kind: a key of :data:`KINDS`.
        tau: averaging times [s], (K,); m: averaging factors (tau = m / rate_hz), (K,).
        deviation: (A, K), in the input's rate unit (SI), but ``tdev``: the rate unit x s
            (rad, m/s).
        terms: (K,) the number of squared differences each estimate averages.
        alpha: (A, K) the noise type each point's EDF is for (S_y ~ f^alpha: 2 white PM or
            quantization, 1 flicker PM, 0 white FM or angle / velocity random walk, -1 flicker
            FM or bias instability, -2 random-walk FM or rate random walk).
        edf: (A, K) the equivalent degrees of freedom (:func:`deviation_edf`).
        axes: the axis names; rate_hz: the sample rate [Hz]; samples: rate samples per axis.
    """

    kind: str
    tau: np.ndarray
    m: np.ndarray
    deviation: np.ndarray
    terms: np.ndarray
    alpha: np.ndarray
    edf: np.ndarray
    axes: tuple[str, ...]
    rate_hz: float
    samples: int

    def interval(self, confidence: float = 0.683) -> tuple[np.ndarray, np.ndarray]:
        """Two-sided interval (lo, hi) of each deviation at ``confidence`` (chi-square with
        the EDF)."""
        lo, hi = chi2_interval(self.edf, confidence)
        return self.deviation * np.sqrt(lo), self.deviation * np.sqrt(hi)


def _second(x: np.ndarray, m: int) -> np.ndarray:
    return x[2 * m :] - 2.0 * x[m:-m] + x[: -2 * m]


def _third(x: np.ndarray, m: int) -> np.ndarray:
    return x[3 * m :] - 3.0 * x[2 * m : -m] + 3.0 * x[m : -2 * m] - x[: -3 * m]


def _variance(kind: str, x: np.ndarray, m: int) -> tuple[np.ndarray, int]:
    """((A,) variances in the rate unit squared, terms) of the integrated series ``x``
    (N, A), every axis at once."""
    if kind in ("adev", "oadev"):
        d = _second(x, m)[:: 1 if kind == "oadev" else m]
        return np.einsum("ia,ia->a", d, d) / (2.0 * m * m * len(d)), len(d)
    if kind in ("mdev", "tdev"):
        c = np.concatenate([np.zeros((1, x.shape[1])), np.cumsum(_second(x, m), axis=0)])
        s = c[m:] - c[:-m]  # the second differences summed over m consecutive starts
        return np.einsum("ia,ia->a", s, s) / (2.0 * m**4 * len(s)), len(s)
    if kind in ("hdev", "ohdev"):
        d = _third(x, m)[:: 1 if kind == "ohdev" else m]
        return np.einsum("ia,ia->a", d, d) / (6.0 * m * m * len(d)), len(d)
    n = len(x)  # totdev: the series reflected at both ends, N - 2 points each side
    ext = np.concatenate([2.0 * x[:1] - x[n - 2 : 0 : -1], x, 2.0 * x[-1:] - x[-2:0:-1]])
    i = np.arange(1, n - 1) + (n - 2)  # the original points 1 ... N - 2 in ext
    d = ext[i - m] - 2.0 * ext[i] + ext[i + m]
    return np.einsum("ia,ia->a", d, d) / (2.0 * m * m * len(d)), len(d)


def deviations(
    data,
    rate_hz: float,
    kind: str = "oadev",
    *,
    axes: tuple[str, ...] | None = None,
    per_octave: int = 1,
    taus: str = "octave",
    m=None,
    alpha=None,
) -> Deviations:
    """The ``kind`` deviation (:data:`KINDS`) of rate samples, per axis.

    Args:
        data: rate samples [SI], shape (n,) or (n, A); no NaN.
        rate_hz: sample rate [Hz].
        kind: ``"adev"``, ``"oadev"``, ``"mdev"``, ``"tdev"``, ``"hdev"``, ``"ohdev"``,
            ``"totdev"``.
        axes: axis names (default ``"0", "1", ...``).
        per_octave: averaging times per octave (``taus="octave"``).
        taus: ``"octave"`` (1, 2, 4, ... tau0, ``per_octave`` a factor of two), ``"decade"``
            (1, 2, 5, 10, 20, 50, ... tau0, as frequency-stability tables give them) or
            ``"all"`` (every averaging factor the estimator allows: slow on long logs).
        m: explicit averaging factors instead, integers >= 1 within what ``kind`` allows.
        alpha: the noise type for the EDF, one for all or (A, K); default: read from the
            local log-log slope of each curve (the modified variances' slopes are one lower
            than the others').

    Examples:
        >>> import numpy as np
        >>> y = np.random.default_rng(2).standard_normal(1 << 16)  # white rate noise, 1 Hz
        >>> d = deviations(y, 1.0, "mdev", m=[1, 64])  # white rate: MDEV -> N / sqrt(2 tau)
        >>> [round(float(v), 1) for v in d.deviation[0] * np.sqrt(d.tau * np.array([1, 2]))]
        [1.0, 1.0]
    """
    if kind not in KINDS:
        raise ValueError(f"kind={kind!r}; expected one of {', '.join(KINDS)}")
    if not (isinstance(rate_hz, int | float) and math.isfinite(rate_hz) and rate_hz > 0):
        raise ValueError(f"rate_hz={rate_hz!r}; expected a sample rate > 0 [Hz]")
    arr = np.asarray(data, dtype=np.float64)
    arr = arr[:, None] if arr.ndim == 1 else arr
    if arr.ndim != 2:
        raise ValueError(f"data has shape {arr.shape}; expected (samples,) or (samples, axes)")
    if not np.all(np.isfinite(arr)):
        raise ValueError(
            f"data has NaN or infinite values; {kind} needs a log without gaps "
            "(inspro.allan.deviation handles gaps for the overlapping Allan deviation)"
        )
    n, count = arr.shape
    names = tuple(axes) if axes is not None else tuple(str(k) for k in range(count))
    if len(names) != count:
        raise ValueError(f"axes={names!r} names {len(names)} axes; data has {count} columns")
    order = KINDS[kind][0]
    top = n // 2 if order == 2 and kind not in ("mdev", "tdev") else n // 3
    if m is None:
        if top < 1:
            raise ValueError(f"data has {n} samples; {kind} needs at least {2 if top else 3}")
        if taus == "octave":
            grid = tau_grid(n, per_octave)
        elif taus == "decade":
            grid = np.array([k * 10**e for e in range(int(math.log10(top)) + 1) for k in (1, 2, 5)])
        elif taus == "all":
            grid = np.arange(1, top + 1)
        else:
            raise ValueError(f"taus={taus!r}; expected 'octave', 'decade' or 'all'")
        grid = grid[grid <= top]
    else:
        grid = np.asarray(m)
        if (
            grid.ndim != 1
            or not np.all(grid == np.round(grid))
            or np.any(grid < 1)
            or np.any(grid > top)
        ):
            raise ValueError(f"m={m!r}; expected integers in [1, {top}] for {kind} of {n} samples")
        grid = np.unique(grid.astype(np.int64))
    var = np.empty((count, len(grid)))
    terms = np.empty(len(grid), dtype=np.int64)
    x = np.concatenate([np.zeros((1, count)), np.cumsum(arr - arr.mean(axis=0), axis=0)])
    for j, mj in enumerate(int(v) for v in grid):
        var[:, j], terms[j] = _variance(kind, x, mj)
    tau = grid / float(rate_hz)
    if alpha is None:
        alphas = _modified_alpha(tau, var) if kind in ("mdev", "tdev") else slope_alpha(tau, var)
    else:
        alphas = np.broadcast_to(np.asarray(alpha), var.shape)
    known: dict = {}  # one EDF per (m, alpha), whatever the number of axes
    for key in {(int(mj), int(a)) for row in alphas for mj, a in zip(grid, row, strict=True)}:
        known[key] = deviation_edf(kind, key[0], n, key[1])
    edfs = np.array(
        [[known[int(mj), int(a)] for mj, a in zip(grid, row, strict=True)] for row in alphas]
    )
    dev = np.sqrt(var)
    if kind == "tdev":
        dev = dev * tau / math.sqrt(3.0)
    return Deviations(kind, tau, grid, dev, terms, np.array(alphas), edfs, names, float(rate_hz), n)


def _modified_alpha(tau: np.ndarray, mvar: np.ndarray) -> np.ndarray:
    """Noise type from the local log-log slope mu of the modified Allan variance (MVAR ~
    tau^mu, alpha = -mu - 1: white and flicker PM apart, unlike the Allan variance's)."""
    if len(tau) < 2:
        return np.zeros(mvar.shape, dtype=int)
    mu = np.gradient(np.log(np.maximum(mvar, np.finfo(float).tiny)), np.log(tau), axis=-1)
    return np.clip(np.round(-mu - 1), -2, 2).astype(int)


def deviation_edf(kind: str, m: int, samples: int, alpha: int, *, resolution: int = _CAP) -> float:
    """Equivalent degrees of freedom of the ``kind`` deviation at averaging factor ``m`` of a
    log of ``samples`` rate samples, for power-law noise of type ``alpha`` (2 ... -2).

    - ``oadev``: the NIST SP 1065 table 5 formulas (as :func:`inspro.allan.edf`);
    - ``adev``, ``mdev``, ``tdev``, ``hdev``, ``ohdev``: exact for Gaussian noise of the
      type, sampled (white and flicker noise averaged over each sample interval):
      2 E[V]^2 / Var[V] of the estimator V from the covariance of the differences it
      squares (the approach of Greenhall & Riley 2004, "Uncertainty of stability variances
      based on finite differences", written here for the sampled process; it agrees with
      their continuous-time algorithm as allantools implements it to 1 % for m >= 64 (2 %
      for flicker PM), and with the spread of the estimates over simulated logs at m = 1 ...
      16, where the sampling matters and theirs is up to 13 % off);
    - ``totdev``: b (N / m) - c of NIST SP 1065 table 7 for white, flicker and random-walk
      FM (b, c = 1.50, 0; 1.17, 0.22; 0.93, 0.36); at m = 1 (where it is the overlapping
      Allan deviation) and for white and flicker PM, which the table leaves out, the
      overlapping Allan variance's (for phase noise an approximation).

    ``resolution``: averaging factors above it are computed at it, the overlapping outputs
    thinned in proportion (power-law noise is self-similar; the tests hold 128 against the
    full resolution to 5e-4).
    """
    if kind not in KINDS:
        raise ValueError(f"kind={kind!r}; expected one of {', '.join(KINDS)}")
    if alpha not in (2, 1, 0, -1, -2):
        raise ValueError(f"alpha={alpha!r}; expected one of 2, 1, 0, -1, -2")
    points = samples + 1
    if kind == "oadev" or (kind == "totdev" and (alpha >= 1 or m == 1)):
        return float(edf(points, m, alpha))  # at m = 1 the total deviation is the OADEV
    if kind == "totdev":
        b, c = {0: (1.50, 0.0), -1: (1.17, 0.22), -2: (0.93, 0.36)}[alpha]
        return max(1.0, b * points / m - c)
    span = {2: 2 * m, 3: 3 * m}[KINDS[kind][0]] + (m - 1) * (kind in ("mdev", "tdev"))
    outputs = points - span if KINDS[kind][1] else (points - span - 1) // m + 1
    return max(1.0, _exact_edf(kind, m, max(outputs, 1), alpha, resolution))


# --- equivalent degrees of freedom --------------------------------------------------------


def _kernel(kind: str, m: int) -> np.ndarray:
    """The weights on the integrated series x of one difference the estimator squares."""
    if KINDS[kind][0] == 3:
        h = np.zeros(3 * m + 1)
        h[[0, m, 2 * m, 3 * m]] = (-1.0, 3.0, -3.0, 1.0)
        return h
    h = np.zeros(2 * m + 1)
    h[[0, m, 2 * m]] = (1.0, -2.0, 1.0)
    if kind in ("mdev", "tdev"):
        h = np.convolve(h, np.ones(m))  # summed over m consecutive starts
    return h


def _flicker(lags: np.ndarray) -> np.ndarray:
    """The covariance (up to a constant, which differences cancel) of unit flicker noise
    averaged over each sample interval: the second difference of -t^2 ln|t| / 2."""

    def g(t):
        t = np.abs(np.asarray(t, dtype=float))
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(t > 0, -0.5 * t * t * np.log(np.where(t > 0, t, 1.0)), 0.0)

    return g(lags + 1.0) - 2.0 * g(lags) + g(lags - 1.0)


def _dense_covariance(k: np.ndarray, flicker: bool, lags: int) -> np.ndarray:
    """cov(z_0, z_l), l = 0 ... lags - 1, of z_j = sum_i k_i b_{i+j} on unit white (or
    flicker) noise b."""
    a = np.correlate(k, k, "full")  # the kernel's autocorrelation, lags -(L-1) ... L-1
    half = len(k) - 1
    if not flicker:
        out = np.zeros(lags)
        n = min(lags, half + 1)
        out[:n] = a[half : half + n]
        return out
    r = _flicker(np.arange(-half, half + lags, dtype=float))
    return np.correlate(r, a, "valid")


def _sparse_covariance(h: np.ndarray, flicker: bool, lags: np.ndarray) -> np.ndarray:
    """The same for a kernel of a few taps (an unmodified difference on the phase) at the
    given lags."""
    (at,) = np.nonzero(h)
    c = np.zeros(len(lags))
    for p in at:
        for q in at:
            shift = lags + (q - p)
            c += h[p] * h[q] * (_flicker(shift.astype(float)) if flicker else (shift == 0))
    return c


def _exact_edf(kind: str, m: int, outputs: int, alpha: int, cap: int = _CAP) -> float:
    """2 E[V]^2 / Var[V] of the estimator V = mean of ``outputs`` squared differences (of
    stride 1 when overlapping, m when not) for Gaussian power-law noise of type ``alpha``
    (S_y ~ f^alpha, sampled: white and flicker noise averaged over each sample interval).
    An unmodified difference on phase noise (alpha 2, 1) is computed on its few taps at full
    resolution; every other case at averaging factor ``cap`` when m is larger, the
    overlapping outputs thinned in proportion (power-law noise is self-similar: checked
    against the full resolution to 2e-4 in the tests)."""
    overlapping = KINDS[kind][1]
    flicker = alpha in (1, -1)
    if alpha >= 1 and kind not in ("mdev", "tdev"):
        h = _kernel(kind, m)
        stride = 1 if overlapping else m
        reach = 4 * len(h) if flicker else len(h)
        j = np.arange(0, min(outputs, reach // stride + 1))
        c = _sparse_covariance(h, flicker, j * stride)
        var = c[0] ** 2 + 2.0 * np.sum((1.0 - j[1:] / outputs) * c[1:] ** 2)
        return float(outputs * c[0] ** 2 / var)
    if m > cap:
        if overlapping:
            outputs = max(1, math.floor((outputs - 1) * cap / m) + 1)
        m = cap
    stride = 1 if overlapping else m
    k = _kernel(kind, m)
    for _ in range({2: 0, 1: 0, 0: 1, -1: 1, -2: 2}[alpha]):
        k = np.cumsum(k[::-1])[::-1][1:]  # onto the rate, then its increments: x_i = sum_{j<i} y_j
    reach = len(k) * (4 if flicker else 1)
    lags = min((outputs - 1) * stride, reach) + 1
    c = _dense_covariance(k, flicker, lags)
    j = np.arange(1, outputs)
    j = j[j * stride < lags]
    var = c[0] ** 2 + 2.0 * np.sum((1.0 - j / outputs) * c[j * stride] ** 2)
    return float(outputs * c[0] ** 2 / var)
