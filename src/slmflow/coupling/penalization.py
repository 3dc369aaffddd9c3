"""Resting powder particles as obstacles of the melt flow: Brinkman volume penalization (Angot, Bruneau &
Fabrie 1999, Numer. Math. 81:497), the implicit form of the paper's IB velocity correction (§2.3 step 8,
u = v_p + ω_p × r in the covered cells, blended by the solid fraction) for particles at rest (v_p = 0).

A face is damped by −D u with the Carman–Kozeny coefficient of the mushy zone (Eq. 8's Darcy law, the same
K_c and C_k), with the particles' volume fraction φ_p as the solid:

    D = K_c φ_p² / ((1 − φ_p)³ + C_k)   [kg m⁻³ s⁻¹],   on the faces the mean of the two cells,

so a face inside a particle holds the melt as firmly as solid metal does (K_c/C_k), one at its edge in
proportion to its covered share, and gas and melt away from particles are not touched. Like Darcy it enters
the viscous solve's diagonal and the projection's β = 1/(ρ_f + Δt D_f) (flow/solver.py): implicit, no
time-step limit, and the projection keeps ∇·u = 0 with the damped faces, which is the PISO-IB choice here:
one projection per step, the forcing inside it (not a correction after it, which would break ∇·u = 0 at
the particle's edge and need another projection; DESIGN.md names Kempe & Fröhlich 2012 for that route).

A moving particle (v_p ≠ 0: the fluid force of Eq. 5 and the DEM) would damp u − v_p instead; this version
keeps the particles at rest.
"""

from __future__ import annotations

import numpy as np

from ..flow.projection import face_mean
from ..flow.terms import FaceContext


def penalization_coefficient(phi: np.ndarray, K_c: float, C_k: float) -> np.ndarray:
    """D [kg m⁻³ s⁻¹] per cell from the particles' volume fraction φ_p."""
    return K_c * phi ** 2 / ((1.0 - np.minimum(phi, 1.0)) ** 3 + C_k)


class ParticlePenalization:
    """The resting particles as a Damping of the flow step (flow/terms.py)."""

    name = "particle_penalization"

    def __init__(self, K_c: float, C_k: float):
        self.K_c, self.C_k = K_c, C_k

    def face_coefficient(self, ctx: FaceContext) -> tuple[np.ndarray, ...]:
        return face_mean(penalization_coefficient(ctx.phi, self.K_c, self.C_k))
