"""Darcy damping of the mushy zone (paper Eq. 8, fourth term; Voller & Prakash 1987):

    f_D = −D u,   D = K_c (α1 − α_m)² / (α_m³ + C_k)   [kg m⁻³ s⁻¹],

with α_m = α1 · f_m(T) the molten volume fraction (the error-function law under Eq. 8,
materials.melt_fraction). D is 0 in the gas and in fully molten metal and K_c/C_k in solid metal. It is
applied implicitly: it enters the diagonal of the viscous solve (viscosity.py) and the projection's face
coefficient β = 1/(ρ_f + Δt D_f), so a solid cell's velocity decays as 1/(1 + Δt D/ρ) per step at any Δt
and the term has no time-step limit.
"""

from __future__ import annotations

import numpy as np

from .projection import face_mean
from .terms import FaceContext


def darcy_coefficient(alpha1: np.ndarray, melt_fraction: np.ndarray, K_c: float, C_k: float) -> np.ndarray:
    """D [kg m⁻³ s⁻¹] per cell from α1 and the melt fraction f_m(T) of the metal (α_m = α1 f_m)."""
    am = alpha1 * melt_fraction
    return K_c * (alpha1 - am) ** 2 / (am ** 3 + C_k)


class DarcyDamping:
    """The Darcy term as a Damping of the flow step (terms.py): D on the faces, the mean of its two cells."""

    name = "darcy"

    def __init__(self, K_c: float, C_k: float):
        self.K_c, self.C_k = K_c, C_k

    def face_coefficient(self, ctx: FaceContext) -> tuple[np.ndarray, ...]:
        return face_mean(darcy_coefficient(ctx.f, ctx.melt_fraction, self.K_c, self.C_k))
