"""Interface curvature κ = ∇·n (n out of the metal) by height functions, for the surface-tension term
of Eq. 8 (σ κ ∇α1, balanced-force CSF). Height functions are what keeps spurious currents near round-off
(VALIDATION.md: plain CSF with a smoothed α gives ~3 m/s for Ti-6Al-4V).

In a cut cell the heights are column sums of α1 along the axis d closest to the normal (from
plic.mycs_normal), in the 3×3 block of columns around it: each column spans COLUMN_HALF cells either side
of the centre and is extended, end by end, up to COLUMN_MAX cells while its end cell is still cut, so that
it holds the whole crossing; a column counts only if it then ends in pure metal on one side and pure gas
on the other, oriented like the centre column (Popinet 2009, J. Comput. Phys. 228:5838, who likewise asks
for full and empty ends). Heights are measured from one origin for all nine columns. With h_x, h_y, h_xx,
h_yy, h_xy their central differences (cell units),

    κ = −[h_xx (1 + h_y²) + h_yy (1 + h_x²) − 2 h_xy h_x h_y] / [Δ (1 + h_x² + h_y²)^{3/2}],

the same expression whichever side of the interface the metal is on. A stencil steeper than
h_x² + h_y² > MAX_SLOPE2 is unusable too: the central differences' truncation error grows steeply with the
slope, and at a body diagonal (h_x = h_y = ±1) the formula reads a sphere of R = 10 cells 9.8 % low even
from exact point heights (0.25 % on an axis); on the D = 20-cell droplet such cells, 5 % low, made the
spurious currents grow with refinement (5.1e-2 m/s against 1.5e-2 on D = 10; 2.6e-2 with the limit).
Where the axis closest to the normal has an unusable stencil the next closest is tried; where none works
κ is the mean of the valid values of the cut cells within FILL_RADIUS cells (the 5×5×5 block), over
FILL_PASSES passes. On a sphere of 10 cells
the fill covers about half of the cut cells (210 of 457), those with normals near the diagonals, whose
columns cannot reach a full cell; a truncated column there (the earlier rule, ends merely on either side
of ½) read κ 12 % low, and that error grew the static droplet's spurious currents to 2 m/s.

Why the fill reaches two cells: a bulge of a filled cell raises the off-centre heights of its neighbours'
stencils, which lowers their κ, and so the filled cell's own κ; over the 3×3×3 block that anti-restoring
share was large enough to make the static droplet (D = 10 cells) unstable: its spurious velocity grew
e-fold every ~6 µs from 10 µs on, to 100 m/s at 75 µs. Over the 5×5×5 block the filled cell's response is
diluted by the cells whose stencils do not reach it, and the spurious velocity decays instead (1.6e-2 m/s
at 1 µs, 1.5e-3 at 18 µs, 1.5e-4 at 57 µs).
In a one-cell-thick slab the transverse direction contributes nothing, giving the 2-D curvature.

Bodies too small for height columns (FILL_MIN_SHARE). A sphere under about 8 cells across has heights in few
of its cut cells (3 of 117 at D = 5, 19 of 165 at D = 6, none at D ≤ 4), so the fill either found nothing
(κ = 0: no surface tension at all) or spread those few values over the whole body, whatever its shape. A
uniform κ holds any shape at rest, so deformations were not pulled back, and the fill's anti-restoring share
made them grow: a static D = 6-cell droplet went from 5e-3 to 6 m/s in 200 µs. In the powder bed at 10 µm
every melted particle (18–56 µm) is such a body. Where fewer than FILL_MIN_SHARE of the cut cells in a cell's
FILL_RADIUS block have heights, the cell takes κ = ∇·n from the corner normals of the once-smoothed fraction
(_normals_curvature; Brackbill et al. 1992, J. Comput. Phys. 100:335) instead. It is noisy (spread 14–29 %
about the mean on spheres of D = 3–6 cells) but answers at any size and follows the shape: the l = 2
oscillation of a droplet 4–8 cells across keeps its period within 16–28 % of Rayleigh–Lamb, where the
fill gave none. Its price is spurious currents of the order of the capillary speed √(σ/ρR) on a static
droplet that small (docs/record.md). Bodies of 10 cells and more never reach this branch.

The fourth-order height function tried against the spurious currents, and why it was not kept, is in
docs/tried.md.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ..jit import by_size
from .plic import _c, cyclic_cell, mycs_normal
from .vof import PURE

#: Cells counted either side of the centre in a height column (columns of 7) ...
COLUMN_HALF = 3
#: ... extended, end by end, up to this many cells while the end cell is still cut (a steep column's
#: interface can span more than 7 cells; a truncated column gave κ errors of −12 % on D = 10 cells).
COLUMN_MAX = 5
#: A column end is pure metal (gas) when its fraction is within this of 1 (0): the height it gives is
#: then exact to this many cells.
END_PURE = 1e-6
#: Neighbour-mean passes that fill the cut cells without valid heights.
FILL_PASSES = 2
#: Reach of that mean [cells]: 2 is the 5×5×5 block; over the 3×3×3 block (1) the static droplet went
#: unstable (see above).
FILL_RADIUS = 2
#: A cut cell without heights takes the fill only where at least this share of the cut cells in its
#: FILL_RADIUS block have heights of their own; elsewhere the interface is too small for its columns (a body a
#: few cells across: a melted powder particle) and the cell takes the divergence of the smoothed normals
#: (_normals_curvature). On spheres the filled cells' share is ≥ 0.32 from D = 10 cells up (so D ≥ 10 keeps
#: the fill), 0.22–0.40 at D = 8, 0.06–0.22 at D = 6, < 0.07 at D = 5.
FILL_MIN_SHARE = 0.23
#: Steepest usable height stencil, h_x² + h_y² (slopes in cells per cell). From exact point heights on a
#: sphere of R = 10 cells the formula's error at this slope is at most 1.7 % (9.8 % at the body diagonal,
#: h_x² + h_y² = 2). A lower limit fills more cells with their neighbours' mean: at 1.0 the D = 20-cell
#: droplet's peak currents halve again (1.2e-2 m/s against 2.6e-2) but the filled patches flatten the l = 2
#: oscillation's κ and slow it by 5.9 % (2.4 % at 1.2); at 0.8 and 0.9 the patches went unstable like the
#: 3×3×3 fill (the D = 20 droplet's currents grew after ~20 and ~35 µs).
MAX_SLOPE2 = 1.2


@njit(cache=True)
def _height_curvature(f, i, j, k, d, inv_dx, H):
    """κ from the 3×3 columns along d around (i, j, k); NaN if a column does not cross the interface
    completely. H is a 3×3 scratch array for the heights."""
    up = cyclic_cell(f, i, j, k, d, 1, 0, 0) < cyclic_cell(f, i, j, k, d, -1, 0, 0)      # metal below, gas above
    for a in range(-1, 2):
        for b in range(-1, 2):
            lo = -COLUMN_HALF                  # extend each end until it is pure, up to COLUMN_MAX
            while lo > -COLUMN_MAX and END_PURE < cyclic_cell(f, i, j, k, d, lo, a, b) < 1.0 - END_PURE:
                lo -= 1
            hi = COLUMN_HALF
            while hi < COLUMN_MAX and END_PURE < cyclic_cell(f, i, j, k, d, hi, a, b) < 1.0 - END_PURE:
                hi += 1
            f_lo, f_hi = cyclic_cell(f, i, j, k, d, lo, a, b), cyclic_cell(f, i, j, k, d, hi, a, b)
            if up and not (f_lo >= 1.0 - END_PURE and f_hi <= END_PURE):
                return math.nan
            if not up and not (f_lo <= END_PURE and f_hi >= 1.0 - END_PURE):
                return math.nan
            s = 0.0
            for t in range(lo, hi + 1):
                s += cyclic_cell(f, i, j, k, d, t, a, b)
            # the metal beyond the column's metal end, counted from ±COLUMN_MAX: one origin for all nine
            H[a + 1, b + 1] = s + (lo + COLUMN_MAX if up else COLUMN_MAX - hi)
    hx = 0.5 * (H[2, 1] - H[0, 1])
    hy = 0.5 * (H[1, 2] - H[1, 0])
    if hx * hx + hy * hy > MAX_SLOPE2:
        return math.nan
    hxx = H[2, 1] - 2.0 * H[1, 1] + H[0, 1]
    hyy = H[1, 2] - 2.0 * H[1, 1] + H[1, 0]
    hxy = 0.25 * (H[2, 2] - H[2, 0] - H[0, 2] + H[0, 0])
    return -(hxx * (1.0 + hy * hy) + hyy * (1.0 + hx * hx) - 2.0 * hxy * hx * hy) * inv_dx / (1.0 + hx * hx + hy * hy) ** 1.5


@njit(cache=True, inline="always")
def _smoothed(f, i, j, k):
    """f at (i, j, k) after one pass of the [¼, ½, ¼] filter along each axis (edges continued)."""
    s = 0.0
    for a in range(-1, 2):
        for b in range(-1, 2):
            for c in range(-1, 2):
                s += (2 - abs(a)) * (2 - abs(b)) * (2 - abs(c)) * _c(f, i + a, j + b, k + c)
    return s / 64.0


@njit(cache=True)
def _normals_curvature(f, i, j, k, inv_dx, S):
    """κ = ∇·n of cell (i, j, k), n = −∇f̃/|∇f̃| at its eight corners (f̃ the smoothed f; the gradient at a
    corner from its eight cells, Youngs), the divergence from the corners' mean on each face (Brackbill et al.
    1992). Far less accurate than the heights (on spheres of D = 3–20 cells its mean is within 4 %, its spread
    10–30 %), but it answers at any size and follows the shape, so a small body is pulled round.
    S is a 4×4×4 scratch array."""
    for a in range(4):
        for b in range(4):
            for c in range(4):
                S[a, b, c] = _smoothed(f, i - 1 + a, j - 1 + b, k - 1 + c)
    div = 0.0
    for p in range(2):
        for q in range(2):
            for r in range(2):
                gx = gy = gz = 0.0
                for u in range(2):
                    for v in range(2):
                        gx += S[p + 1, q + u, r + v] - S[p, q + u, r + v]
                        gy += S[p + u, q + 1, r + v] - S[p + u, q, r + v]
                        gz += S[p + u, q + v, r + 1] - S[p + u, q + v, r]
                g = math.sqrt(gx * gx + gy * gy + gz * gz)
                if g == 0.0:
                    continue
                # n = −g/|g| at this corner; its share of each face mean is ¼, signed by the face's side
                div -= 0.25 * ((2 * p - 1) * gx + (2 * q - 1) * gy + (2 * r - 1) * gz) / g
    return div * inv_dx


@njit(cache=True, inline="always")
def _block_sources(kappa, cut, small, i, j, k):
    """Over the cut cells within FILL_RADIUS of (i, j, k): how many there are, how many of them are sources
    for the fill (a κ of their own, not from the normals), and the sum of those κ."""
    n0, n1, n2 = kappa.shape
    n_cut = 0
    n = 0
    s = 0.0
    for a in range(max(i - FILL_RADIUS, 0), min(i + FILL_RADIUS + 1, n0)):
        for b in range(max(j - FILL_RADIUS, 0), min(j + FILL_RADIUS + 1, n1)):
            for c in range(max(k - FILL_RADIUS, 0), min(k + FILL_RADIUS + 1, n2)):
                if cut[a, b, c]:
                    n_cut += 1
                    v = kappa[a, b, c]
                    if not small[a, b, c] and not math.isnan(v):
                        s += v
                        n += 1
    return n_cut, n, s


@njit(cache=True, parallel=True)
def _curvature_kernel(f, dx, kappa):
    """κ [1/m] in every cut cell of f (grid spacing dx), NaN elsewhere. Returns the number of cut cells
    whose κ came from the smoothed normals (a body too small for heights, above) rather than from heights,
    their own or their neighbours'. Each loop writes only its own cell (the fill reads the previous pass),
    so the parallel and serial codes agree to the bit."""
    n0, n1, n2 = f.shape
    kappa[:] = math.nan
    inv_dx = 1.0 / dx
    cut = np.zeros(f.shape, np.bool_)
    for j in prange(n1):                             # (along y: the cut cells of a plate share a few z planes)
        H = np.empty((3, 3))                         # the stencil's heights, one per thread's plane
        for i in range(n0):
            for k in range(n2):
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
                    kd = _height_curvature(f, i, j, k, d, inv_dx, H)
                    if not math.isnan(kd):
                        kappa[i, j, k] = kd
                        break
    # cut cells without heights where too few of their block's cut cells have heights (a small body):
    # the divergence of the smoothed normals; they are no source for the fill below
    small = np.zeros(f.shape, np.bool_)
    for j in prange(n1):
        for i in range(n0):
            for k in range(n2):
                if not cut[i, j, k] or not math.isnan(kappa[i, j, k]):
                    continue
                n_cut, n_hf, _ = _block_sources(kappa, cut, small, i, j, k)
                if n_hf < FILL_MIN_SHARE * n_cut:
                    small[i, j, k] = True
    for j in prange(n1):
        S = np.empty((4, 4, 4))
        for i in range(n0):
            for k in range(n2):
                if small[i, j, k]:
                    kappa[i, j, k] = _normals_curvature(f, i, j, k, inv_dx, S)
    # the other cut cells without heights of their own: the mean of the valid cut cells within FILL_RADIUS,
    # and where there are none, after FILL_PASSES, of the neighbours filled in the pass before
    for _ in range(FILL_PASSES):
        fill = kappa.copy()
        for j in prange(n1):
            for i in range(n0):
                for k in range(n2):
                    if not cut[i, j, k] or not math.isnan(kappa[i, j, k]):
                        continue
                    _, n, s = _block_sources(kappa, cut, small, i, j, k)
                    if n:
                        fill[i, j, k] = s / n
        kappa[:] = fill
    # every cut cell has κ now: one that is not small has heights within its block, found by the first pass
    return int(small.sum())


curvature = by_size(_curvature_kernel)
