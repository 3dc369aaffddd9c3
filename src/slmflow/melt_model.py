"""The melting-stage model: state, active terms and the step, in the order of the paper's solution
procedure (§2.3), for what this version builds (bare plate, conduction or conduction + flow, no powder).

The model knows nothing of files; stages/melt.py drives it and writes checkpoints.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .config import UM, Scene
from .errors import NumericalError
from .grid import Grid, metal_fraction_plate
from .laser import LaserSource
from .materials import Material, PropertyTables, build_tables, load_material
from .surface_losses import SurfaceLosses
from .flow.melt_flow import MeltFlow
from .thermal import Conduction


@dataclass
class Tally:
    """Energy book [J] since the start of the run."""

    absorbed: float = 0.0
    lost: dict[str, float] = field(default_factory=dict)
    boundary: float = 0.0
    dissipated: float = 0.0
    ejected: float = 0.0            # enthalpy of the metal that left: through an absorbing lid, or as vapour
    ejected_volume: float = 0.0     # its volume [m³]
    vaporized_volume: float = 0.0   # the part of it that left as vapour [m³]

    @property
    def lost_total(self) -> float:
        return sum(self.lost.values())


class MeltModel:
    """Thermal model of one scene on a grid.

    ``step(dt)`` advances in this order (paper §2.3; steps marked — are not built in this version):

    1. — DEM step and particle melting (Eq. 1, 5; physics.powder)
    2. laser source S1 at tⁿ from Tⁿ (Eq. 12–13) into the enthalpy
    3. surface losses at Tⁿ: convection, radiation, evaporation (Eq. 11), each only when switched on
    4. conduction with latent heat, explicit, hⁿ → hⁿ⁺¹, Tⁿ⁺¹ = T(hⁿ⁺¹) (Eq. 11)
    5. Dirichlet cells (verification cases only) reset; the heat they took is booked as boundary heat
    6. flow on the active region (physics.flow; flow/melt_flow.py, order in flow/solver.py): Navier–Stokes
       with the active surface terms, VOF advection of α1 and advection of the enthalpy and the momentum
       with the same fluxes (Eq. 6, 8, 10, 11); with flow.lid = absorbing, metal in the top layer of cells
       leaves the domain (flow/lid.py), and metal above flow.vaporize_above_K leaves as vapour
       (flow/vapour.py); the interface-dependent terms (losses) follow the new α1. No flow step
       runs while nothing is molten.

    The stable time step is the minimum over the active terms' own limits, times numerics.cfl, and at most
    numerics.dt_max_us.
    """

    def __init__(self, scene: Scene, *, material: Material | None = None, tables: PropertyTables | None = None,
                 grid: Grid | None = None, T: np.ndarray | None = None, alpha: np.ndarray | None = None,
                 h: np.ndarray | None = None, fixed: np.ndarray | None = None, rate: float | None = None):
        self.scene = scene
        self.material = material or load_material(scene.material)
        self.tables = tables or build_tables(self.material, dT=_table_step(self.material))
        nz, ny, nx = scene.domain.shape
        self.grid = grid or Grid(nz, ny, nx, scene.cell_m)
        self.bed_top = scene.domain.substrate_um * UM
        self.alpha = metal_fraction_plate(self.grid, self.bed_top) if alpha is None else alpha
        self.eps_p = np.ones_like(self.alpha)  # paper's ε_p: particle void fraction, 1 = no particle
        self.T = np.full(self.grid.shape, scene.environment.initial_K) if T is None else T.copy()
        self.conduction = Conduction(self.tables, self.grid.dx, self.alpha)
        self.h = self.conduction.enthalpy(self.T) if h is None else h.copy()
        self.conduction.prepare(self.T, rate)
        self.laser = LaserSource(scene, self.grid, self.material, self.bed_top)
        self.losses = SurfaceLosses(scene, self.material, self.tables, self.alpha, self.grid.dx)
        self.fixed = None if fixed is None else np.flatnonzero(fixed.ravel())
        self.tally = Tally(lost={n: 0.0 for n in self.losses.names})
        self.flow = MeltFlow(scene, self.material, self.tables, self.grid.shape, self.grid.dx) if scene.physics.flow else None
        self.time = 0.0
        self.steps = 0
        self.last_power = 0.0

    # ------------------------------------------------------------------------------------------
    @property
    def active_terms(self) -> list[str]:
        return ["laser", *self.losses.names, "conduction", *(self.flow.term_names if self.flow is not None else [])]

    def limits(self) -> dict[str, float]:
        """Each active term's stable time step [s], before the cfl factor (the flow's only while it runs)."""
        out = {"conduction": self.conduction.max_dt()}
        if self.flow is not None:
            self.flow.find_box(self.alpha, self.T)
            out.update(self.flow.limits())
        return out

    def stable_dt(self) -> float:
        """min over the active terms' limits × cfl [s], capped by numerics.dt_max_us."""
        dt = self.scene.numerics.cfl * min(self.limits().values())
        cap = self.scene.numerics.dt_max_us
        return dt if cap is None else min(dt, cap * 1e-6)

    def stored_energy(self) -> float:
        """Σ h·V [J] (enthalpy relative to the property tables' T_min)."""
        return float(self.h.sum()) * self.grid.cell_volume

    def step(self, dt: float) -> None:
        """Advance by dt (see the class docstring for the order)."""
        h, T = self.h, self.T
        if self.fixed is not None:
            h_fixed = h.ravel()[self.fixed].copy()
            T_fixed = T.ravel()[self.fixed].copy()
        P = self.laser.deposit(self.time, dt, self.alpha, T, h)
        self.last_power = P
        self.tally.absorbed += P * dt
        for name, Pl in self.losses.apply(T, h, dt).items():
            self.tally.lost[name] += Pl * dt
        bad = self.conduction.step(h, T, dt)
        if self.fixed is not None:
            hf = h.ravel()
            self.tally.boundary += float(np.sum(hf[self.fixed] - h_fixed)) * self.grid.cell_volume
            hf[self.fixed] = h_fixed
            T.ravel()[self.fixed] = T_fixed
            self.conduction.prepare(T, self.conduction.rate)
        if bad:
            raise NumericalError(
                f"step {self.steps + 1} (t = {(self.time + dt) * 1e6:.4f} µs): temperature field T left the "
                f"material table [{self.tables.T0:g}, {self.tables.T_max:g}] K or became non-finite in {bad} cells "
                f"(dt = {dt:.3e} s, stable limit {self.stable_dt():.3e} s)")
        if self.flow is not None:
            if self.flow.box is None or self.steps == 0:
                self.flow.find_box(self.alpha, self.T)
            if self.flow.box is not None:
                self.tally.dissipated += self.flow.step(self.alpha, self.T, h, dt)
                V_lid, V_vapour, E = self.flow.remove_escaped_metal(self.alpha, self.T, h, self.grid.cell_volume)
                self.tally.ejected_volume += V_lid + V_vapour
                self.tally.vaporized_volume += V_vapour
                self.tally.ejected += E
                self.conduction.prepare(self.T)
                self.losses.update(self.alpha)
        self.time += dt
        self.steps += 1


def _table_step(mat: Material) -> float:
    """Temperature spacing of the property tables: 0.5 K, or finer so the mushy range spans ≥ 40 samples."""
    s = mat.spec
    return min(0.5, (s.liquidus_K - s.solidus_K) / 40.0)
