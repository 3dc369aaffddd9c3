"""One resolved particle in a box of liquid or gas: the cases that check the fluid force of Eq. 5 and the
particle's motion (coupling/fluid_force.py, coupling/motion.py) against Archimedes and Stokes, shared by
the tests and the benchmarks.

The box is the flow solver's (walls on all six sides), filled with liquid of density rho_f and viscosity
mu (α1 = 1), except inside the particle, where the fluid is gas (α1 = 1 − φ_p), as in the melt stage
(trim_to_room leaves the particle's cells to φ_p). Optionally a solid plate fills the bottom
`plate_cells` layers (α1 = 1, melt fraction 0: held by the Darcy law) with the particle on it. The
driver loop is the melt stage's order, reduced to what these cases need: a flow step with the particle's
rigid velocity as the penalization's target (recording the fluid force), then the DEM step of the
particle (gravity, the force; no walls: the solid plate holds it through the Darcy law, as in the melt
stage) and its re-voxelisation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..constants import STANDARD_GRAVITY
from ..coupling.motion import ParticleMotion
from ..coupling.resolved import MeltingCriterion, PowderInGrid
from ..dem.contact import ContactLaw
from ..dem.engine import Particles
from ..flow.solver import FlowProperties, FlowSolver, FlowState, FlowTerms
from ..grid import Grid
from ..materials import build_tables, load_material

#: The Darcy constants of the solid plate and of the penalization (the flow section's defaults' order).
K_C, C_K = 1e13, 1e-3
#: Hertz–Mindlin constants of the particle (the powder's defaults: config.ContactSection; ν of Ti-6Al-4V).
CONTACT = (1e8, 0.34, 0.5, 0.5, 0.05)
#: Gas inside the particle [kg/m³, Pa s] (argon's order).
RHO_GAS, MU_GAS = 1.6, 2.2e-5


@dataclass
class ParticleInLiquid:
    shape: tuple[int, int, int]          # (nz, ny, nx)
    dx: float                            # [m]
    centre: tuple[float, float, float]   # (x, y, z) [m]
    radius: float                        # [m]
    rho_p: float                         # particle density [kg/m³]
    rho_f: float                         # liquid density [kg/m³]
    mu: float                            # liquid viscosity [Pa s]
    fixed: bool = False                  # held in place (Archimedes)
    plate_cells: int = 0                 # solid plate layers at the bottom
    liquid: bool = True                  # False: gas everywhere but the plate

    def __post_init__(self):
        nz, ny, nx = self.shape
        self.grid = Grid(nz, ny, nx, self.dx)
        alpha = np.zeros(self.shape)
        alpha[:self.plate_cells] = 1.0
        self.p = Particles.create(np.array([self.centre]), np.array([self.radius]), self.rho_p,
                                  fixed=np.array([self.fixed]))
        crit = MeltingCriterion("any_cell_liquidus", 0.5, 1e9, 1e9)        # never melts
        self.powder = PowderInGrid(self.p, self.grid, crit, alpha)
        phi = self.powder.phi
        self.solid = np.zeros(self.shape, bool)
        self.solid[:self.plate_cells] = True
        self.alpha = np.where(self.solid, alpha, (1.0 - phi) if self.liquid else 0.0)
        rho1 = self.rho_f if self.liquid else 4000.0
        props = FlowProperties(rho1=rho1, rho2=RHO_GAS, mu2=MU_GAS,
                               mu1_of_T=lambda T: np.full_like(T, self.mu), melt_fraction_of_T=self._melt_fraction,
                               sigma=0.0, dsigma_dT=0.0, recoil_of_T=np.zeros_like, K_c=K_C, C_k=C_K,
                               gravity=STANDARD_GRAVITY)
        terms = FlowTerms(advection=True, surface_tension=False, marangoni=False, recoil=False,
                          darcy=self.plate_cells > 0, gravity=True, particle_penalization=True)
        self.solver = FlowSolver(props, terms, self.dx, pressure_tol=1e-10, viscous_tol=1e-10)
        self.state = FlowState.zeros(self.shape)
        self.T = np.full(self.shape, 300.0)
        self.hv = np.zeros(self.shape)
        self.solver.balance_pressure(self.state, self.alpha, self.T)
        law = ContactLaw(*CONTACT)
        # no walls, as in the melt stage: the solid plate holds the particle through the Darcy law
        self.motion = ParticleMotion(self.powder, law, np.zeros((0, 8)), 0.15, -np.inf, STANDARD_GRAVITY,
                                     build_tables(load_material("Ti6Al4V")))
        self.box = tuple(slice(0, n) for n in self.shape)
        self.time = 0.0

    def _melt_fraction(self, T: np.ndarray) -> np.ndarray:
        return np.where(self.solid, 0.0, 1.0) if T.shape == self.shape else np.ones_like(T)

    @property
    def velocity(self) -> np.ndarray:
        return self.powder.p.vel[0].copy()

    @property
    def force(self) -> np.ndarray:
        return self.motion.force[0].copy()

    def step(self, dt: float) -> None:
        m = self.motion
        _, target = m.prepare(self.T, self.box, 0)     # T_wake = −∞: the particle is always awake (unless fixed)
        pen = self.solver.penalization
        pen.target = target
        self.solver.keep_projected = True
        m.begin()
        f0, U0 = self.alpha.copy(), tuple(u.copy() for u in self.state.U)
        self.solver.step(self.state, self.alpha, self.T, dt, None, self.powder.phi)
        m.record(self.box, f0, self.T, self.powder.phi, U0, self.solver.projected, target, dt, self.solver.props,
                 self.plate_cells > 0)
        m.end(True)
        if not self.fixed:
            m.advance(dt, self.T, self.hv)
        self.time += dt
