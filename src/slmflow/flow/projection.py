"""MAC-grid pieces of the fractional-step projection (paper Eq. 6): face densities from α1, the
divergence of the face velocities, the pressure-gradient correction, and the viscous term.

Layout: u (nx+1, ny, nz), v (nx, ny+1, nz), w (nx, ny, nz+1); walls are the box's faces (normal
velocity 0, no slip). With β = 1/ρ_f on the faces, a step is

    u* = uⁿ + Δt (viscous + face forces / ρ_f + g),  ∇·(β ∇p) = ∇·u*/Δt,  uⁿ⁺¹ = u* − Δt β ∇p.

The viscous term here is ∇·(μ ∇u) per component, explicit, with μ = α1 μ1 + (1 − α1) μ2 in the cells, taken as is at the cell
centres (the cells between two faces) and harmonically to the edges (four cells: a gas face beside
a metal cell stays gas-like, so the explicit limit is set by the face's own fluid): enough for the capillary verification cases (Δt is capillary-limited there).
The melt-pool solver (solver.py) uses the full stress ∇·(μ(∇u + ∇uᵀ)) implicitly instead (viscosity.py).
"""

from __future__ import annotations

import numpy as np
from numba import njit


def face_mean(q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A cell field on the x, y, z faces: the mean of the two cells beside each face (a wall face takes
    its one cell's value)."""
    return tuple(face_mean_axis(q, ax) for ax in range(3))


#: Axis permutations (a, b, c) that bring face component a to axis 0 — the frame the per-component
#: kernels (viscosity.py, momentum_advection.py) are written in.
FRAMES = ((0, 1, 2), (1, 0, 2), (2, 0, 1))


def face_mean_axis(q: np.ndarray, axis: int) -> np.ndarray:
    """A cell field on the faces normal to `axis`: the mean of the two cells beside each face (a wall face
    takes its one cell's value)."""
    lo = np.concatenate([np.take(q, [0], axis=axis), q], axis=axis)
    hi = np.concatenate([q, np.take(q, [-1], axis=axis)], axis=axis)
    return 0.5 * (lo + hi)


def zero_walls(x: np.ndarray, axis: int) -> None:
    """Zero a face array of component `axis` on the box's two walls normal to it (in place)."""
    sl = [slice(None)] * 3
    sl[axis] = 0
    x[tuple(sl)] = 0.0
    sl[axis] = -1
    x[tuple(sl)] = 0.0


def face_density(alpha: np.ndarray, rho1: float, rho2: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """ρ on the faces from the cells' ρ = α1 ρ1 + (1 − α1) ρ2 (face_mean)."""
    return face_mean(alpha * rho1 + (1.0 - alpha) * rho2)


@njit(cache=True)
def divergence(u, v, w, h, out):
    nx, ny, nz = out.shape
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                out[i, j, k] = (u[i + 1, j, k] - u[i, j, k] + v[i, j + 1, k] - v[i, j, k] + w[i, j, k + 1] - w[i, j, k]) / h


@njit(cache=True)
def correct(u, v, w, p, bx, by, bz, dt, h):
    """u −= Δt β ∂p on the interior faces (wall faces keep zero normal velocity)."""
    nx, ny, nz = p.shape
    c = dt / h
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                if i > 0:
                    u[i, j, k] -= c * bx[i, j, k] * (p[i, j, k] - p[i - 1, j, k])
                if j > 0:
                    v[i, j, k] -= c * by[i, j, k] * (p[i, j, k] - p[i, j - 1, k])
                if k > 0:
                    w[i, j, k] -= c * bz[i, j, k] * (p[i, j, k] - p[i, j, k - 1])


@njit(cache=True, inline="always")
def _mu(mu, i, j, k):
    nx, ny, nz = mu.shape
    return mu[min(max(i, 0), nx - 1), min(max(j, 0), ny - 1), min(max(k, 0), nz - 1)]


@njit(cache=True, inline="always")
def _shift(i, j, k, axis, d):
    """(i, j, k) moved by d along axis."""
    if axis == 0:
        return i + d, j, k
    if axis == 1:
        return i, j + d, k
    return i, j, k + d


@njit(cache=True)
def viscous_component(U, mu, axis, h, out):
    """out = ∇·(μ ∇U) on the interior faces of the component U along axis (no slip at the walls: a
    tangential neighbour past a wall is the mirror −U)."""
    n0, n1, n2 = U.shape
    out[:] = 0.0
    inv = 1.0 / (h * h)
    for i in range(n0):
        for j in range(n1):
            for k in range(n2):
                q = (i, j, k)[axis]
                if q == 0 or q == U.shape[axis] - 1:
                    continue                          # a wall face: normal velocity stays 0
                c = U[i, j, k]
                # the cells beside this face along the axis: lo = index q − 1, hi = index q
                li, lj, lk = _shift(i, j, k, axis, -1)
                acc = 0.0
                for b in range(3):
                    for sgn in (-1, 1):
                        a0, a1, a2 = _shift(i, j, k, b, sgn)
                        inside = 0 <= a0 < n0 and 0 <= a1 < n1 and 0 <= a2 < n2
                        nb = U[a0, a1, a2] if inside else -c
                        if b == axis:
                            # μ of the cell between the two faces
                            m = _mu(mu, i, j, k) if sgn > 0 else _mu(mu, li, lj, lk)
                        else:
                            # the edge shared with the neighbour across b: harmonic mean of the four
                            # cells around it (the two beside this face and the two beside the next)
                            o = 0 if sgn > 0 else -1
                            c0 = _shift(i, j, k, b, o)
                            c1 = _shift(i, j, k, b, o + 1)
                            c2 = _shift(li, lj, lk, b, o)
                            c3 = _shift(li, lj, lk, b, o + 1)
                            m = 4.0 / (1.0 / _mu(mu, c0[0], c0[1], c0[2]) + 1.0 / _mu(mu, c1[0], c1[1], c1[2])
                                       + 1.0 / _mu(mu, c2[0], c2[1], c2[2]) + 1.0 / _mu(mu, c3[0], c3[1], c3[2]))
                        acc += m * (nb - c)
                out[i, j, k] = acc * inv
