"""MAC-grid pieces of the fractional-step projection (paper Eq. 6): face densities from α1, the
divergence of the face velocities and the pressure-gradient correction.

Layout, axes named in the arrays' order (axis 0 is z in the melt stage): U[0] (n0+1, n1, n2), U[1] (n0, n1+1, n2),
U[2] (n0, n1, n2+1); walls are the box's faces (normal
velocity 0, no slip). With β = 1/ρ_f on the faces, a step is

    ∇·(β ∇p) = ∇·u*/Δt,  uⁿ⁺¹ = u* − Δt β ∇p

(the predictor u* and its implicit viscous stress are solver.py's and viscosity.py's).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from ..jit import by_size


def face_mean(q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A cell field on the x, y, z faces: the mean of the two cells beside each face (a wall face takes
    its one cell's value)."""
    return tuple(face_mean_axis(q, ax) for ax in range(3))


#: Axis permutations (a, b, c) that bring face component a to axis 0 — the frame the per-component
#: kernels (viscosity.py, momentum_advection.py) are written in.
FRAMES = ((0, 1, 2), (1, 0, 2), (2, 0, 1))


@njit(cache=True, parallel=True)
def _face_mean_kernel(q, axis, out):
    """out = ½ (q_below + q_above) on the faces normal to axis, a wall face's missing cell repeating its
    one cell (out has q's shape + 1 along axis)."""
    n = q.shape[axis]
    for i0 in prange(out.shape[0]):
        i = np.int64(i0)                   # signed, like j and k (a parallel loop's index may be unsigned)
        for j in range(out.shape[1]):
            for k in range(out.shape[2]):
                if axis == 0:
                    out[i, j, k] = 0.5 * (q[max(i - 1, 0), j, k] + q[min(i, n - 1), j, k])
                elif axis == 1:
                    out[i, j, k] = 0.5 * (q[i, max(j - 1, 0), k] + q[i, min(j, n - 1), k])
                else:
                    out[i, j, k] = 0.5 * (q[i, j, max(k - 1, 0)] + q[i, j, min(k, n - 1)])


_face_mean = by_size(_face_mean_kernel)


def face_mean_axis(q: np.ndarray, axis: int) -> np.ndarray:
    """A cell field on the faces normal to `axis`: the mean of the two cells beside each face (a wall face
    takes its one cell's value)."""
    shape = list(q.shape)
    shape[axis] += 1
    out = np.empty(shape)
    _face_mean(np.ascontiguousarray(q, dtype=float), axis, out)
    return out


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


@njit(cache=True, parallel=True)
def _divergence_kernel(u, v, w, dx, out):
    """out = ∇·u at the cell centres."""
    n0, n1, n2 = out.shape
    for i in prange(n0):
        for j in range(n1):
            for k in range(n2):
                out[i, j, k] = (u[i + 1, j, k] - u[i, j, k] + v[i, j + 1, k] - v[i, j, k] + w[i, j, k + 1] - w[i, j, k]) / dx


@njit(cache=True, parallel=True)
def _correct_kernel(u, v, w, p, bx, by, bz, dt, dx):
    """u −= Δt β ∂p on the interior faces (wall faces keep zero normal velocity)."""
    n0, n1, n2 = p.shape
    c = dt / dx
    for i in prange(n0):
        for j in range(n1):
            for k in range(n2):
                if i > 0:
                    u[i, j, k] -= c * bx[i, j, k] * (p[i, j, k] - p[i - 1, j, k])
                if j > 0:
                    v[i, j, k] -= c * by[i, j, k] * (p[i, j, k] - p[i, j - 1, k])
                if k > 0:
                    w[i, j, k] -= c * bz[i, j, k] * (p[i, j, k] - p[i, j, k - 1])


divergence = by_size(_divergence_kernel)
correct = by_size(_correct_kernel)
