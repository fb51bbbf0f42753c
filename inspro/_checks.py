"""Boundary checks shared by the public functions.

Values are checked only when they are concrete (NumPy / Python / committed JAX arrays). Under a
caller's own ``jit``, ``vmap`` or ``grad`` the values are tracers and only shapes can be
checked; the docstrings of the public functions say so.
"""

from __future__ import annotations

import math

import jax
import numpy as np

from .earth import Earth

#: Where the linear (small-angle, small-error) models stop being trustworthy: an attitude
#: error above this many degrees, a position error above this fraction of the Earth radius.
ANGLE_LIMIT_DEG = 5.0
POSITION_LIMIT = 0.01
#: The runtime's own footprint (Python, NumPy, JAX, compiled programs) [bytes].
_RUNTIME_BYTES = 0.6e9


def concrete(x) -> np.ndarray | None:
    """``x`` as a NumPy array, or None if it is a tracer (value unknown at trace time)."""
    if isinstance(x, jax.core.Tracer):
        return None
    try:
        return np.asarray(x)
    except (jax.errors.TracerArrayConversionError, jax.errors.ConcretizationTypeError):
        return None


def check_latitude(latitude, name: str = "latitude") -> None:
    lat = concrete(latitude)
    if lat is None:
        return
    if lat.ndim != 0:
        raise ValueError(f"{name} must be a scalar in radians, got an array of shape {lat.shape}")
    value = float(lat)
    if not math.isfinite(value):
        raise ValueError(f"{name}={value!r} must be a finite number (radians)")
    if abs(value) > math.pi / 2 * (1 + 1e-12):
        raise ValueError(
            f"{name}={value!r} rad ({math.degrees(value):.6g} deg) is outside [-90, 90] deg; "
            f"{name} is in radians (use inspro.units.DEG)"
        )


def check_time_grid(t, name: str = "t") -> np.ndarray | None:
    """Check an output time grid [s]: 0-d or 1-d, finite, >= 0, strictly increasing."""
    shape = np.shape(t)
    if len(shape) > 1:
        raise ValueError(f"{name} must be a scalar or a 1-d grid of times [s], got shape {shape}")
    if len(shape) == 1 and shape[0] == 0:
        raise ValueError(f"{name} is empty; expected at least one time [s]")
    arr = concrete(t)
    if arr is None:
        return None
    arr = arr.astype(np.float64)
    if not np.all(np.isfinite(arr)):
        bad = int(np.flatnonzero(~np.isfinite(np.atleast_1d(arr)))[0])
        raise ValueError(
            f"{name} contains a non-finite value at index {bad}; times must be finite [s]"
        )
    flat = np.atleast_1d(arr)
    if flat[0] < 0:
        raise ValueError(
            f"{name} starts at {float(flat[0])!r} s; the grid must start at or after 0 s"
        )
    steps = np.diff(flat)
    if np.any(steps <= 0):
        k = int(np.flatnonzero(steps <= 0)[0])
        raise ValueError(
            f"{name} must be strictly increasing; {name}[{k + 1}]={float(flat[k + 1])!r} s follows "
            f"{name}[{k}]={float(flat[k])!r} s"
        )
    return arr


def check_finite_leaves(tree, name: str) -> None:
    """Every concrete leaf of ``tree`` (a pytree dataclass) must be finite."""
    for path, leaf in jax.tree_util.tree_flatten_with_path(tree)[0]:
        arr = concrete(leaf)
        if arr is None:
            continue
        if not np.all(np.isfinite(arr)):
            field = jax.tree_util.keystr(path).lstrip(".")
            raise ValueError(f"{name}.{field}={leaf!r} must be finite (SI units); got NaN or inf")


def check_earth(earth) -> None:
    if not isinstance(earth, Earth):
        raise ValueError(f"earth must be an inspro.Earth, got {type(earth).__name__}")


def available_memory() -> float:
    """Bytes a run may use: the available physical memory, or the address-space limit of
    the process (``ulimit -v``) less the runtime's footprint, whichever is smaller."""
    import os
    import resource

    avail = float("inf")
    try:  # MemAvailable counts the page cache the kernel would give back
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    avail = float(line.split()[1]) * 1024.0
                    break
    except OSError:
        try:
            avail = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
        except (ValueError, OSError, AttributeError):
            pass
    soft, _hard = resource.getrlimit(resource.RLIMIT_AS)
    if soft != resource.RLIM_INFINITY:
        avail = min(avail, soft - _RUNTIME_BYTES)
    return max(avail, 0.0)
