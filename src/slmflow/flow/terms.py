"""The two interfaces of the flow step's optional terms (solver.py), so that a new term is one file.

- :class:`FaceForce`: an explicit force per volume on the faces (Eq. 8: surface tension, Marangoni,
  recoil). The solver sums the active ones and weights them by 2ρ_f/(ρ1 + ρ2); a force marked
  ``capillary`` is internal to a body of metal, so the sum of the capillary forces has its net force on
  each free body removed (surface_tension.remove_net_force) before the others are added.
- :class:`Damping`: an implicit linear damping −D u (Eq. 8: Darcy; the resting particles'
  penalization, coupling/penalization.py). The
  solver adds the sum of the active coefficients D_f to the viscous solve's diagonal and to the
  projection's β = 1/(ρ_f + Δt D_f), so a damping imposes no time-step limit.

Both read a :class:`FaceContext`: the step's α1, T, face densities and cell size, and the melt fraction
f_m(T), computed once when a term first asks for it. The capillary terms read ``f_cap``: α1, or, with
moving powder, α' = min(1, α1 + φ_p), so that melt and the particles it touches are one metal body to
surface tension (the melt wets the powder) instead of a gas–melt interface round each particle.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol, Sequence

import numpy as np

if TYPE_CHECKING:
    from .solver import FlowProperties


class FaceContext:
    """What the face terms of one step read: α1 `f`, T, the face densities, the cell size `dx`, and the
    powder particles' volume fraction `phi` (None without powder)."""

    def __init__(self, f: np.ndarray, T: np.ndarray, rho_f: Sequence[np.ndarray], dx: float, props: "FlowProperties",
                 phi: np.ndarray | None = None, capillary_metal: np.ndarray | None = None):
        self.f, self.T, self.rho_f, self.dx, self.props, self.phi = f, T, rho_f, dx, props, phi
        #: the metal the capillary terms see: α1, or with wetting particles α' = min(1, α1 + φ_p)
        self.f_cap = f if capillary_metal is None else capillary_metal
        self._fm: np.ndarray | None = None

    @property
    def melt_fraction(self) -> np.ndarray:
        """f_m(T) of the metal in each cell (materials.melt_fraction), computed on first use."""
        if self._fm is None:
            self._fm = self.props.melt_fraction_of_T(self.T)
        return self._fm


class FaceForce(Protocol):
    name: str
    capillary: bool

    def face_forces(self, ctx: FaceContext) -> Sequence[np.ndarray]:
        """The force per volume [N/m³] on the faces of each axis (before the 2ρ/(ρ1 + ρ2) weight), walls 0."""
        ...


class Damping(Protocol):
    name: str

    def face_coefficient(self, ctx: FaceContext) -> Sequence[np.ndarray]:
        """The damping coefficient D [kg m⁻³ s⁻¹] on the faces of each axis."""
        ...
