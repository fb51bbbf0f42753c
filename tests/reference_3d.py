"""An independent 3D re-check of budget specs: one run of the public propagator per source
axis at its spec (alignment as asked), combined by the DRMS rule. It uses neither the
budget's rows nor its re-check."""

import numpy as np

from inspro import budget, local_level


def horizontal_at_specs(specs: dict, t, latitude, alignment: str = "given") -> np.ndarray:
    """(T,) DRMS [m] of the horizontal error of independent sources at their specs."""
    rows = []
    for s, v in specs.items():
        field, axes = budget.SOURCES_3D[s]
        for ax in axes:
            vec = np.zeros(3)
            vec[ax] = v
            rows.append({field: vec})
    e = local_level.INSErrors(
        **{
            f: np.array([r.get(f, np.zeros(3)) for r in rows])
            for f in ("gyro_bias", "accel_bias", "attitude0", "velocity0")
        }
    )
    nav = local_level.propagate(e, t, latitude, alignment=alignment)
    return np.sqrt(np.sum(np.asarray(nav.horizontal) ** 2, axis=0))
