"""Marangoni (thermocapillary) stress (paper Eq. 8, last term):

    f_M = (dσ/dT) (∇T − n (n·∇T)) |∇α1|   [N/m³],   n = ∇α1/|∇α1|,

the tangential part of the temperature gradient on the interface, spread over the cells where α1 varies.
∇T and ∇α1 are central differences at the cell centres; a face takes the mean of its two cells. The
2ρ/(ρ1 + ρ2) weighting of Eq. 8 is the caller's (solver.py), as for the other surface forces.

The stress acts on a liquid surface only: it is multiplied by the cell's melt fraction f_m(T) (the
error-function law under Eq. 8). The paper leaves that to the Darcy term; without the factor, a solid
surface with a steep temperature gradient is driven at (dσ/dT)∇T/(Δx K_c/C_k) ≈ 1e-3 m/s however solid
it is, which the Darcy test (|u| ≤ 1e-8 m/s in a solid, tests/physics) excludes. A constant dσ/dT is used
(Eq. 9 above the liquidus; below it the melt-fraction factor vanishes anyway).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from ..jit import by_size
from .projection import face_mean_axis, zero_walls
from .terms import FaceContext


@njit(cache=True, inline="always")
def _central(q, i, j, k, axis, dx):
    """∂q/∂x_axis at a cell centre: central inside, one-sided at the box's ends, 0 on a one-cell axis (the
    differences and divisions of numpy.gradient)."""
    n = q.shape[axis]
    if n == 1:
        return 0.0
    di, dj, dk = int(axis == 0), int(axis == 1), int(axis == 2)
    m = (i, j, k)[axis]
    if m == 0:
        return (q[i + di, j + dj, k + dk] - q[i, j, k]) / dx
    if m == n - 1:
        return (q[i, j, k] - q[i - di, j - dj, k - dk]) / dx
    return (q[i + di, j + dj, k + dk] - q[i - di, j - dj, k - dk]) / (2.0 * dx)


@njit(cache=True, parallel=True)
def _marangoni_kernel(alpha1, T, melt_fraction, dsigma_dT, dx, cx, cy, cz):
    """The cell stress of the module docstring, its three components into cx, cy, cz."""
    n0, n1, n2 = T.shape
    for i0 in prange(n0):
        i = np.int64(i0)                   # signed, like j and k (a parallel loop's index may be unsigned)
        for j in range(n1):
            for k in range(n2):
                t0, t1, t2 = _central(T, i, j, k, 0, dx), _central(T, i, j, k, 1, dx), _central(T, i, j, k, 2, dx)
                a0 = _central(alpha1, i, j, k, 0, dx)
                a1 = _central(alpha1, i, j, k, 1, dx)
                a2 = _central(alpha1, i, j, k, 2, dx)
                mag = np.sqrt(a0 * a0 + a1 * a1 + a2 * a2)
                ndT = (a0 * t0 + a1 * t1 + a2 * t2) / mag if mag > 0.0 else 0.0
                s = dsigma_dT * melt_fraction[i, j, k]
                cx[i, j, k] = s * (t0 * mag - a0 * ndT)
                cy[i, j, k] = s * (t1 * mag - a1 * ndT)
                cz[i, j, k] = s * (t2 * mag - a2 * ndT)


_marangoni = by_size(_marangoni_kernel)


def marangoni_face_forces(alpha1: np.ndarray, T: np.ndarray, melt_fraction: np.ndarray, dsigma_dT: float,
                          dx: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The face components of f_M [N/m³] (interior faces; the wall faces get 0)."""
    cells = tuple(np.empty(T.shape) for _ in range(3))
    _marangoni(np.ascontiguousarray(alpha1, dtype=float), np.ascontiguousarray(T, dtype=float),
               np.ascontiguousarray(melt_fraction, dtype=float), float(dsigma_dT), float(dx), *cells)
    faces = []
    for a in range(3):
        fa = face_mean_axis(cells[a], a)
        zero_walls(fa, a)
        faces.append(fa)
    return tuple(faces)


class MarangoniForce:
    """The Marangoni stress as a FaceForce of the flow step (terms.py); capillary: internal to a body."""

    name = "marangoni"
    capillary = True

    def face_forces(self, ctx: FaceContext) -> tuple[np.ndarray, ...]:
        return marangoni_face_forces(ctx.f_cap, ctx.T, ctx.melt_fraction, ctx.props.dsigma_dT, ctx.dx)
