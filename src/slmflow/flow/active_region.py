"""The active region of the melt-pool flow ("flow only where there is melt"): the
bounding box of the metal cells that are molten or within a margin of the solidus, grown by a band of
cells on every side and clipped to the domain. Outside it the velocity is zero and only the thermal
equation runs; while nothing is molten there is no box and no flow step runs at all.
"""

from __future__ import annotations

import numpy as np

#: Cells with α1 above this count as metal for the active region.
METAL_FRACTION = 1e-6


def active_box(alpha1: np.ndarray, T: np.ndarray, T_threshold: float, band: int) -> tuple[slice, slice, slice] | None:
    """Slices of the active box, or None when no metal cell has T ≥ T_threshold."""
    hot = (alpha1 > METAL_FRACTION) & (T >= T_threshold)
    if not hot.any():
        return None
    out = []
    for a in range(3):
        idx = np.flatnonzero(hot.any(axis=tuple(b for b in range(3) if b != a)))
        out.append(slice(max(int(idx[0]) - band, 0), min(int(idx[-1]) + band + 1, alpha1.shape[a])))
    return tuple(out)


def union_box(a: tuple[slice, slice, slice] | None, b: tuple[slice, slice, slice] | None):
    """The smallest box holding boxes a and b (either may be None)."""
    if a is None or b is None:
        return a if b is None else b
    return tuple(slice(min(x.start, y.start), max(x.stop, y.stop)) for x, y in zip(a, b))


def face_slices(box: tuple[slice, slice, slice], axis: int) -> tuple[slice, slice, slice]:
    """The faces of component `axis` that belong to the box (its walls included)."""
    return tuple(slice(s.start, s.stop + 1) if a == axis else s for a, s in enumerate(box))
