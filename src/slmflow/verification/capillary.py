"""Capillary verification cases (VALIDATION.md), run by the melt-pool FlowSolver: the static
Ti-6Al-4V droplet and the l = 2 oscillating droplet (surface tension the only force), and the thin-layer
Marangoni return flow (surface tension and Marangoni stress); each run by driver.march.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..flow.curvature import curvature
from ..flow.plic import volume_fraction_of
from ..flow.projection import face_mean
from ..flow.solver import FlowProperties, FlowSolver, FlowState, FlowTerms
from ..materials import load_material
from .driver import land_even, march

#: Fraction of the solver's stable step used.
STEP_SAFETY = 0.5
#: Pressure solve tolerance (relative residual).
PRESSURE_TOL = 1e-10
#: The droplet's centre sits this far (in cells) from the box centre, off the grid's symmetry planes.
CENTRE_OFFSET_CELLS = (0.13, -0.21, 0.07)
#: Sub-cells per axis for the initial volume fractions of the static droplet.
STATIC_SUBCELLS = 16
#: The droplets sit this far above the liquidus [K] (fully molten, isothermal: no Marangoni).
SUPERHEAT_K = 500.0


def capillary_solver(material: str, dx: float, curvature_of=curvature, pressure_tol: float = PRESSURE_TOL,
                      viscosity_Pa_s: float | None = None, marangoni: bool = False):
    """A FlowSolver with momentum advection and surface tension (and Marangoni stress when asked) for a
    fully molten metal of constant viscosity (default: the material's at the liquidus)."""
    mat = load_material(material).spec
    mu1 = mat.viscosity_liquidus_Pa_s if viscosity_Pa_s is None else viscosity_Pa_s
    props = FlowProperties(rho1=mat.density_kg_per_m3[0].poly[0], rho2=mat.gas.density_kg_per_m3,
                           mu2=mat.gas.viscosity_Pa_s, mu1_of_T=lambda T: np.full_like(T, mu1),
                           melt_fraction_of_T=lambda T: np.ones_like(T), sigma=mat.surface_tension_N_per_m,
                           dsigma_dT=mat.dsigma_dT_N_per_m_K if marangoni else 0.0,
                           recoil_of_T=lambda T: np.zeros_like(T), K_c=1.0, C_k=1.0)
    terms = FlowTerms(advection=True, surface_tension=True, marangoni=marangoni, recoil=False, darcy=False,
                      gravity=False)
    return FlowSolver(props, terms, dx, pressure_tol=pressure_tol, curvature_of=curvature_of), mat


def droplet_velocity(f: np.ndarray, U) -> float:
    """|mean velocity of the metal| [m/s]: each face component weighted by the face's metal fraction."""
    fa = face_mean(f)
    return float(np.sqrt(sum(((fa[a] * U[a]).sum() / fa[a].sum()) ** 2 for a in range(3))))


def static_droplet(D_um: float = 40.0, dx_um: float = 4.0, t_end_us: float = 20.0, box_diameters: float = 2.4,
                   material: str = "Ti6Al4V", exact_curvature: bool = False) -> dict:
    """A droplet of diameter D at rest in the gas (ρ 4420 : 1 for Ti-6Al-4V), centred off the grid's
    symmetry, started from the pressure that balances its surface tension (FlowSolver.balance_pressure)
    and run for t_end. Returns the Laplace pressure (mean p inside r < R − 2Δx minus outside r > R + 2Δx)
    against 2σ/R, the largest velocity seen (the spurious currents), the largest mean velocity of the metal
    (the droplet's drift: the momentum a net capillary force would give it), the largest divergence a projection
    left, the volume error and the cost.
    exact_curvature puts κ = 2/R in every cut cell instead of the height-function estimate (isolates the
    force balance from the curvature error)."""
    dx, R = dx_um * 1e-6, 0.5 * D_um * 1e-6

    def exact(f, h_, kappa):
        small = curvature(f, h_, kappa)
        kappa[~np.isnan(kappa)] = 2.0 / R
        return small
    solver, mat = capillary_solver(material, dx, exact if exact_curvature else curvature)
    sigma = solver.props.sigma
    N = int(round(box_diameters * D_um / dx_um))
    x = (np.arange(N) + 0.5) * dx
    c = tuple((0.5 * N + o) * dx for o in CENTRE_OFFSET_CELLS)
    r_of = lambda X, Y, Z: np.sqrt((X - c[0]) ** 2 + (Y - c[1]) ** 2 + (Z - c[2]) ** 2)  # noqa: E731
    f = volume_fraction_of(lambda X, Y, Z: R - r_of(X, Y, Z), STATIC_SUBCELLS, x, x, x, dx, dx, dx)
    vol0 = f.sum()
    T = np.full(f.shape, mat.liquidus_K + SUPERHEAT_K)
    st = FlowState.zeros(f.shape)
    solver.balance_pressure(st, f, T)
    t_end = t_end_us * 1e-6
    seen = {"iters": 0, "max_div": 0.0, "drift": 0.0, "history": []}

    def advance(t, dt):
        solver.step(st, f, T, dt)
        seen["iters"] += solver.stats["pressure_iterations"]
        seen["max_div"] = max(seen["max_div"], solver.stats["max_divergence_per_s"])
        seen["history"].append(solver.umax)
        seen["drift"] = max(seen["drift"], droplet_velocity(f, st.U))
    t0 = time.perf_counter()
    _, steps = march(t_end, lambda t: land_even(t, t_end, STEP_SAFETY * solver.stable_dt(st)), advance)
    wall = time.perf_counter() - t0
    iters, max_div, drift, history = seen["iters"], seen["max_div"], seen["drift"], seen["history"]
    X, Y, Z = np.meshgrid(x, x, x, indexing="ij")
    r = r_of(X, Y, Z)
    dp = float(st.p[r < R - 2 * dx].mean() - st.p[r > R + 2 * dx].mean())
    return {"laplace_Pa": dp, "laplace_exact_Pa": 2 * sigma / R, "laplace_rel_error": dp / (2 * sigma / R) - 1,
            "max_velocity_m_per_s": max(history), "max_drift_m_per_s": drift, "volume_rel_error": float(abs(f.sum() - vol0) / vol0),
            "max_divergence_per_s": max_div, "steps": steps, "dt_s": t_end / steps,
            "pressure_iterations_per_step": iters / steps, "wall_s": wall, "cells": f.size,
            "laplace_number": sigma * solver.props.rho1 * 2 * R / mat.viscosity_liquidus_Pa_s ** 2,
            "velocity_history": history}


#: Sub-cells per axis for the initial volume fractions of the oscillating droplet, and its pressure
#: tolerance (the melt stage's default).
OSCILLATION_SUBCELLS = 8
OSCILLATION_PRESSURE_TOL = 1e-8


def oscillating_droplet(D_um: float = 40.0, dx_um: float = 2.5, amplitude: float = 0.05, periods: float = 1.5,
                        box_diameters: float = 1.6, material: str = "Ti6Al4V") -> dict:
    """A Ti-6Al-4V droplet (in the light gas, ρ 4420 : 1) released from the l = 2 shape r = R(1 + ε P2(cos θ))
    and run by the melt-pool FlowSolver (surface tension only, no gravity): the period of the oscillation of
    its z-extent, from the first two maxima of the deviation of ⟨z²⟩ − ⟨x²⟩, against Rayleigh/Lamb,
    ω² = l(l − 1)(l + 2) σ/(ρ R³) = 8σ/(ρR³) for a drop in a void."""
    dx, R = dx_um * 1e-6, 0.5 * D_um * 1e-6
    solver, mat = capillary_solver(material, dx, pressure_tol=OSCILLATION_PRESSURE_TOL)
    rho1, sigma = solver.props.rho1, solver.props.sigma
    N = int(round(box_diameters * D_um / dx_um))
    x = (np.arange(N) + 0.5) * dx
    c = tuple((0.5 * N + o) * dx for o in CENTRE_OFFSET_CELLS)

    def phi(X, Y, Z):
        r = np.maximum(np.sqrt((X - c[0]) ** 2 + (Y - c[1]) ** 2 + (Z - c[2]) ** 2), 1e-3 * dx)  # cos θ at r → 0
        mu = (Z - c[2]) / r
        return R * (1 + amplitude * 0.5 * (3 * mu ** 2 - 1)) - r
    f = volume_fraction_of(phi, OSCILLATION_SUBCELLS, x, x, x, dx, dx, dx)
    st = FlowState.zeros(f.shape)
    T = np.full(f.shape, mat.liquidus_K + SUPERHEAT_K)     # molten, isothermal: no Marangoni
    solver.balance_pressure(st, f, T)
    omega = math.sqrt(8 * sigma / (rho1 * R ** 3))
    period = 2 * math.pi / omega
    X, Y, Z = np.meshgrid(x, x, x, indexing="ij")
    vol0 = f.sum()

    def shape_moment(f):
        m = f.sum()
        cz, cx = (f * Z).sum() / m, (f * X).sum() / m
        return float((f * ((Z - cz) ** 2 - (X - cx) ** 2)).sum() / m)
    ts, ms = [0.0], [shape_moment(f)]

    def observe(t):
        ts.append(t)
        ms.append(shape_moment(f))
    t0 = time.perf_counter()
    march(periods * period, lambda t: STEP_SAFETY * solver.stable_dt(st), lambda t, dt: solver.step(st, f, T, dt),
          observe)
    ts, ms = np.array(ts), np.array(ms)
    # the moment starts at a maximum (prolate); the next maximum is one period later
    late = ts > 0.5 * period
    i = int(np.argmax(np.where(late, ms, -np.inf)))
    k = max(1, min(i, ts.size - 2))                           # parabola through the peak and its neighbours
    a, b, _ = np.polyfit(ts[k - 1:k + 2], ms[k - 1:k + 2], 2)
    t_peak = -b / (2 * a)
    return {"period_s": t_peak, "period_exact_s": period, "period_rel_error": t_peak / period - 1,
            "volume_rel_error": float(abs(f.sum() - vol0) / vol0), "steps": ts.size - 1,
            "wall_s": time.perf_counter() - t0, "cells": f.size, "max_velocity_m_per_s": solver.umax}


#: The thin Marangoni layer: cells across the liquid depth, box length and gas height in depths, and the
#: fraction of its steady state's settling time (the slower of viscous diffusion across the layer and the
#: capillary levelling of the surface over the box) that it runs.
LAYER_CELLS = 10
LAYER_LENGTH_DEPTHS = 6
LAYER_GAS_DEPTHS = 1
LAYER_SETTLING_TIMES = 6


def marangoni_layer(depth_um: float = 20.0, grad_T_K_per_m: float = 2e4, viscosity_Pa_s: float = 0.05,
                    material: str = "Ti6Al4V") -> dict:
    """A liquid layer of depth d on a no-slip floor under gas, in a closed box (a one-cell-thick slab: 2-D),
    driven by a uniform temperature gradient along x through dσ/dT; the surface lies on a cell face. In
    steady state the middle of the box is the lubrication solution (analytic.marangoni_lubrication): the
    surface flows toward the cold end and the liquid returns below, driven by the pressure gradient
    3τ/(2d) that a slight tilt of the surface sets up. A viscous liquid (μ = 0.05 Pa s by default; Re ~ 1e-3)
    keeps the settling time within reach. Returns the profile at mid-box against the solution."""
    from ..analytic import marangoni_lubrication
    d, dx = depth_um * 1e-6, depth_um * 1e-6 / LAYER_CELLS
    nz, nx = LAYER_CELLS * (1 + LAYER_GAS_DEPTHS), LAYER_CELLS * LAYER_LENGTH_DEPTHS
    solver, mat = capillary_solver(material, dx, viscosity_Pa_s=viscosity_Pa_s, marangoni=True)
    rho1, sigma, dsdT = solver.props.rho1, solver.props.sigma, solver.props.dsigma_dT
    f = np.zeros((nz, 1, nx))                               # (z, y, x) as in the melt stage
    f[:LAYER_CELLS] = 1.0
    x = (np.arange(nx) + 0.5) * dx
    T = np.broadcast_to(mat.liquidus_K + SUPERHEAT_K + grad_T_K_per_m * (x - x.mean()), f.shape).copy()
    tau = dsdT * grad_T_K_per_m
    L = nx * dx
    t_visc = rho1 * d * d / viscosity_Pa_s
    t_level = 3 * viscosity_Pa_s * (L / math.pi) ** 4 / (sigma * d ** 3)   # slowest capillary levelling mode
    t_end = LAYER_SETTLING_TIMES * max(t_visc, t_level)
    st = FlowState.zeros(f.shape)
    solver.balance_pressure(st, f, T)
    vol0 = f.sum()
    t0 = time.perf_counter()
    _, steps = march(t_end, lambda t: STEP_SAFETY * solver.stable_dt(st), lambda t, dt: solver.step(st, f, T, dt))
    u = st.U[2][:LAYER_CELLS, 0, nx // 2]                   # x-velocity on the mid-box faces, metal rows
    z = (np.arange(LAYER_CELLS) + 0.5) * dx
    exact = marangoni_lubrication(z, depth=d, stress=tau, viscosity=viscosity_Pa_s)
    scale = abs(tau) * d / (4 * viscosity_Pa_s)
    return {"z_m": z, "u_m_per_s": u, "u_exact_m_per_s": exact, "surface_speed_exact_m_per_s": scale,
            "profile_error": float(np.abs(u - exact).max() / scale), "t_end_s": t_end, "steps": steps,
            "volume_rel_error": float(abs(f.sum() - vol0) / vol0), "wall_s": time.perf_counter() - t0,
            "surface_tilt_cells": float(np.ptp(f.sum(axis=0)[0]))}
