"""The melt stage's flow: the FlowSolver run on the active region of the whole domain.

Holds the velocities (zero outside the active region) and the pressure of the whole grid and, each step,
copies the active box (active_region.py) out, runs one flow step on it with walls on its six sides,
and copies α1, the enthalpy, T and the velocities back. The pressure is kept extended outside the box by
its nearest box cell: the box grows and moves with the pool, and a cell that joins it must start at its
neighbours' pressure (the incremental projection takes the step's ∇pⁿ from it; a zero there, beside a gas
at −10⁴ Pa of the box's zero mean, drives the gas at 10² m/s). A step whose own velocity breaks the advection
CFL (its size was chosen from uⁿ) is redone from the copies in 2, 4, … sub-steps. The model knows nothing
of files.

Arrays are (z, y, x) as everywhere in the melt stage: flow axis 0 is z (gravity along −axis 0), so
U[0] = w (nz+1, ny, nx), U[1] = v (nz, ny+1, nx), U[2] = u (nz, ny, nx+1).
"""

from __future__ import annotations

import math

import numpy as np

from ..config import Scene
from ..errors import NumericalError
from ..materials import Material, PropertyTables
from .active_region import active_box, face_slices
from .energy_advection import temperature_of
from .lid import absorb_at_lid
from .projection import zero_walls
from .solver import Energy, FlowProperties, FlowSolver, FlowState, FlowTerms
from .vapour import vaporize_hot_metal

#: α1 may leave [0, 1] by this much (round-off of the split VOF) before a step counts as failed.
ALPHA_BOUND_TOL = 1e-8
#: A flow step whose own result breaks the advection CFL is redone in 2, 4, … up to 2^this sub-steps.
MAX_HALVINGS = 6


def flow_properties(scene: Scene, material: Material) -> FlowProperties:
    s, fl, p0 = material.spec, scene.flow, scene.environment.pressure_Pa
    return FlowProperties(
        rho1=float(material.density(s.liquidus_K)), rho2=s.gas.density_kg_per_m3, mu2=s.gas.viscosity_Pa_s,
        mu1_of_T=material.viscosity, melt_fraction_of_T=material.melt_fraction,
        sigma=s.surface_tension_N_per_m, dsigma_dT=s.dsigma_dT_N_per_m_K,
        recoil_of_T=lambda T: material.recoil_pressure(T, p0, from_boiling=fl.recoil_onset == "boiling"),
        K_c=fl.darcy_Kc_kg_per_m3_s, C_k=fl.darcy_Ck, gravity=fl.gravity_m_per_s2)


class MeltFlow:
    """Flow on the active region of a (z, y, x) grid of cell size dx."""

    def __init__(self, scene: Scene, material: Material, tables: PropertyTables, shape: tuple[int, int, int], dx: float):
        ph, fl = scene.physics, scene.flow
        self.terms = FlowTerms(advection=True, surface_tension=ph.surface_tension, marangoni=ph.marangoni,
                               recoil=ph.recoil, darcy=ph.darcy, gravity=fl.gravity_m_per_s2 > 0,
                               particle_penalization=ph.powder, wetting_particles=ph.powder and ph.particle_motion)
        self.solver = FlowSolver(flow_properties(scene, material), self.terms, dx,
                                 pressure_tol=fl.pressure_tol, viscous_tol=fl.viscous_tol)
        self.tables = tables
        self.state = FlowState.zeros(shape)
        self.T_threshold = material.spec.solidus_K - fl.active_margin_K
        self.absorbing_lid = fl.lid == "absorbing"
        self.vaporize_above_K = fl.vaporize_above_K
        self.band = fl.active_band_cells
        self.box: tuple[slice, slice, slice] | None = None
        self.flow_steps = 0
        self.substeps = 1               # sub-steps the last flow step needed
        self.active_cells = 0           # Σ over flow steps of the active region's cells (the saving)
        self.pressure_iterations = 0    # Σ of the pressure solves' iterations, retried sub-steps included (the cost)
        self.viscous_iterations = 0     # the same for the implicit viscous solves (CG iterations)

    @property
    def term_names(self) -> list[str]:
        """The flow terms that are built (viscosity always; the rest as FlowTerms says)."""
        return ["viscosity", *(k for k, on in self.terms.__dict__.items() if on)]

    def find_box(self, alpha: np.ndarray, T: np.ndarray):
        self.box = active_box(alpha, T, self.T_threshold, self.band)
        return self.box

    def limits(self) -> dict[str, float]:
        """The flow terms' stable steps [s]; none while no box is active."""
        if self.box is None:
            return {}
        return self.solver.limits(self.state)

    def remove_escaped_metal(self, alpha: np.ndarray, T: np.ndarray, hv: np.ndarray,
                             cell_volume: float) -> tuple[float, float, float]:
        """After a step: metal in the top layer leaves through an absorbing lid (lid.py), metal above
        flow.vaporize_above_K as vapour (vapour.py; the whole grid is searched: a fragment the flow left outside
        the current box still sits in the beam).
        α1 and the enthalpy hv are updated in place. Returns the volumes [m³] that left through the lid and as vapour, and
        the enthalpy [J] that left with them."""
        V_lid = V_vapour = E = 0.0
        rho_c2, T0 = self.tables.rho_c2, self.tables.T0
        if self.absorbing_lid:
            V_lid, E_lid = absorb_at_lid(alpha, T, hv, rho_c2, T0, cell_volume)
            E += E_lid
        if self.vaporize_above_K is not None:
            V_vapour, E_vapour = vaporize_hot_metal(alpha, T, hv, rho_c2, T0, self.vaporize_above_K, cell_volume)
            E += E_vapour
        return V_lid, V_vapour, E

    def step(self, alpha: np.ndarray, T: np.ndarray, hv: np.ndarray, dt: float, phi: np.ndarray | None = None,
             motion=None, target=None) -> float:
        """One flow step on the current box (find_box first); α1, the enthalpy hv and T updated in place. Returns the
        viscous dissipation [J] added to hv. phi: the powder particles' volume fraction (physics.powder):
        obstacles to the flow (coupling/penalization.py), metal to the energy (T = T(h, min(1, α1 + φ_p))).
        motion: the moving particles (coupling/motion.py), which record the fluid force of each sub-step;
        target: their rigid velocity on the box's cells (the penalization's target), None while all rest."""
        box = self.box
        pen = self.solver.penalization
        if pen is not None:
            pen.target = target
        self.solver.keep_projected = motion is not None
        if box is None:
            for x in self.state.U:
                x[:] = 0.0
            self.state.p[:] = 0.0
            if motion is not None:
                motion.end(False)
            return 0.0
        U0 = []
        for a, x in enumerate(self.state.U):
            ub = x[face_slices(box, a)].copy()
            zero_walls(ub, a)                 # the box's sides are walls
            U0.append(ub)
        tb = self.tables
        sweeps0 = self.solver.sweeps
        phib = None if phi is None else phi[box].copy()
        for attempt in range(MAX_HALVINGS + 1):
            # the step size came from uⁿ; when the velocity it produces would break the advection CFL, the
            # step is redone from its start as 2, 4, … equal sub-steps (the gas next to a moving melt can
            # speed up tenfold in one step)
            n_sub = 2 ** attempt
            f, Tb, hb = alpha[box].copy(), T[box].copy(), hv[box].copy()
            st = FlowState(tuple(u.copy() for u in U0), self.state.p[box].copy())
            self.solver.sweeps = sweeps0
            dissipated, ok, bad = 0.0, True, 0
            T_old = np.empty_like(Tb)
            if motion is not None:
                motion.begin()
            for _ in range(n_sub):
                if motion is not None:
                    f0, T0, U0 = f.copy(), Tb.copy(), tuple(u.copy() for u in st.U)
                self.solver.step(st, f, Tb, dt / n_sub, Energy(hb, tb.h1, tb.rho_c2, tb.T0, tb.dT), phib)
                if motion is not None:
                    motion.record(box, f0, T0, phib, U0, self.solver.projected, target, dt / n_sub,
                                  self.solver.props, self.terms.darcy)
                dissipated += self.solver.stats["dissipated_J"]
                self.pressure_iterations += self.solver.stats["pressure_iterations"]
                self.viscous_iterations += self.solver.stats["viscous_iterations"]
                T_old[:] = Tb
                metal = f if phib is None else np.minimum(f + phib, 1.0)
                bad = temperature_of(hb, metal, T_old, tb.h1, tb.rho_c2, tb.T0, tb.dT, Tb)   # Tb ← T(h, α')
                if bad or not math.isfinite(self.solver.umax) or \
                        dt / n_sub > self.solver.limits(st).get("advection", math.inf):
                    ok = False
                    break
            if ok:
                break
        self.substeps = n_sub
        if motion is not None:
            motion.end(ok)
        umax = self.solver.umax
        if not ok or f.min() < -ALPHA_BOUND_TOL or f.max() > 1 + ALPHA_BOUND_TOL:
            raise NumericalError(
                f"flow step failed (dt = {dt:.3e} s in {n_sub} sub-steps): max |u| = {umax:.3e} m/s, α1 in "
                f"[{f.min():.3e}, {f.max():.3e}], {bad} cells off the property table")
        alpha[box] = f
        hv[box] = hb
        T[box] = Tb
        for a, x in enumerate(self.state.U):
            x[:] = 0.0
            x[face_slices(box, a)] = st.U[a]
        self.state.p[:] = np.pad(st.p, [(s.start, n - s.stop) for s, n in zip(box, alpha.shape)], mode="edge")
        self.flow_steps += 1
        self.active_cells += f.size
        return dissipated
