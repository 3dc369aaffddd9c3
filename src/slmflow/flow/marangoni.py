"""Marangoni (thermocapillary) stress (paper Eq. 8, last term):

    f_M = (dσ/dT) (∇T − n (n·∇T)) |∇α1|   [N/m³],   n = ∇α1/|∇α1|,

the tangential part of the temperature gradient on the interface, spread over the cells where α1 varies.
∇T and ∇α1 are central differences at the cell centres; a face takes the mean of its two cells. The
2ρ/(ρ1 + ρ2) weighting of Eq. 8 is the caller's (solver.py), as for the other surface forces.

The stress acts on a liquid surface only: it is multiplied by the cell's melt fraction f_m(T) (the
error-function law under Eq. 8). The paper leaves that to the Darcy term; without the factor, a solid
surface with a steep temperature gradient is driven at (dσ/dT)∇T/(Δx K_c/C_k) ≈ 1e-3 m/s however solid
it is, which the Darcy test of issue 3 (|u| ≤ 1e-8 m/s in a solid) excludes. A constant dσ/dT is used
(Eq. 9 above the liquidus; below it the melt-fraction factor vanishes anyway).
"""

from __future__ import annotations

import numpy as np

from .projection import face_mean_axis, zero_walls


def marangoni_face_forces(alpha1: np.ndarray, T: np.ndarray, melt_fraction: np.ndarray, dsigma_dT: float,
                          h: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The face components of f_M [N/m³] (interior faces; the wall faces get 0)."""
    gT = [np.gradient(T, h, axis=a) if T.shape[a] > 1 else np.zeros_like(T) for a in range(3)]
    ga = [np.gradient(alpha1, h, axis=a) if alpha1.shape[a] > 1 else np.zeros_like(T) for a in range(3)]
    mag = np.sqrt(ga[0] ** 2 + ga[1] ** 2 + ga[2] ** 2)
    ndT = np.divide(ga[0] * gT[0] + ga[1] * gT[1] + ga[2] * gT[2], mag, out=np.zeros_like(T), where=mag > 0)
    comps = [dsigma_dT * melt_fraction * (gT[a] * mag - ga[a] * ndT) for a in range(3)]
    faces = []
    for a in range(3):
        fa = face_mean_axis(comps[a], a)
        zero_walls(fa, a)
        faces.append(fa)
    return tuple(faces)

