"""PLIC geometry of a unit cube: the volume under a plane, its inverse, and interface normals.

The interface in a cell is the plane m·x = α in cell-local coordinates x ∈ [0, 1]³, the metal (α1 = 1
side) on m·x ≤ α, so m points out of the metal. The volume–plane relations are the analytic ones of
Scardovelli & Zaleski (2000, J. Comput. Phys. 164:228), written here for the cube [0, 1]³; the normal is
the mixed Youngs-centred scheme (MYC) of Aulisa, Manservisi, Scardovelli & Zaleski (2007, J. Comput.
Phys. 225:2301), the one Basilisk's ``vof.h`` uses, so the reversed-vortex errors of VALIDATION.md compare
like with like. The paper's solver (OpenFOAM isoAdvector) works on unstructured meshes; on slmflow's
Cartesian grid a split PLIC scheme is the standard, cheaper choice that conserves volume to round-off
(see vof.py).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: |m| components below this count as zero (axis-aligned planes) in the case split of the volume formula.
TINY = 1e-14
#: plane_alpha: stop when the volume matches to this, or the bracket on α is this narrow (× |m|₁) ...
ALPHA_VOLUME_TOL = 1e-15
ALPHA_BRACKET_TOL = 1e-16
#: ... within this many iterations; the derivative dV/dα is a central difference over this step (× |m|₁).
ALPHA_MAX_ITER = 100
ALPHA_DIFF_STEP = 1e-7
#: Newton iterations on a cubic piece of the volume's inverse (3–5 from the linear start; the cap is a guard).
CUBIC_MAX_ITER = 40


@njit(cache=True, inline="always")
def _sorted3(a, b, c):
    if a > b:
        a, b = b, a
    if b > c:
        b, c = c, b
    if a > b:
        a, b = b, a
    return a, b, c


@njit(cache=True, inline="always")
def _unit_sorted(mx, my, mz, s):
    """|m| / s sorted ascending (s = |m|₁), the two smallest set to 0 below TINY: the frame of _volume_half."""
    m1, m2, m3 = _sorted3(abs(mx) / s, abs(my) / s, abs(mz) / s)
    if m1 < TINY:
        m1 = 0.0
    if m2 < TINY:
        m2 = 0.0
    return m1, m2, m3


@njit(cache=True)
def _volume_half(m1, m2, m3, a):
    """Volume under m·x = a in the unit cube for 0 ≤ m1 ≤ m2 ≤ m3, m1 + m2 + m3 = 1, 0 ≤ a ≤ 1/2."""
    m12 = m1 + m2
    if a < m1:
        return a * a * a / (6.0 * m1 * m2 * m3)
    if a < m2:
        return a * (a - m1) / (2.0 * m2 * m3) + m1 * m1 / (6.0 * m2 * m3)
    if a < min(m12, m3):
        return (a * a * (3.0 * m12 - a) + m1 * m1 * (m1 - 3.0 * a) + m2 * m2 * (m2 - 3.0 * a)) / (6.0 * m1 * m2 * m3)
    if m3 < m12:
        return (a * a * (3.0 - 2.0 * a) + m1 * m1 * (m1 - 3.0 * a) + m2 * m2 * (m2 - 3.0 * a)
                + m3 * m3 * (m3 - 3.0 * a)) / (6.0 * m1 * m2 * m3)
    return (2.0 * a - m12) / (2.0 * m3)


@njit(cache=True)
def plane_volume(mx, my, mz, alpha):
    """Fraction of the unit cube [0, 1]³ where mx·x + my·y + mz·z ≤ alpha (any signs, any scale)."""
    s = abs(mx) + abs(my) + abs(mz)
    if s == 0.0:
        return 1.0 if alpha >= 0.0 else 0.0
    # reflect negative components (x → 1 − x) and scale to |m|₁ = 1
    a = (alpha - min(mx, 0.0) - min(my, 0.0) - min(mz, 0.0)) / s
    if a <= 0.0:
        return 0.0
    if a >= 1.0:
        return 1.0
    m1, m2, m3 = _unit_sorted(mx, my, mz, s)
    if a <= 0.5:
        return _volume_half(m1, m2, m3, a)
    return 1.0 - _volume_half(m1, m2, m3, 1.0 - a)


@njit(cache=True)
def _alpha_half(m1, m2, m3, v):
    """The inverse of _volume_half: the a with _volume_half(m1, m2, m3, a) = v, 0 ≤ v ≤ 1/2 (Scardovelli &
    Zaleski 2000). The volume is a³/(6 m1 m2 m3) up to the first corner (a = m1), quadratic in a up to the
    second (a = m2) and linear past the third when m3 ≥ m1 + m2: there a is a root in closed form. Between,
    it is a cubic in a, solved by Newton from the linear interpolation of its piece's end volumes, kept in
    the piece (bisection otherwise), to round-off."""
    m12 = m1 + m2
    v1 = m1 * m1 / (6.0 * m2 * m3) if m1 > 0.0 else 0.0
    v2 = v1 + (m2 - m1) / (2.0 * m3)
    if v < v1:
        return (6.0 * m1 * m2 * m3 * v) ** (1.0 / 3.0)
    if v < v2:
        return 0.5 * (m1 + math.sqrt(max(8.0 * m2 * m3 * v - m1 * m1 / 3.0, 0.0)))
    p6 = 6.0 * m1 * m2 * m3
    corner = False                          # the piece past a = m3 (the plane cuts all three far edges)
    if m3 >= m12:
        v3 = m12 / (2.0 * m3)
        if v >= v3:
            return m3 * v + 0.5 * m12
        lo, hi = m2, m12
    else:
        v3 = (m3 * m3 * (3.0 * m12 - m3) + m1 * m1 * (m1 - 3.0 * m3) + m2 * m2 * (m2 - 3.0 * m3)) / p6
        if v < v3:
            lo, hi = m2, m3
        else:
            lo, hi, v2, v3, corner = m3, 0.5, v3, 0.5, True
    a = lo + (v - v2) / (v3 - v2) * (hi - lo) if v3 > v2 else lo
    # 6 m1 m2 m3 (V(a) − v) = g(a): a²(3 m12 − a) or a²(3 − 2a), − 3 Σ mi² a + Σ mi³ − 6 m1 m2 m3 v
    q = m1 * m1 * m1 + m2 * m2 * m2 - p6 * v
    s2 = m1 * m1 + m2 * m2
    if corner:
        q += m3 * m3 * m3
        s2 += m3 * m3
    for _ in range(CUBIC_MAX_ITER):
        if corner:
            g = a * a * (3.0 - 2.0 * a) - 3.0 * s2 * a + q
            dg = 6.0 * a * (1.0 - a) - 3.0 * s2
        else:
            g = a * a * (3.0 * m12 - a) - 3.0 * s2 * a + q
            dg = 3.0 * a * (2.0 * m12 - a) - 3.0 * s2
        if g > 0.0:
            hi = a
        else:
            lo = a
        an = a - g / dg if dg > 0.0 else 0.5 * (lo + hi)
        if not (lo <= an <= hi):
            an = 0.5 * (lo + hi)
        if an == a:
            break
        a = an
    return a


@njit(cache=True)
def plane_alpha(mx, my, mz, f):
    """The α with plane_volume(m, α) = f for 0 < f < 1: the inverse of the volume formula (_alpha_half),
    then a safeguarded Newton on the monotone volume itself, which stops at once where that is exact to
    ALPHA_VOLUME_TOL (nearly always) and otherwise polishes it. Started from the linear guess α = f
    instead, the Newton ran 36 iterations on average over a melt pool's cut cells, a third of them to the
    ALPHA_MAX_ITER cap where round-off kept the volume off by more than the tolerance."""
    lo = min(mx, 0.0) + min(my, 0.0) + min(mz, 0.0)
    hi = max(mx, 0.0) + max(my, 0.0) + max(mz, 0.0)
    s = hi - lo
    if s == 0.0:                            # no normal, no plane (mycs_normal never returns one)
        return 0.0
    m1, m2, m3 = _unit_sorted(mx, my, mz, s)
    ah = _alpha_half(m1, m2, m3, min(f, 1.0 - f))
    a = min(max(lo + s * (ah if f <= 0.5 else 1.0 - ah), lo), hi)
    for _ in range(ALPHA_MAX_ITER):
        v = plane_volume(mx, my, mz, a) - f
        if abs(v) < ALPHA_VOLUME_TOL:
            break
        if v > 0.0:
            hi = a
        else:
            lo = a
        # Newton with dV/dα from a central difference, kept inside the bracket (else bisection)
        h = ALPHA_DIFF_STEP * s
        dv = (plane_volume(mx, my, mz, a + h) - plane_volume(mx, my, mz, a - h)) / (2.0 * h)
        an = a - v / dv if dv > 0.0 else 0.5 * (lo + hi)
        if not (lo < an < hi):
            an = 0.5 * (lo + hi)
        if hi - lo < ALPHA_BRACKET_TOL * s or an == a:
            break
        a = an
    return a


@njit(cache=True, inline="always")
def _c(f, i, j, k):
    """Fraction with zero-gradient continuation past the grid's edges."""
    n0, n1, n2 = f.shape
    return f[min(max(i, 0), n0 - 1), min(max(j, 0), n1 - 1), min(max(k, 0), n2 - 1)]


@njit(cache=True, inline="always")
def cyclic_cell(f, i, j, k, d, t, a, b):
    """Fraction at offset t along axis d and a, b along the next two axes (cyclic)."""
    if d == 0:
        return _c(f, i + t, j + a, k + b)
    if d == 1:
        return _c(f, i + b, j + t, k + a)
    return _c(f, i + a, j + b, k + t)


@njit(cache=True)
def mycs_normal(f, i, j, k):
    """MYC normal of cell (i, j, k), pointing out of the metal, scaled to |m|₁ = 1.

    Candidates: three height-function-like "central" normals (columns of three cells along x, y or z in
    a cross of five columns) and Youngs' gradient of the 3×3×3 block; the central one with the largest
    dominant component, unless Youngs' dominant component is smaller (Aulisa et al. 2007). A direction
    whose two ends hold equal metal (a one-cell-thick slab, say) offers no central candidate.
    """
    best = (0.0, 0.0, 0.0)
    best_dom = -1.0
    for d in range(3):
        lo_end = 0.0
        hi_end = 0.0
        h1p = 0.0
        h1m = 0.0
        h2p = 0.0
        h2m = 0.0
        for t in range(-1, 2):
            h1p += cyclic_cell(f, i, j, k, d, t, 1, 0)
            h1m += cyclic_cell(f, i, j, k, d, t, -1, 0)
            h2p += cyclic_cell(f, i, j, k, d, t, 0, 1)
            h2m += cyclic_cell(f, i, j, k, d, t, 0, -1)
            for u in range(-1, 2):
                lo_end += cyclic_cell(f, i, j, k, d, -1, t, u)
                hi_end += cyclic_cell(f, i, j, k, d, 1, t, u)
        if lo_end == hi_end:
            continue
        md = 1.0 if lo_end > hi_end else -1.0        # metal on the −d side: normal along +d
        m1 = -0.5 * (h1p - h1m)                      # −∂h/∂e, h the metal height of a column,
        m2 = -0.5 * (h2p - h2m)                      # whichever side the metal is on
        s1 = 1.0 + abs(m1) + abs(m2)
        dom = 1.0 / s1
        if dom > best_dom:
            best_dom = dom
            if d == 0:
                best = (md / s1, m1 / s1, m2 / s1)
            elif d == 1:
                best = (m2 / s1, md / s1, m1 / s1)
            else:
                best = (m1 / s1, m2 / s1, md / s1)
    # Youngs: −∇f from the 3×3×3 block with weights (1, 2, 1) across each direction
    gx = 0.0
    gy = 0.0
    gz = 0.0
    for a in range(-1, 2):
        for b in range(-1, 2):
            w = (2.0 - abs(a)) * (2.0 - abs(b))
            gx += w * (_c(f, i + 1, j + a, k + b) - _c(f, i - 1, j + a, k + b))
            gy += w * (_c(f, i + a, j + 1, k + b) - _c(f, i + a, j - 1, k + b))
            gz += w * (_c(f, i + a, j + b, k + 1) - _c(f, i + a, j + b, k - 1))
    sy = abs(gx) + abs(gy) + abs(gz)
    if sy > 0.0:
        ydom = max(abs(gx), max(abs(gy), abs(gz))) / sy
        if best_dom < 0.0 or best_dom > ydom:
            return -gx / sy, -gy / sy, -gz / sy
    if best_dom < 0.0:
        return 0.0, 0.0, 1.0
    return best


@njit(cache=True)
def segment_fraction(mx, my, mz, alpha, axis, x0, x1):
    """Metal fraction of the slice x_axis ∈ [x0, x1] of the unit cube cut by m·x = α (the region a face
    flux sweeps out of its upwind cell), as a fraction of the slice's volume."""
    w = x1 - x0
    if w <= 0.0:
        return 0.0
    if axis == 0:
        return plane_volume(mx * w, my, mz, alpha - mx * x0)
    if axis == 1:
        return plane_volume(mx, my * w, mz, alpha - my * x0)
    return plane_volume(mx, my, mz * w, alpha - mz * x0)


def volume_fraction_of(phi, nsub: int, x, y, z, dx, dy, dz):
    """Cell metal fractions of the region phi(x, y, z) ≥ 0 (numpy, for initial conditions): phi must be
    1-Lipschitz (a signed distance, or a min/max of them), so a cell whose centre value exceeds half its
    diagonal is pure; cut cells are sampled with nsub³ points. x, y, z are 1-D arrays of cell centres."""
    X, Y, Z = np.meshgrid(x, y, z, indexing="ij")
    p = phi(X, Y, Z)
    f = (p >= 0).astype(float)
    half = 0.5 * math.sqrt(dx * dx + dy * dy + dz * dz)
    off = (np.arange(nsub) + 0.5) / nsub - 0.5
    ox, oy, oz = np.meshgrid(off * dx, off * dy, off * dz, indexing="ij")
    # each sample counts through a ramp of one sample spacing across the surface instead of a step:
    # the estimate then varies smoothly with the surface's position (a step's O(1/nsub) jitter would
    # swamp second differences, e.g. height-function curvatures)
    ramp = min(dx, dy, dz) / nsub
    for a, b, c in zip(*np.nonzero(np.abs(p) <= half)):
        f[a, b, c] = np.mean(np.clip(0.5 + phi(x[a] + ox, y[b] + oy, z[c] + oz) / ramp, 0.0, 1.0))
    return f
