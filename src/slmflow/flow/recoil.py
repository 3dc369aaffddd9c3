"""Recoil pressure (paper Eq. 8, third term):

    f_r = p_r(T) ∇α1,   p_r = 0.54 p0 exp(L_v M (T − T_LV)/(R T T_LV))   (materials.recoil_pressure),

the normal push of the evaporating surface into the metal (∇α1 points into the metal, |∇α1| n = ∇α1).
On each face ∇α1 is the same two-point difference the pressure gradient uses (as in surface_tension.py),
so a uniform p_r on a flat surface is balanced exactly by a pressure jump and only its variation along the
surface drives flow. p_r on a face is the mean of its two cells' values.
"""

from __future__ import annotations

import numpy as np

from .projection import face_mean


def recoil_face_forces(alpha1: np.ndarray, p_recoil: np.ndarray, h: float) -> tuple[np.ndarray, ...]:
    """Face components of f_r [N/m³] from the cell recoil pressures p_recoil [Pa] (wall faces 0)."""
    faces = []
    pf = face_mean(p_recoil)
    for a in range(3):
        fa = np.zeros_like(pf[a])
        if alpha1.shape[a] > 1:
            d = np.diff(alpha1, axis=a) / h
            sl = [slice(None)] * 3
            sl[a] = slice(1, -1)
            fa[tuple(sl)] = pf[a][tuple(sl)] * d
        faces.append(fa)
    return tuple(faces)
