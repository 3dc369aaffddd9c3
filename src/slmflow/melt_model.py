"""The melting-stage model: the state, the operators built from the scene, and the step, in the order of
the paper's solution procedure (§2.3).

The model knows nothing of files; stages/melt.py drives it (through simulation.py) and writes checkpoints.
"""

from __future__ import annotations

import math

import numpy as np

from .config import UM, PowderSettings, Scene
from .coupling.resolved import MeltingCriterion, PowderInGrid
from .dem.engine import Particles
from .flow.melt_flow import MeltFlow
from .grid import Grid, metal_fraction_plate
from .laser import LaserSource
from .materials import Material, PropertyTables, build_tables, load_material
from .coupling.motion import ParticleMotion
from .dem.bed import contact_law
from .operators import (ConductionOperator, EscapedMetalOperator, FlowOperator, LaserOperator, MeltState, Operator,
                        ParticleMotionOperator, PowderMeltingOperator, SurfaceLossOperator, Tally)
from .surface_losses import SurfaceLosses
from .thermal import Conduction

__all__ = ["MeltModel", "Tally", "table_step"]


class MeltModel:
    """Melting of one scene on a grid: a MeltState and the ordered list of operators that advance it.

    ``step(dt)`` applies the operators in this order; [§2.3 (n)] is the paper's solution step it carries out
    (steps marked — are not built in this version); an operator whose term is off is not in the list:

    1. ``particles`` (physics.powder): powder particles that meet the melting criterion at Tⁿ become melt,
       their solid fraction φ_p turned into α1 at unchanged α' and enthalpy [§2.3 (2), (3)]
       (coupling/resolved.py)
    2. ``laser``: source S1 at tⁿ from Tⁿ (Eq. 12–13) into the enthalpy [§2.3 (4)]
    3. ``surface_losses``: convection, radiation, evaporation at Tⁿ (Eq. 11), the ones switched on [§2.3 (4)]
    4. ``conduction``: conduction with latent heat, explicit, hⁿ → hⁿ⁺¹, Tⁿ⁺¹ = T(hⁿ⁺¹) (Eq. 11) [§2.3 (4)]
    5. ``flow`` (physics.flow): Navier–Stokes on the active region with the active surface terms, VOF
       advection of α1 and advection of the enthalpy and the momentum with the same fluxes (Eq. 6, 8, 10,
       11; flow/melt_flow.py, order in flow/solver.py) [§2.3 (5), (6), (8b); one projection, no PISO
       loop (9)]; no flow step runs while nothing is molten. With moving particles
       (physics.particle_motion) the awake ones' rigid velocity is the penalization's target (the IB
       velocity correction, implicit in the projection: coupling/penalization.py) [§2.3 (8)], and the
       step records the fluid force of Eq. 5 on each particle (coupling/fluid_force.py) [§2.3 (7)]
    6. ``escaped_metal`` (flow.lid = absorbing or flow.vaporize_above_K): metal in the top layer of cells
       leaves the domain (flow/lid.py), metal above the vapour limit leaves as vapour (flow/vapour.py)
    7. ``particle_motion`` (physics.particle_motion): the DEM moves the awake particles over the step under
       that force, contacts and gravity, sub-cycled at its own Δt (Eq. 1–4); moved particles are
       re-voxelised with their heat, particles that left the grid are ejected (coupling/motion.py)
       [§2.3 (7), (9), (10)]

    then every operator syncs what it derives from the state (α' = α1 + φ_p, then the conductivities and
    interface cells follow a moved α', the flow's active box the new melt). The energy equation, the laser
    and the losses see α'; the flow sees α1. Verification cases may insert operators
    (``insert_after``), e.g. Dirichlet cells after conduction (verification/fixed_cells.py).

    The stable time step is the minimum over the operators' own limits, times numerics.cfl, and at most
    numerics.dt_max_us.
    """

    def __init__(self, scene: Scene, *, material: Material | None = None, tables: PropertyTables | None = None,
                 grid: Grid | None = None, T: np.ndarray | None = None, alpha: np.ndarray | None = None,
                 enthalpy: np.ndarray | None = None, rate: float | None = None, particles: Particles | None = None,
                 bed_top: float | None = None):
        self.scene = scene
        self.material = material or load_material(scene.material)
        self.tables = tables or build_tables(self.material, dT=table_step(self.material))
        nz, ny, nx = scene.domain.shape
        self.grid = grid or Grid(nz, ny, nx, scene.cell_m)
        # the surface the pool is measured from (and the laser's "top of the bed"): the plate's top, or for a
        # later layer of the build cycle the top of the part below (cycle.part_top)
        self.bed_top = scene.domain.substrate_um * UM if bed_top is None else bed_top
        alpha = metal_fraction_plate(self.grid, scene.domain.substrate_um * UM) if alpha is None else alpha.copy()
        T = np.full(self.grid.shape, scene.environment.initial_K) if T is None else T.copy()
        self.powder = self._powder(particles, alpha)
        if self.powder is None:
            phi, metal = np.zeros_like(alpha), alpha
        else:
            phi = self.powder.phi
            metal = np.minimum(alpha + phi, 1.0)
        self.conduction = Conduction(self.tables, self.grid.dx, metal)
        h = self.conduction.enthalpy(T) if enthalpy is None else enthalpy.copy()
        self.conduction.prepare(T, rate)
        self.state = MeltState(enthalpy=h, T=T, alpha=alpha, particle_fraction=phi, metal=metal,
                               cell_volume=self.grid.cell_volume)
        self.laser = LaserSource(scene, self.grid, self.material, self.bed_top)
        self.losses = SurfaceLosses(scene, self.material, self.tables, metal, self.grid.dx)
        self.state.tally = Tally(lost={n: 0.0 for n in self.losses.names})
        self.flow = MeltFlow(scene, self.material, self.tables, self.grid.shape, self.grid.dx) if scene.physics.flow else None
        self.operators: list[Operator] = self._build_operators()
        self._sync()

    def _powder(self, particles: Particles | None, alpha: np.ndarray) -> PowderInGrid | None:
        """The bed on the grid (physics.powder), its particles in the grid's coordinates."""
        if not self.scene.physics.powder:
            return None
        if particles is None:
            raise ValueError("physics.powder = true: the melt model needs the bed's particles")
        s = self.material.spec
        m = (self.scene.powder or PowderSettings()).melting
        crit = MeltingCriterion(m.criterion, m.solidus_volume_fraction, s.solidus_K, s.liquidus_K)
        return PowderInGrid(particles, self.grid, crit, alpha)

    def _build_operators(self) -> list[Operator]:
        ops: list[Operator] = [] if self.powder is None else [PowderMeltingOperator(self.powder)]
        ops.append(LaserOperator(self.laser))
        if self.losses.names:
            ops.append(SurfaceLossOperator(self.losses))
        ops.append(ConductionOperator(self.conduction))
        self.motion = self._motion()
        if self.flow is not None:
            ops.append(FlowOperator(self.flow, powder=self.powder is not None, motion=self.motion))
            if self.flow.absorbing_lid or self.flow.vaporize_above_K is not None:
                ops.append(EscapedMetalOperator(self.flow))
        if self.motion is not None:
            ops.append(ParticleMotionOperator(self.motion, self.tables))
        return ops

    def _motion(self) -> ParticleMotion | None:
        """The moving powder (physics.particle_motion, with powder and flow): the DEM of the bed's contact
        law between the particles, with no walls: solid metal (the plate, the part) holds a particle by the
        Darcy law through the penalization (its drag stiffness, coupling/fluid_force.py), and molten metal
        lets it in, which a plane at the plate's top would not."""
        ph = self.scene.physics
        if not (ph.particle_motion and self.powder is not None and self.flow is not None):
            return None
        settings = self.scene.powder or PowderSettings()
        law = contact_law(settings, self.material)
        planes = np.zeros((0, 8))
        return ParticleMotion(self.powder, law, planes, settings.contact.time_step_fraction,
                              self.flow.T_threshold, self.scene.flow.gravity_m_per_s2, self.tables)

    def insert_after(self, name: str, op: Operator) -> None:
        """Put `op` right after the operator called `name` (verification cases: Dirichlet cells)."""
        i = [o.name for o in self.operators].index(name)
        self.operators.insert(i + 1, op)

    # --- the state, by name -------------------------------------------------------------------
    T = property(lambda self: self.state.T)
    enthalpy = property(lambda self: self.state.enthalpy)
    alpha = property(lambda self: self.state.alpha)
    particle_fraction = property(lambda self: self.state.particle_fraction)
    metal = property(lambda self: self.state.metal)
    tally = property(lambda self: self.state.tally)

    @property
    def time(self) -> float:
        return self.state.time

    @time.setter
    def time(self, t: float) -> None:
        self.state.time = t

    @property
    def steps(self) -> int:
        return self.state.steps

    @property
    def last_power(self) -> float:
        return self.state.last_power

    # ------------------------------------------------------------------------------------------
    @property
    def active_terms(self) -> list[str]:
        return [t for op in self.operators for t in op.terms]

    def limits(self) -> dict[str, float]:
        """Each operator's stable time steps [s], before the cfl factor (the flow's only while it runs)."""
        out: dict[str, float] = {}
        for op in self.operators:
            out.update(op.limits())
        return out

    def stable_dt(self) -> float:
        """min over the operators' limits × cfl [s], capped by numerics.dt_max_us."""
        dt = self.scene.numerics.cfl * min(self.limits().values(), default=math.inf)
        cap = self.scene.numerics.dt_max_us
        return dt if cap is None else min(dt, cap * 1e-6)

    def metal_volume(self) -> float:
        """Σ (α1 + φ_p)·V [m³]: melt, bulk metal and powder (what the powder's melting conserves)."""
        return float(self.state.alpha.sum() + self.state.particle_fraction.sum()) * self.grid.cell_volume

    def stored_energy(self) -> float:
        """Σ h·V [J] (enthalpy relative to the property tables' T_min)."""
        return float(self.state.enthalpy.sum()) * self.grid.cell_volume

    def step(self, dt: float) -> None:
        """Advance by dt (see the class docstring for the order)."""
        s = self.state
        for op in self.operators:
            op.apply(s, dt)
        self._sync()
        s.time += dt
        s.steps += 1

    def state_changed(self) -> None:
        """Call after changing T, h or α1 by hand (a test's initial condition, a restored run): every operator
        recomputes what it derives from them."""
        self.state.metal_moved = True
        self._sync()

    def _sync(self) -> None:
        s = self.state
        for op in self.operators:
            op.sync(s)
        s.metal_moved = False


def table_step(mat: Material) -> float:
    """Temperature spacing of the property tables: 0.5 K, or finer so the mushy range spans ≥ 40 samples."""
    s = mat.spec
    return min(0.5, (s.liquidus_K - s.solidus_K) / 40.0)
