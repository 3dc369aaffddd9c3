"""Capillary verification cases (VALIDATION.md, issue 3 §3): the static Ti-6Al-4V droplet. A minimal
two-phase projection loop built from the flow pieces — VOF advection, height-function curvature,
balanced-force CSF with the 2ρ/(ρ1 + ρ2) weighting of Eq. 8, explicit viscosity, MGPCG pressure — with
no momentum advection (right for a droplet at rest, wrong once spurious currents grow: they reach
~0.1 cell per step by 20 µs). It is a verification driver, not the melt-pool solver.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..materials import load_material
from .curvature import curvature
from .multigrid import PressureSolver
from .plic import volume_fraction_of
from .projection import correct, divergence, face_density, face_mean, viscous_component
from .surface_tension import capillary_dt, csf_face_forces
from .vof import VOFAdvection

#: Fraction of the capillary and viscous time-step limits used.
STEP_SAFETY = 0.5
#: Pressure solve tolerance (relative residual).
PRESSURE_TOL = 1e-10
#: The droplet's centre sits this far (in cells) from the box centre, off the grid's symmetry planes.
CENTRE_OFFSET_CELLS = (0.13, -0.21, 0.07)
#: Explicit diffusion in 3-D is stable for Δt ≤ Δx² / (2 · 3 · ν).
EXPLICIT_DIFFUSION_DENOMINATOR = 6.0


def static_droplet(D_um: float = 40.0, dx_um: float = 4.0, t_end_us: float = 20.0, box_diameters: float = 2.4,
                   material: str = "Ti6Al4V", rho2: float | None = None, density_weighting: bool = True,
                   exact_curvature: bool = False) -> dict:
    """A droplet of diameter D at rest in gas, centred off the grid's symmetry, run for t_end. Returns
    the Laplace pressure (mean p inside r < R − 2Δx minus outside r > R + 2Δx) against 2σ/R, the largest
    velocity seen, the volume error and the cost. exact_curvature puts κ = 2/R in every cut cell instead
    of the height-function estimate (isolates the force balance from the curvature error)."""
    mat = load_material(material).spec
    rho1, sigma = mat.density_kg_per_m3[0].poly[0], mat.surface_tension_N_per_m
    rho2 = mat.gas.density_kg_per_m3 if rho2 is None else rho2
    mu1, mu2 = mat.viscosity_liquidus_Pa_s, mat.gas.viscosity_Pa_s
    h, R = dx_um * 1e-6, 0.5 * D_um * 1e-6
    N = int(round(box_diameters * D_um / dx_um))
    x = (np.arange(N) + 0.5) * h
    c = tuple((0.5 * N + o) * h for o in CENTRE_OFFSET_CELLS)
    r_of = lambda X, Y, Z: np.sqrt((X - c[0]) ** 2 + (Y - c[1]) ** 2 + (Z - c[2]) ** 2)  # noqa: E731
    f = volume_fraction_of(lambda X, Y, Z: R - r_of(X, Y, Z), 16, x, x, x, h, h, h)
    vol0 = f.sum()
    shape = f.shape
    u, v, w = (np.zeros(tuple(n + (a == d) for a, n in enumerate(shape))) for d in range(3))
    F = [np.zeros_like(a) for a in (u, v, w)]
    visc = [np.zeros_like(a) for a in (u, v, w)]
    kappa, div, p = np.empty(shape), np.empty(shape), np.zeros(shape)
    adv = VOFAdvection(shape, (h, h, h))
    dt_cap = capillary_dt(rho1, rho2, sigma, h)
    t, t_end, steps, umax, iters = 0.0, t_end_us * 1e-6, 0, 0.0, 0
    history = []
    t0 = time.perf_counter()
    while t < t_end * (1 - 1e-12):
        rho_f = face_density(f, rho1, rho2)
        mu = f * mu1 + (1 - f) * mu2
        mu_f = face_mean(mu)
        nu_max = max(float((2.0 * m / r).max()) for m, r in zip(mu_f, rho_f))   # ≥ their larger μ / ρ_f
        dt = STEP_SAFETY * min(dt_cap, h * h / (EXPLICIT_DIFFUSION_DENOMINATOR * nu_max))
        dt = (t_end - t) / math.ceil((t_end - t) / dt - 1e-9)
        curvature(f, h, kappa)
        if exact_curvature:
            kappa[~np.isnan(kappa)] = 2.0 / R
        csf_face_forces(f, kappa, sigma, h, *F)
        beta = tuple(1.0 / r for r in rho_f)
        for a, (U, Fa, Va, ra, ba) in enumerate(zip((u, v, w), F, visc, rho_f, beta)):
            viscous_component(U, mu, a, h, Va)
            weight = 2.0 * ra / (rho1 + rho2) if density_weighting else 1.0   # Eq. 8: 2ρ/(ρ1 + ρ2)
            U += dt * (Va + weight * Fa) * ba
        divergence(u, v, w, h, div)
        solver = PressureSolver(beta, h)
        solver.solve(div / dt, p, tol=PRESSURE_TOL)
        iters += solver.iterations
        correct(u, v, w, p, *beta, dt, h)
        adv.step(f, u, v, w, dt)
        t += dt
        steps += 1
        history.append(max(float(np.abs(a).max()) for a in (u, v, w)))
        umax = max(umax, history[-1])
    wall = time.perf_counter() - t0
    X, Y, Z = np.meshgrid(x, x, x, indexing="ij")
    r = r_of(X, Y, Z)
    dp = float(p[r < R - 2 * h].mean() - p[r > R + 2 * h].mean())
    divergence(u, v, w, h, div)
    return {"laplace_Pa": dp, "laplace_exact_Pa": 2 * sigma / R, "laplace_rel_error": dp / (2 * sigma / R) - 1,
            "max_velocity_m_per_s": umax, "volume_rel_error": float(abs(f.sum() - vol0) / vol0),
            "max_divergence_per_s": float(np.abs(div).max()), "steps": steps, "dt_s": t_end / steps,
            "pressure_iterations_per_step": iters / steps, "wall_s": wall, "cells": f.size,
            "laplace_number": sigma * rho1 * 2 * R / mu1 ** 2, "velocity_history": history}


#: Sub-cells per axis for the initial volume fractions of the oscillating droplet.
OSCILLATION_SUBCELLS = 8
#: The oscillating droplet sits this far above the liquidus [K] (fully molten; T plays no other role).
OSCILLATION_SUPERHEAT_K = 500.0


def oscillating_droplet(D_um: float = 40.0, dx_um: float = 2.5, amplitude: float = 0.05, periods: float = 1.5,
                        box_diameters: float = 1.6, material: str = "Ti6Al4V") -> dict:
    """A Ti-6Al-4V droplet (in the light gas, ρ 4420 : 1) released from the l = 2 shape r = R(1 + ε P2(cos θ))
    and run by the melt-pool FlowSolver (surface tension only, no gravity): the period of the oscillation of
    its z-extent, from the first two maxima of the deviation of ⟨z²⟩ − ⟨x²⟩, against Rayleigh/Lamb,
    ω² = l(l − 1)(l + 2) σ/(ρ R³) = 8σ/(ρR³) for a drop in a void."""
    from .solver import FlowProperties, FlowSolver, FlowState, FlowTerms
    mat = load_material(material).spec
    rho1, sigma = mat.density_kg_per_m3[0].poly[0], mat.surface_tension_N_per_m
    h, R = dx_um * 1e-6, 0.5 * D_um * 1e-6
    N = int(round(box_diameters * D_um / dx_um))
    x = (np.arange(N) + 0.5) * h
    c = tuple((0.5 * N + o) * h for o in CENTRE_OFFSET_CELLS)

    def phi(X, Y, Z):
        r = np.maximum(np.sqrt((X - c[0]) ** 2 + (Y - c[1]) ** 2 + (Z - c[2]) ** 2), 1e-3 * h)  # cos θ at r → 0
        mu = (Z - c[2]) / r
        return R * (1 + amplitude * 0.5 * (3 * mu ** 2 - 1)) - r
    f = volume_fraction_of(phi, OSCILLATION_SUBCELLS, x, x, x, h, h, h)
    props = FlowProperties(rho1=rho1, rho2=mat.gas.density_kg_per_m3, mu2=mat.gas.viscosity_Pa_s,
                           mu1_of_T=lambda T: np.full_like(T, mat.viscosity_liquidus_Pa_s),
                           melt_fraction_of_T=lambda T: np.ones_like(T), sigma=sigma, dsigma_dT=0.0,
                           recoil_of_T=lambda T: np.zeros_like(T), K_c=1.0, C_k=1.0)
    solver = FlowSolver(props, FlowTerms(advection=True, surface_tension=True, marangoni=False, recoil=False,
                                         darcy=False, gravity=False), h)
    st = FlowState.zeros(f.shape)
    T = np.full(f.shape, mat.liquidus_K + OSCILLATION_SUPERHEAT_K)     # molten, isothermal: no Marangoni
    omega = math.sqrt(8 * sigma / (rho1 * R ** 3))
    period = 2 * math.pi / omega
    X, Y, Z = np.meshgrid(x, x, x, indexing="ij")
    vol0 = f.sum()

    def shape_moment(f):
        m = f.sum()
        cz, cx = (f * Z).sum() / m, (f * X).sum() / m
        return float((f * ((Z - cz) ** 2 - (X - cx) ** 2)).sum() / m)
    t, ts, ms = 0.0, [0.0], [shape_moment(f)]
    t0 = time.perf_counter()
    while t < periods * period:
        dt = STEP_SAFETY * solver.stable_dt(st)
        solver.step(st, f, T, dt)
        t += dt
        ts.append(t)
        ms.append(shape_moment(f))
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
