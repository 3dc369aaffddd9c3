"""Melt-pool size from the liquidus isosurface, on cell-centred fields.

Along every grid line of an axis, the melt region is where the metal (α' ≥ ½) is at or above T_l; its two
ends are located between cell centres by linear interpolation of T − T_l (at the face where the metal
ends, when it ends before T falls below T_l). The pool's length (x), width (y) are the largest such
extents; its depth is the distance from the bed top to the deepest crossing along z.
"""

from __future__ import annotations

import numpy as np

METAL_THRESHOLD = 0.5


def _ends(F: np.ndarray, axis: int, coord: np.ndarray, dx: float):
    """Lower and upper crossing positions of F = 0 along `axis`, per line (NaN where F ≤ 0 on the line)."""
    pos = F > 0
    n = F.shape[axis]
    any_ = pos.any(axis=axis)
    first = np.argmax(pos, axis=axis)
    last = n - 1 - np.argmax(np.flip(pos, axis=axis), axis=axis)

    def take(idx):
        return np.take_along_axis(F, np.expand_dims(np.clip(idx, 0, n - 1), axis), axis).squeeze(axis)

    f_in, f_out = take(first), take(first - 1)
    frac = np.where((first > 0) & np.isfinite(f_out), f_in / np.where(f_in - f_out != 0, f_in - f_out, 1.0), 0.5)
    lo = coord[first] - np.clip(frac, 0.0, 1.0) * dx
    lo = np.where(first == 0, coord[0] - 0.5 * dx, lo)
    g_in, g_out = take(last), take(last + 1)
    frac = np.where((last < n - 1) & np.isfinite(g_out), g_in / np.where(g_in - g_out != 0, g_in - g_out, 1.0), 0.5)
    hi = coord[last] + np.clip(frac, 0.0, 1.0) * dx
    hi = np.where(last == n - 1, coord[-1] + 0.5 * dx, hi)
    return np.where(any_, lo, np.nan), np.where(any_, hi, np.nan)


def melt_pool_size(T: np.ndarray, alpha: np.ndarray, dx: float, T_liquidus: float, bed_top: float) -> tuple[float, float, float]:
    """(length, width, depth) [m] of the region at or above T_liquidus; zeros when nothing is molten."""
    metal = alpha >= METAL_THRESHOLD
    if not np.any(metal & (T >= T_liquidus)):
        return 0.0, 0.0, 0.0
    # outside the metal F = -inf: the melt ends at the metal's face, not by interpolation into the gas
    F = np.where(metal, T - T_liquidus, -np.inf)
    nz, ny, nx = T.shape
    xc, yc, zc = ((np.arange(n) + 0.5) * dx for n in (nx, ny, nz))
    with np.errstate(invalid="ignore", divide="ignore"):
        lo, hi = _ends(F, 2, xc, dx)
        length = np.nanmax(hi - lo)
        lo, hi = _ends(F, 1, yc, dx)
        width = np.nanmax(hi - lo)
        lo, _ = _ends(F, 0, zc, dx)
        depth = bed_top - np.nanmin(lo)
    return float(length), float(width), float(max(depth, 0.0))
