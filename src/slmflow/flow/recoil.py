"""Recoil pressure (paper Eq. 8, third term):

    f_r = p_r(T) ∇α1,   p_r = 0.54 p0 exp(L_v M (T − T_LV)/(R T T_LV))   (materials.recoil_pressure),

the normal push of the evaporating surface into the metal (∇α1 points into the metal, |∇α1| n = ∇α1).
On each face ∇α1 is the same two-point difference the pressure gradient uses (as in surface_tension.py),
so a uniform p_r on a flat surface is balanced exactly by a pressure jump and only its variation along the
surface drives flow. p_r on a face is the mean of its two cells' values.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from ..jit import by_size
from .projection import face_mean
from .terms import FaceContext


@njit(cache=True, parallel=True)
def _recoil_kernel(alpha1, px, py, pz, h, fx, fy, fz):
    """f_r on the interior faces: the face's p_r (px, py, pz) times its cells' α1 difference over h; walls 0."""
    nx, ny, nz = alpha1.shape
    for i0 in prange(nx + 1):
        i = np.int64(i0)                   # signed, like j and k (a parallel loop's index may be unsigned)
        for j in range(ny + 1):
            for k in range(nz + 1):
                if j < ny and k < nz:
                    fx[i, j, k] = px[i, j, k] * ((alpha1[i, j, k] - alpha1[i - 1, j, k]) / h) if 0 < i < nx else 0.0
                if i < nx and k < nz:
                    fy[i, j, k] = py[i, j, k] * ((alpha1[i, j, k] - alpha1[i, j - 1, k]) / h) if 0 < j < ny else 0.0
                if i < nx and j < ny:
                    fz[i, j, k] = pz[i, j, k] * ((alpha1[i, j, k] - alpha1[i, j, k - 1]) / h) if 0 < k < nz else 0.0


_recoil = by_size(_recoil_kernel)


def recoil_face_forces(alpha1: np.ndarray, p_recoil: np.ndarray, h: float) -> tuple[np.ndarray, ...]:
    """Face components of f_r [N/m³] from the cell recoil pressures p_recoil [Pa] (wall faces 0)."""
    nx, ny, nz = alpha1.shape
    faces = (np.empty((nx + 1, ny, nz)), np.empty((nx, ny + 1, nz)), np.empty((nx, ny, nz + 1)))
    _recoil(np.ascontiguousarray(alpha1, dtype=float), *face_mean(p_recoil), float(h), *faces)
    return faces


class RecoilForce:
    """The recoil pressure as a FaceForce of the flow step (terms.py); not capillary: it pushes a free body."""

    name = "recoil"
    capillary = False

    def face_forces(self, ctx: FaceContext) -> tuple[np.ndarray, ...]:
        return recoil_face_forces(ctx.f, ctx.props.recoil_of_T(ctx.T), ctx.dx)
