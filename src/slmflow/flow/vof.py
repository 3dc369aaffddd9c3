"""Geometric VOF advection of the metal fraction α1 (paper Eq. 10, ∂α1/∂t + ∇·(α1 u) = 0).

Scheme: PLIC reconstruction (plic.py: MYC normal, analytic plane constant) with directional splitting,
one 1-D sweep per direction, the order rotated every step, and the cell-centred dilation term of
Weymouth & Yue (2010, J. Comput. Phys. 229:2853):

    α ← α − Δt/Δx (F_{i+½} − F_{i−½}) + Δt/Δx c (u_{i+½} − u_{i−½}),   c = [α^n > ½] fixed over the step.

F is the geometric flux: the metal volume PLIC places in the slab a face sweeps out of its upwind cell in Δt.
With c fixed, the dilation terms of the sweeps add up to c ∇·u, zero for a discretely divergence-free
field, so the metal volume in a closed box is conserved to round-off; for a sweep Courant number ≤ ½ the
fraction stays in [0, 1] up to round-off (Weymouth & Yue, Theorem 1). No clipping is applied, so nothing
hides a violation: the caller checks both.

Why split PLIC and not the paper's isoAdvector: on a uniform Cartesian grid the split scheme is exact in
the volume balance, bounded by construction, and its reversed-vortex errors are published (Basilisk,
VALIDATION.md); isoAdvector's advantages are for unstructured meshes.

Velocities live on the faces of the MAC grid: the velocity along axis a on the
a-faces, shapes (n0+1, n1, n2), (n0, n1+1, n2), (n0, n1, n2+1) in the arrays' axis order (axis 0 is z in the melt stage).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from ..jit import by_size
from .plic import mycs_normal, plane_alpha, segment_fraction

#: Fractions within this of 0 or 1 are advected as uniform cells (no plane is fitted).
PURE = 1e-12
#: The largest Courant number of one sweep for which the scheme stays bounded (Weymouth & Yue 2010).
MAX_SWEEP_COURANT = 0.5


@njit(cache=True, parallel=True)
def _reconstruct_kernel(f, m, alpha):
    """PLIC plane (m, α) of every cut cell; m[...] = 0 marks a cell advected as uniform. The threads share
    the y planes: the cut cells of a plate lie in a few z planes (axis 0 of the melt stage's arrays)."""
    n0, n1, n2 = f.shape
    for j in prange(n1):
        for i in range(n0):
            for k in range(n2):
                c = f[i, j, k]
                if c <= PURE or c >= 1.0 - PURE:
                    m[i, j, k, 0] = 0.0
                    m[i, j, k, 1] = 0.0
                    m[i, j, k, 2] = 0.0
                    continue
                mx, my, mz = mycs_normal(f, i, j, k)
                m[i, j, k, 0] = mx
                m[i, j, k, 1] = my
                m[i, j, k, 2] = mz
                alpha[i, j, k] = plane_alpha(mx, my, mz, c)


@njit(cache=True, parallel=True)
def _sweep_kernel(f, c, U, axis, r, m, alpha, flux):
    """One split sweep along axis with face velocities U and r = Δt/Δx; f updated in place (the face
    fluxes first, then the cells: each loop writes only its own face or cell)."""
    n0, n1, n2 = f.shape
    n_ax = f.shape[axis]
    for i0 in prange(U.shape[0]):
        i = np.int64(i0)                   # signed, like j and k: (i, j, k)[axis] and q − 1 below
        for j in range(U.shape[1]):
            for k in range(U.shape[2]):
                s = U[i, j, k] * r
                if s == 0.0:
                    flux[i, j, k] = 0.0
                    continue
                ci, cj, ck = i, j, k
                q = (i, j, k)[axis]
                up = q - 1 if s > 0.0 else q
                up = min(max(up, 0), n_ax - 1)       # inflow through the box edge: zero-gradient fraction
                if axis == 0:
                    ci = up
                elif axis == 1:
                    cj = up
                else:
                    ck = up
                mx = m[ci, cj, ck, 0]
                my = m[ci, cj, ck, 1]
                mz = m[ci, cj, ck, 2]
                if mx == 0.0 and my == 0.0 and mz == 0.0:
                    frac = f[ci, cj, ck]
                elif s > 0.0:
                    frac = segment_fraction(mx, my, mz, alpha[ci, cj, ck], axis, 1.0 - s, 1.0)
                else:
                    frac = segment_fraction(mx, my, mz, alpha[ci, cj, ck], axis, 0.0, -s)
                flux[i, j, k] = frac * s
    for i in prange(n0):
        for j in range(n1):
            for k in range(n2):
                if axis == 0:
                    df = flux[i + 1, j, k] - flux[i, j, k]
                    du = U[i + 1, j, k] - U[i, j, k]
                elif axis == 1:
                    df = flux[i, j + 1, k] - flux[i, j, k]
                    du = U[i, j + 1, k] - U[i, j, k]
                else:
                    df = flux[i, j, k + 1] - flux[i, j, k]
                    du = U[i, j, k + 1] - U[i, j, k]
                f[i, j, k] += -df + c[i, j, k] * du * r


reconstruct = by_size(_reconstruct_kernel)
_sweep = by_size(_sweep_kernel)


class VOFAdvection:
    """Split PLIC advection on a uniform grid: work arrays allocated once, one call per time step."""

    def __init__(self, shape: tuple[int, int, int], spacing: tuple[float, float, float]):
        self.shape = tuple(int(n) for n in shape)
        self.spacing = tuple(float(dx) for dx in spacing)
        self.m = np.zeros(self.shape + (3,))
        self.alpha = np.zeros(self.shape)
        self.fluxes = [np.zeros(tuple(n + (a == d) for a, n in enumerate(self.shape))) for d in range(3)]
        self.steps = 0

    def max_sweep_courant(self, u, v, w, dt: float) -> float:
        """Largest |U| Δt / Δx over the three directions."""
        return max(float(np.abs(U).max()) * dt / dx if U.size else 0.0 for U, dx in zip((u, v, w), self.spacing))

    def step(self, f: np.ndarray, u: np.ndarray, v: np.ndarray, w: np.ndarray, dt: float,
             after_sweep=None) -> None:
        """Advance f (metal fraction, cell centred) by dt in place; the sweep order rotates each call.
        Directions with a single cell are not swept (their faces are the box's walls).

        after_sweep(axis, U, flux, c, r), if given, runs after each sweep with that sweep's face
        velocities, metal fluxes (fractions of a cell volume), the dilation indicator c and r = Δt/Δx:
        the seam through which the energy is moved with the same fluxes (energy_advection.py)."""
        c = (f > 0.5).astype(f.dtype)
        axes = [d for d in range(3) if self.shape[d] > 1]
        start = self.steps % len(axes)
        for n in range(len(axes)):
            d = axes[(start + n) % len(axes)]
            reconstruct(f, self.m, self.alpha)
            _sweep(f, c, (u, v, w)[d], d, dt / self.spacing[d], self.m, self.alpha, self.fluxes[d])
            if after_sweep is not None:
                after_sweep(d, (u, v, w)[d], self.fluxes[d], c, dt / self.spacing[d])
        self.steps += 1
