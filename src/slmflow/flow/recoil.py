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
def _recoil_kernel(alpha1, px, py, pz, dx, f0, f1, f2):
    """f_r on the interior faces: the face's p_r (px, py, pz) times its cells' α1 difference over dx; walls 0."""
    n0, n1, n2 = alpha1.shape
    for i0 in prange(n0 + 1):
        i = np.int64(i0)                   # signed, like j and k (a parallel loop's index may be unsigned)
        for j in range(n1 + 1):
            for k in range(n2 + 1):
                if j < n1 and k < n2:
                    f0[i, j, k] = px[i, j, k] * ((alpha1[i, j, k] - alpha1[i - 1, j, k]) / dx) if 0 < i < n0 else 0.0
                if i < n0 and k < n2:
                    f1[i, j, k] = py[i, j, k] * ((alpha1[i, j, k] - alpha1[i, j - 1, k]) / dx) if 0 < j < n1 else 0.0
                if i < n0 and j < n1:
                    f2[i, j, k] = pz[i, j, k] * ((alpha1[i, j, k] - alpha1[i, j, k - 1]) / dx) if 0 < k < n2 else 0.0


_recoil = by_size(_recoil_kernel)


def recoil_face_forces(alpha1: np.ndarray, p_recoil: np.ndarray, dx: float) -> tuple[np.ndarray, ...]:
    """Face components of f_r [N/m³] from the cell recoil pressures p_recoil [Pa] (wall faces 0)."""
    n0, n1, n2 = alpha1.shape
    faces = (np.empty((n0 + 1, n1, n2)), np.empty((n0, n1 + 1, n2)), np.empty((n0, n1, n2 + 1)))
    _recoil(np.ascontiguousarray(alpha1, dtype=float), *face_mean(p_recoil), float(dx), *faces)
    return faces


class RecoilForce:
    """The recoil pressure as a FaceForce of the flow step (terms.py); not capillary: it pushes a free body."""

    name = "recoil"
    capillary = False

    def face_forces(self, ctx: FaceContext) -> tuple[np.ndarray, ...]:
        return recoil_face_forces(ctx.f, ctx.props.recoil_of_T(ctx.T), ctx.dx)
