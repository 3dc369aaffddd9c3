"""Interface curvature κ = ∇·n (n out of the metal) by height functions, for the surface-tension term
of Eq. 8 (σ κ ∇α1, balanced-force CSF). Height functions are what keeps spurious currents near round-off
(VALIDATION.md: plain CSF with a smoothed α gives ~3 m/s for Ti-6Al-4V).

In a cut cell the heights are column sums of α1 over COLUMN_HALF cells either side, along the axis d
closest to the normal (from plic.mycs_normal), in the 3×3 block of columns around it; with h_x, h_y,
h_xx, h_yy, h_xy their central differences (cell units),

    κ = −[h_xx (1 + h_y²) + h_yy (1 + h_x²) − 2 h_xy h_x h_y] / [Δ (1 + h_x² + h_y²)^{3/2}],

the same expression whichever side of the interface the metal is on (Popinet 2009, J. Comput. Phys.
228:5838, without his adaptive stencils). A column is usable only if it crosses the interface once
(metal at one end, gas at the other); where the axis closest to the normal has an unusable column, the
next closest is tried, and where none works κ is the mean of the
neighbouring cut cells' valid values (none: 0, and the count is returned so a caller can see it).
In a one-cell-thick slab the transverse direction contributes nothing, giving the 2-D curvature.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .plic import _cd, mycs_normal
from .vof import PURE

#: Cells counted either side of the centre in a height column (columns of 7).
COLUMN_HALF = 3


@njit(cache=True)
def _height_curvature(f, i, j, k, d, inv_h, H):
    """κ from the 3×3 columns along d around (i, j, k); NaN if a column does not cross the interface.
    H is a 3×3 scratch array for the heights."""
    for a in range(-1, 2):
        for b in range(-1, 2):
            s = 0.0
            for t in range(-COLUMN_HALF, COLUMN_HALF + 1):
                s += _cd(f, i, j, k, d, t, a, b)
            lo = _cd(f, i, j, k, d, -COLUMN_HALF, a, b)
            hi = _cd(f, i, j, k, d, COLUMN_HALF, a, b)
            if not ((lo > 0.5 and hi < 0.5) or (lo < 0.5 and hi > 0.5)):
                return math.nan
            H[a + 1, b + 1] = s
    hx = 0.5 * (H[2, 1] - H[0, 1])
    hy = 0.5 * (H[1, 2] - H[1, 0])
    hxx = H[2, 1] - 2.0 * H[1, 1] + H[0, 1]
    hyy = H[1, 2] - 2.0 * H[1, 1] + H[1, 0]
    hxy = 0.25 * (H[2, 2] - H[2, 0] - H[0, 2] + H[0, 0])
    return -(hxx * (1.0 + hy * hy) + hyy * (1.0 + hx * hx) - 2.0 * hxy * hx * hy) * inv_h / (1.0 + hx * hx + hy * hy) ** 1.5


@njit(cache=True)
def curvature(f, h, kappa):
    """κ [1/m] in every cut cell of f (grid spacing h), NaN elsewhere. Returns the number of cut cells
    whose κ came from neither their own heights nor a neighbour's (set to 0)."""
    nx, ny, nz = f.shape
    kappa[:] = math.nan
    inv_h = 1.0 / h
    cut = np.zeros(f.shape, np.bool_)
    H = np.empty((3, 3))
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                c = f[i, j, k]
                if c <= PURE or c >= 1.0 - PURE:
                    continue
                cut[i, j, k] = True
                mx, my, mz = mycs_normal(f, i, j, k)
                # axes by decreasing |m|: the next one is tried where the first has an unusable column
                a0, a1, a2 = abs(mx), abs(my), abs(mz)
                order = (0, 1, 2)
                if a1 > a0 and a1 >= a2:
                    order = (1, 0, 2) if a0 >= a2 else (1, 2, 0)
                elif a2 > a0 and a2 > a1:
                    order = (2, 0, 1) if a0 >= a1 else (2, 1, 0)
                elif a2 > a1:
                    order = (0, 2, 1)
                for d in order:
                    kd = _height_curvature(f, i, j, k, d, inv_h, H)
                    if not math.isnan(kd):
                        kappa[i, j, k] = kd
                        break
    missing = 0
    fill = kappa.copy()
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                if not cut[i, j, k] or not math.isnan(kappa[i, j, k]):
                    continue
                s = 0.0
                n = 0
                for a in range(max(i - 1, 0), min(i + 2, nx)):
                    for b in range(max(j - 1, 0), min(j + 2, ny)):
                        for c in range(max(k - 1, 0), min(k + 2, nz)):
                            v = kappa[a, b, c]
                            if cut[a, b, c] and not math.isnan(v):
                                s += v
                                n += 1
                if n:
                    fill[i, j, k] = s / n
                else:
                    fill[i, j, k] = 0.0
                    missing += 1
    kappa[:] = fill
    return missing
