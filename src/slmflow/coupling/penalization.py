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

Moving particles (coupling/motion.py) damp u − V instead, V the particles' rigid velocity v_p + ω_p × r on
the cells they cover (``target``, per cell the fraction-weighted mean of the particles there; 0 in cells of
particles at rest). On a face the damping is the mean of its two cells' D (u − V):

    f_f = −(D_f u_f − S_f),   D_f = ½ (D_lo + D_hi),   S_f = ½ (D_lo V_lo + D_hi V_hi),

so S_f enters the predictor's right-hand side and D_f its diagonal and β as before, and each cell's half
of the face's force, ½ D_c (u_f − V_c), is the share of the particles in that cell (fluid_force.py: the
force of Eq. 5 and its reaction on the fluid are the same numbers).
"""

from __future__ import annotations

import numpy as np

from ..flow.projection import face_mean, face_mean_axis
from ..flow.terms import FaceContext


def penalization_coefficient(phi: np.ndarray, K_c: float, C_k: float) -> np.ndarray:
    """D [kg m⁻³ s⁻¹] per cell from the particles' volume fraction φ_p."""
    return K_c * phi ** 2 / ((1.0 - np.minimum(phi, 1.0)) ** 3 + C_k)


class ParticlePenalization:
    """The resting particles as a Damping of the flow step (flow/terms.py)."""

    name = "particle_penalization"

    def __init__(self, K_c: float, C_k: float):
        self.K_c, self.C_k = K_c, C_k
        #: the particles' rigid velocity per cell of the box, (w, v, u) cell arrays, or None: all at rest
        self.target: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def cell_coefficient(self, ctx: FaceContext) -> np.ndarray:
        return penalization_coefficient(ctx.phi, self.K_c, self.C_k)

    def face_coefficient(self, ctx: FaceContext) -> tuple[np.ndarray, ...]:
        return face_mean(self.cell_coefficient(ctx))

    def face_source(self, ctx: FaceContext) -> tuple[np.ndarray, ...] | None:
        """S_f = ½ (D_lo V_lo + D_hi V_hi) on the faces of each axis [N m⁻³], or None while all rest."""
        if self.target is None:
            return None
        D = self.cell_coefficient(ctx)
        return tuple(face_mean_axis(D * V, a) for a, V in enumerate(self.target))
