"""Conservative momentum advection with the VOF's mass fluxes (flow/momentum_advection.py, issue 3 §1): the
control-volume masses stay the face means of the cells' new densities, the momentum Σ ρ_f u changes only
through the walls, a uniform velocity stays uniform across a 4420 : 1 interface, and a heavy droplet
flying through still light gas keeps its speed (the gas's momentum is not handed to the metal)."""

import numpy as np

from slmflow.flow.momentum_advection import momentum_sweep
from slmflow.flow.multigrid import PressureSolver
from slmflow.flow.plic import volume_fraction_of
from slmflow.flow.projection import correct, divergence, face_mean, zero_walls
from slmflow.flow.solver import FlowProperties, FlowSolver, FlowState, FlowTerms
from slmflow.flow.vof import VOFAdvection

RHO1, RHO2 = 4420.0, 1.0
#: A viscosity [Pa s] small enough to leave a flow inviscid over a few steps (0 divides by zero in the
#: harmonic edge means).
INVISCID = 1e-12


def _droplet(N, R, centre):
    x = np.arange(N) + 0.5
    phi = lambda X, Y, Z: R - np.sqrt((X - centre[0]) ** 2 + (Y - centre[1]) ** 2 + (Z - centre[2]) ** 2)  # noqa: E731
    return volume_fraction_of(phi, 8, x, x, x, 1.0, 1.0, 1.0)


def _divergence_free(N, rng, scale=0.3):
    """A random velocity field that vanishes near the walls, projected to zero divergence."""
    shape = (N, N, N)
    U = [rng.normal(size=tuple(n + (a == d) for a, n in enumerate(shape))) * scale for d in range(3)]
    for a, x in enumerate(U):
        idx = np.indices(x.shape).astype(float)
        for b in range(3):
            pos = idx[b] + (0.0 if b == a else 0.5)
            x *= np.exp(-((pos - N / 2) / (N / 10)) ** 2)
        zero_walls(x, a)
    div, p = np.empty(shape), np.zeros(shape)
    divergence(*U, 1.0, div)
    ones = tuple(np.ones_like(x) for x in U)
    PressureSolver(ones, 1.0).solve(div, p, tol=1e-13)
    correct(*U, p, *ones, 1.0, 1.0)
    return tuple(U)


def test_masses_stay_consistent_and_momentum_is_conserved():
    N = 24
    f = _droplet(N, 6.0, (12.3, 11.8, 12.1))
    U = _divergence_free(N, np.random.default_rng(3))
    adv_U = tuple(x.copy() for x in U)
    mass = list(face_mean(f * RHO1 + (1 - f) * RHO2))
    interior = [tuple(slice(1, -1) if b == a else slice(None) for b in range(3)) for a in range(3)]
    p0 = [float((m[s] * u[s]).sum()) for m, u, s in zip(mass, U, interior)]
    vof = VOFAdvection(f.shape, (1.0, 1.0, 1.0))
    dt = 0.4 / max(float(np.abs(x).max()) for x in U)
    for _ in range(3):
        vof.step(f, *adv_U, dt, after_sweep=lambda d, Ua, flux, c, r: momentum_sweep(U, adv_U, mass, d, flux, c, r, RHO1, RHO2))
    ref = face_mean(f * RHO1 + (1 - f) * RHO2)
    consistency = max(float(np.abs(m[s] - q[s]).max()) for m, q, s in zip(mass, ref, interior)) / RHO1
    p1 = [float((m[s] * u[s]).sum()) for m, u, s in zip(mass, U, interior)]
    scale = sum(float((m[s] * np.abs(u[s])).sum()) for m, u, s in zip(mass, U, interior))
    drift = max(abs(a - b) for a, b in zip(p0, p1)) / scale
    print(f"control-volume mass vs face mean of the new densities: {consistency:.1e} of ρ1; momentum drift {drift:.1e}")
    assert consistency <= 1e-13
    assert drift <= 1e-10      # the dilation terms cancel to the projected divergence (1e-13 here)


def test_uniform_velocity_stays_uniform_across_the_interface():
    N = 16
    f = _droplet(N, 4.0, (8.2, 7.9, 8.1))
    shape = f.shape
    U = [np.zeros(tuple(n + (a == d) for a, n in enumerate(shape))) for d in range(3)]
    U[2][:, :, 1:-1] = 0.7                            # uniform along z between the z walls ...
    U[2][:, :, :3] = 0.0                              # ... except near them, where it stops: then the
    U[2][:, :, -3:] = 0.0                             # interior faces see a uniform field
    adv_U = tuple(x.copy() for x in U)
    mass = list(face_mean(f * RHO1 + (1 - f) * RHO2))
    vof = VOFAdvection(shape, (1.0, 1.0, 1.0))
    # a sweep along x and y (no velocity there) and along z: the droplet rides along the uniform column
    vof.step(f, *adv_U, 0.3, after_sweep=lambda d, Ua, flux, c, r: momentum_sweep(U, adv_U, mass, d, flux, c, r, RHO1, RHO2))
    core = U[2][:, :, 5:-5]
    print(f"uniform 0.7 m/s through a 4420 : 1 droplet: spread {np.ptp(core):.1e}")
    assert np.ptp(core) <= 1e-13


def test_heavy_droplet_keeps_its_speed_through_still_gas():
    """An inviscid Ti-6Al-4V droplet (no surface tension) set moving at 1 m/s in still gas (ρ 4420 : 1):
    after it has flown 2 cells its momentum has changed by less than 1e-3 (measured −6e-5; the advective
    form it replaces lost 1.7e-2, the metal faces taking up the still gas's velocity)."""
    N, R, V = 32, 5.0, 1.0
    h = 1e-6
    f = _droplet(N, R, (16.2, 15.7, 10.1))
    props = FlowProperties(rho1=RHO1, rho2=RHO2, mu2=INVISCID, mu1_of_T=lambda T: np.full_like(T, INVISCID),
                           melt_fraction_of_T=lambda T: np.ones_like(T), sigma=0.0, dsigma_dT=0.0,
                           recoil_of_T=lambda T: np.zeros_like(T), K_c=1.0, C_k=1.0)
    solver = FlowSolver(props, FlowTerms(advection=True, surface_tension=False, marangoni=False, recoil=False,
                                         darcy=False, gravity=False), h)
    st = FlowState.zeros(f.shape)
    st.U[2][:] = V * face_mean(f)[2]                   # the droplet moves along z, the gas is still
    T = np.full(f.shape, 3000.0)
    solver.step(st, f, T, 1e-12)                      # project the initial field
    m0 = float((face_mean(f * RHO1)[2] * st.U[2]).sum())
    t = 0.0
    while t < 2 * h / V:
        dt = 0.4 * solver.stable_dt(st)
        solver.step(st, f, T, dt)
        t += dt
    m1 = float((face_mean(f * RHO1)[2] * st.U[2]).sum())
    print(f"droplet momentum after 2 cells of flight: {m1 / m0 - 1:+.2e}")
    assert abs(m1 / m0 - 1) <= 1e-3
