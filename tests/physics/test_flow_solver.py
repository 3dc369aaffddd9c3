"""The melt-pool flow solver's pieces and hard cases (issue 3): the implicit full-stress viscous operator,
Darcy damping of a solid under Marangoni forcing, energy advection with the VOF fluxes, and a step far
beyond the explicit viscous limit at μ = 10^7.5 Pa s."""

import numpy as np
import pytest
from scipy.ndimage import binary_erosion

from slmflow.config import Flow
from slmflow.flow.energy_advection import energy_sweep, temperature_of
from slmflow.flow.projection import face_mean
from slmflow.flow.solver import FlowProperties, FlowSolver, FlowState, FlowTerms
from slmflow.flow.vof import VOFAdvection
from slmflow.flow.viscosity import VISCOUS_MAX_ITER, VISCOUS_TOL, ViscousSolve
from slmflow.materials import build_tables, load_material

TI = load_material("Ti6Al4V")
FLOW = Flow()          # the config defaults (K_c, C_k)
S = TI.spec


def _faces(shape):
    return [tuple(n + (a == d) for a, n in enumerate(shape)) for d in range(3)]


def _random_faces(rng, shape):
    out = []
    for a, s in enumerate(_faces(shape)):
        x = rng.standard_normal(s)
        sl = [slice(None)] * 3
        sl[a] = 0
        x[tuple(sl)] = 0
        sl[a] = -1
        x[tuple(sl)] = 0
        out.append(x)
    return tuple(out)


def test_viscous_operator_is_symmetric_positive_definite():
    """(y, A x) = (x, A y) and (x, A x) > 0 with μ spread over 12 decades cell by cell: the discrete
    −∇·(μ(∇u + ∇uᵀ)) is the gradient of the dissipation, which is what lets CG solve it."""
    rng = np.random.default_rng(1)
    shape = (12, 9, 7)
    mu = np.exp(rng.uniform(np.log(1e-5), np.log(1e7), shape))
    diag = tuple(rng.uniform(1e3, 1e4, s) / 1e-7 for s in _faces(shape))
    V = ViscousSolve(mu, diag, 1e-6)
    x, y = _random_faces(rng, shape), _random_faces(rng, shape)
    Ax, Ay = (tuple(np.empty(s) for s in _faces(shape)) for _ in range(2))
    V.apply(x, Ax)
    V.apply(y, Ay)
    yAx = sum(np.vdot(p, q) for p, q in zip(y, Ax))
    xAy = sum(np.vdot(p, q) for p, q in zip(x, Ay))
    print(f"symmetry: (y,Ax) = {yAx:.6e}, (x,Ay) = {xAy:.6e}")
    assert abs(yAx - xAy) <= 1e-12 * abs(yAx)
    assert sum(np.vdot(p, q) for p, q in zip(x, Ax)) > 0


def _pool_box(shape=(24, 20, 28), h=4e-6, mu_solid=10 ** 7.5):
    """Metal below mid-height with a molten hemisphere at the surface, gas above."""
    nz, ny, nx = shape
    z = (np.arange(nz) + 0.5) * h
    y = (np.arange(ny) + 0.5 - ny / 2) * h
    x = (np.arange(nx) + 0.5 - nx / 2) * h
    Z, Y, X = np.meshgrid(z, y, x, indexing="ij")
    top = nz // 2 * h
    f = (Z < top).astype(float)
    r = np.sqrt(X ** 2 + Y ** 2 + (Z - top) ** 2)
    T = np.where(r < 0.35 * nx * h, 2600.0 - 2000.0 * r / (nx * h), 1500.0)
    return f, T, h, mu_solid


def _props(mu_solid, **kw):
    mu = lambda T: np.where(T > S.liquidus_K, S.viscosity_liquidus_Pa_s, mu_solid)  # noqa: E731
    args = dict(rho1=4420.0, rho2=1.0, mu2=S.gas.viscosity_Pa_s, mu1_of_T=mu, melt_fraction_of_T=TI.melt_fraction,
                sigma=S.surface_tension_N_per_m, dsigma_dT=S.dsigma_dT_N_per_m_K,
                recoil_of_T=lambda T: TI.recoil_pressure(T, 101000.0), K_c=FLOW.darcy_Kc_kg_per_m3_s, C_k=FLOW.darcy_Ck)
    args.update(kw)
    return FlowProperties(**args)


def test_solid_like_viscosity_takes_steps_far_beyond_the_explicit_limit():
    """μs = 10^7.5 Pa s (the experimental value the paper could not afford): a step 5e8 times the
    explicit viscous limit ρΔx²/(6μ) stays bounded and the implicit solve converges."""
    f, T, h, mu_s = _pool_box()
    props = _props(mu_s)
    solver = FlowSolver(props, FlowTerms(surface_tension=False, recoil=False), h)
    st = FlowState.zeros(f.shape)
    dt = 2e-7
    explicit = 4420.0 * h ** 2 / (6 * mu_s)
    vol0 = f.sum()
    for _ in range(5):
        solver.step(st, f, T, dt)
    print(f"Δt / explicit limit = {dt / explicit:.1e}; viscous CG {solver.stats['viscous_iterations']} it, "
          f"pressure {solver.stats['pressure_iterations']} it; max |u| = {solver.umax:.3e} m/s")
    assert dt / explicit > 1e8
    assert all(np.isfinite(u).all() for u in st.U)
    assert solver.stats["viscous_iterations"] < VISCOUS_MAX_ITER
    assert 1e-3 < solver.umax < 1.0
    assert f.min() >= -1e-12 and f.max() <= 1 + 1e-12
    assert abs(f.sum() - vol0) <= 1e-10 * vol0
    # solid cells away from the melt (one cell in: the faces a solid cell shares with the melt move with it)
    solid = binary_erosion((T < S.solidus_K - 100) & (f > 0.999), iterations=1)
    w = np.maximum(np.abs(st.U[0][1:]), np.abs(st.U[0][:-1]))
    print(f"solid interior: max |w| = {w[solid].max():.2e} m/s")
    assert w[solid].max() <= 1e-8


def test_darcy_keeps_a_solid_still_beside_a_marangoni_driven_melt():
    """Half the plate molten with a steep surface temperature gradient (Marangoni flow of ~0.1 m/s), the
    other half solid (μ = μs = 1.41 Pa s, Darcy with the default K_c = 1e13, C_k = 1e-3): the solid ≥ 4
    cells from the mushy zone stays below 1e-8 m/s (issue 3 §3). The seepage scales as 1/K_c (1.6e-6 m/s
    at K_c = 1e10)."""
    nz, ny, nx, h = 16, 1, 48, 4e-6
    z = (np.arange(nz) + 0.5) * h
    x = (np.arange(nx) + 0.5) * h
    f = np.broadcast_to((z < 10 * h)[:, None, None], (nz, ny, nx)).astype(float)
    xs = 24 * h                                         # solidus isotherm
    T = np.broadcast_to(np.maximum(S.solidus_K + 2e7 * (xs - x), 1200.0), (nz, ny, nx)).copy()   # 80 K per cell
    props = _props(S.viscosity_solidus_Pa_s)
    props = FlowProperties(**{**props.__dict__, "mu1_of_T": TI.viscosity})
    solver = FlowSolver(props, FlowTerms(surface_tension=False, recoil=False, advection=False), h)
    st = FlowState.zeros(f.shape)
    for _ in range(40):
        solver.step(st, f, T, 2e-8)
    u = st.U[2]
    far = (x[None, None, :] >= xs + 4 * h) & (f > 0.5)
    liquid = (x[None, None, :] <= xs - 4 * h) & (f > 0.5)
    u_far = np.abs(0.5 * (u[..., 1:] + u[..., :-1]))[far].max()
    u_liq = np.abs(u[..., :-1])[liquid].max()
    print(f"melt |u| up to {u_liq:.3e} m/s; solid ≥ 4 cells past the solidus: |u| ≤ {u_far:.2e} m/s")
    assert u_liq > 1e-2
    assert u_far <= 1e-8


@pytest.fixture(scope="module")
def tables():
    return build_tables(TI, dT=0.5)


def _vortex_faces(shape, h, t, period=8.0):
    """Reversed single vortex (LeVeque) on a unit square slab, axes (x, y, one cell) → face velocities."""
    n = shape[0]
    xf = np.arange(n + 1) * h
    xc = (np.arange(n) + 0.5) * h
    c = np.cos(np.pi * t / period)
    u = -np.sin(np.pi * xf[:, None]) ** 2 * np.sin(2 * np.pi * xc[None, :]) * c
    v = np.sin(np.pi * xf[None, :]) ** 2 * np.sin(2 * np.pi * xc[:, None]) * c
    return u[:, :, None], v[:, :, None], np.zeros((n, n, 2))


@pytest.mark.parametrize("uniform", [True, False])
def test_energy_moves_with_the_vof_fluxes(tables, uniform):
    """A molten disc in gas carried by the reversed vortex: the energy in the box is conserved to
    round-off and, when the melt and gas share one temperature, it stays exactly isothermal."""
    n, h = 48, 1.0 / 48
    xc = (np.arange(n) + 0.5) * h
    X, Y = np.meshgrid(xc, xc, indexing="ij")
    r = np.sqrt((X - 0.5) ** 2 + (Y - 0.75) ** 2)
    f = np.clip((0.15 - r) / h + 0.5, 0, 1)[:, :, None].copy()
    T = np.full(f.shape, 2500.0) if uniform else (2000.0 + 800.0 * X + 300.0 * Y)[:, :, None].copy()
    tb = tables
    hv = np.empty_like(f)
    for idx in np.ndindex(f.shape):
        hv[idx] = f[idx] * np.interp(T[idx], tb.T0 + tb.dT * np.arange(tb.h1.size), tb.h1) + (1 - f[idx]) * tb.rho_c2 * (T[idx] - tb.T0)
    E0 = hv.sum()
    adv = VOFAdvection(f.shape, (h, h, 1.0))
    dt, t = 0.4 * h, 0.0
    Tcur, Tn = T.copy(), np.empty_like(T)

    def hook(axis, U, flux, c, r_):
        energy_sweep(hv, Tcur, T, c, U, flux, axis, r_, tb.h1, tb.rho_c2, tb.T0, tb.dT)
        temperature_of(hv, f, Tcur, tb.h1, tb.rho_c2, tb.T0, tb.dT, Tn)
        Tcur[:] = Tn
    for _ in range(20):
        adv.step(f, *_vortex_faces(f.shape, h, t + 0.5 * dt), dt, after_sweep=hook)
        t += dt
    drift = abs(hv.sum() - E0) / E0
    spread = np.abs(Tcur - 2500.0).max() if uniform else float("nan")
    print(f"energy drift {drift:.1e}; isothermal spread {spread:.1e} K")
    assert drift <= 1e-12
    if uniform:
        assert spread <= 1e-8


def test_recoil_pushes_a_hot_patch_down_with_the_pressure_of_eq8():
    """A molten plate with a surface patch held at 3500 K (above boiling): after 0.1 µs the pressure jump
    across the surface at the patch centre matches p_recoil(3500 K) of Eq. 8 (1.27e5 Pa with L_v = 4.7e6
    J/kg, VALIDATION.md) within 5 %, and the surface there moves down. (The jump falls below p_r as the
    depression accelerates: −16 % at 0.5 µs on a patch of radius 5 cells.)"""
    nz, ny, nx, h = 20, 32, 32, 4e-6
    z = (np.arange(nz) + 0.5) * h
    y = (np.arange(ny) + 0.5 - ny / 2) * h
    x = (np.arange(nx) + 0.5 - nx / 2) * h
    Z, Y, X = np.meshgrid(z, y, x, indexing="ij")
    top = 10 * h
    f = (Z < top).astype(float)
    patch = X ** 2 + Y ** 2 < (10 * h) ** 2
    T = np.where(patch, 3500.0, 2200.0)
    props = _props(S.viscosity_solidus_Pa_s, mu1_of_T=lambda T: np.full_like(T, S.viscosity_liquidus_Pa_s))
    solver = FlowSolver(props, FlowTerms(marangoni=False), h)
    st = FlowState.zeros(f.shape)
    t = 0.0
    while t < 0.1e-6 * (1 - 1e-9):
        dt = min(0.5 * solver.stable_dt(st), 0.1e-6 - t)
        solver.step(st, f, T, dt)
        t += dt
    j, i = ny // 2, nx // 2
    dp = st.p[9, j, i] - st.p[10, j, i]                     # the top metal cell against the gas above it
    pr = float(TI.recoil_pressure(3500.0, 101000.0))
    w_surface = st.U[0][10, j, i]
    print(f"recoil: Δp across the patch {dp:.4g} Pa vs p_recoil(3500 K) {pr:.4g} Pa ({dp / pr - 1:+.3f}); "
          f"surface velocity {w_surface:.3f} m/s")
    assert pr == pytest.approx(1.27e5, rel=0.01)
    assert dp == pytest.approx(pr, rel=0.05)
    assert w_surface < 0


def test_dissipation_is_the_work_of_the_viscous_operator():
    """Σ Φ V = u·(−∇·τ(u)) V for a random field with μ over 12 decades: the heat the dissipation adds is
    exactly the kinetic energy the discrete viscous term removes."""
    from slmflow.flow.energy_advection import dissipation
    rng = np.random.default_rng(3)
    shape, h = (7, 6, 5), 1e-6
    mu = np.exp(rng.uniform(-10, 17, shape))
    U = _random_faces(rng, shape)
    V = ViscousSolve(mu, tuple(np.ones(s) for s in _faces(shape)), h)
    AU = tuple(np.empty(s) for s in _faces(shape))
    V.apply(U, AU)
    work = sum(np.vdot(u, au) - np.vdot(u, u) for u, au in zip(U, AU)) * h ** 3   # minus the unit diagonal
    phi = dissipation(U, mu, h).sum() * h ** 3
    print(f"dissipation {phi:.6e} W vs viscous work {work:.6e} W")
    assert phi == pytest.approx(work, rel=1e-12)


def test_viscous_heat_never_exceeds_the_kinetic_energy_a_step_removes():
    """A gas vortex (1 m/s) sweeps past wisps of solid-like metal: cells of α1 = 1e-4 at μs = 10^7.5 Pa s,
    i.e. μ ≈ 3·10³ Pa s in a cell that is almost all gas, as the VOF leaves above a plate. With no force
    acting, the step's heat is the work of its viscous solve, so it cannot exceed the kinetic energy
    the step removes: ½Σρ_f|uⁿ|² − ½Σρ_f|uⁿ⁺¹|² = ΦΔt + ½Σρ_f|u* − uⁿ|² + ½Σρ_f|uⁿ⁺¹ − u*|² (implicit Euler, then
    a projection orthogonal in the ρ_f norm). Evaluated on uⁿ⁺¹, Φ put the projection's strain of the
    wisps into them: 2.5·10⁴ times that kinetic energy here (0.92 of it now), and 2·10⁴ K within a few
    steps of a 5 µm track."""
    from slmflow.flow.projection import face_density
    from slmflow.flow.solver import Energy
    from slmflow.thermal import enthalpy_of
    shape, h, dt = (16, 16, 4), 5e-6, 1e-7
    nz, ny, nx = shape
    f = np.zeros(shape)
    f[4::3, 3::4, :] = 1e-4                       # the wisps, in the vortex's shear
    T = np.full(shape, 1000.0)                    # below the solidus: μ1 = μs
    props = _props(10 ** 7.5)
    # a divergence-free vortex in the (z, y) plane from a stream function that vanishes on the walls
    zn, yn = np.arange(nz + 1) / nz, np.arange(ny + 1) / ny
    psi = (1.0 * h * nz / np.pi) * np.sin(np.pi * zn)[:, None] * np.sin(np.pi * yn)[None, :]
    st = FlowState.zeros(shape)
    st.U[0][:] = ((psi[:, 1:] - psi[:, :-1]) / h)[:, :, None]
    st.U[1][:] = (-(psi[1:, :] - psi[:-1, :]) / h)[:, :, None]
    rho_f = face_density(f, props.rho1, props.rho2)
    kinetic = lambda U: 0.5 * sum((r * u ** 2).sum() for r, u in zip(rho_f, U)) * h ** 3  # noqa: E731
    K0 = kinetic(st.U)
    tb = build_tables(TI)
    hv = np.zeros(shape)
    enthalpy_of(T, f, tb.h1, tb.rho_c2, tb.T0, tb.dT, hv)
    solver = FlowSolver(props, FlowTerms(advection=False, surface_tension=False, marangoni=False, recoil=False,
                                         darcy=False, gravity=False), h)
    solver.step(st, f, T, dt, Energy(hv, tb.h1, tb.rho_c2, tb.T0, tb.dT))
    lost, heat = K0 - kinetic(st.U), solver.stats["dissipated_J"]
    print(f"kinetic energy {K0:.3e} J, lost in the step {lost:.3e} J, viscous heat {heat:.3e} J")
    assert 0.0 < heat <= lost


def test_viscous_preconditioner_inverts_each_components_own_lines():
    """ViscousSolve.precondition is the exact inverse of the operator's tridiagonal part along each face
    component's own axis (the diagonal and the τ_aa couplings −2μ_cell/Δx²), wall faces 0: on every line of
    a box with μ spread over 10^-5 … 10^7.5 Pa s, T z = r to round-off (the backward error, as the lines'
    condition reaches 1e12 here and a forward comparison would measure that instead)."""
    from slmflow.flow.projection import FRAMES
    shape, h = (7, 6, 5), 1e-6
    rng = np.random.default_rng(3)
    mu = 10.0 ** rng.uniform(-5, 7.5, shape)
    V = ViscousSolve(mu, tuple(1e10 * (1 + rng.random(s)) for s in _faces(shape)), h)
    R = tuple(rng.standard_normal(s) for s in _faces(shape))
    Z = tuple(np.empty(s) for s in _faces(shape))
    V.precondition(R, Z)
    for a in range(3):
        mf, dg = mu.transpose(FRAMES[a]), V.full_diag[a].transpose(FRAMES[a])
        rf, zf = R[a].transpose(FRAMES[a]), Z[a].transpose(FRAMES[a])
        n = shape[a]
        for j in range(rf.shape[1]):
            for k in range(rf.shape[2]):
                T = np.diag(dg[1:n, j, k])
                for i in range(1, n - 1):                  # faces i and i + 1 share cell i
                    T[i - 1, i] = T[i, i - 1] = -2.0 * mf[i, j, k] / h ** 2
                z = zf[1:n, j, k]
                assert np.abs(T @ z - rf[1:n, j, k]).max() <= 1e-13 * (np.abs(T) @ np.abs(z)).max()
                assert zf[0, j, k] == 0.0 and zf[n, j, k] == 0.0


def test_viscous_solve_reaches_the_velocity_on_a_stiff_system_with_wisps():
    """The viscous solve's stopping test (relative residual in the preconditioner's norm, VISCOUS_TOL) still
    returns the velocity to within 1e-8 of its scale where μ spans 10^-5 … 10^7.5 Pa s and the gas holds wisps of
    solid-like metal (α1 = 1e-4: μ ≈ 3·10³ Pa s with the gas's mass), the system on which the plain 2-norm of
    the residual sits in the stiff rows: a manufactured velocity, Δt = 1e-7 s, started from rest."""
    from slmflow.flow.projection import zero_walls
    f, T, h, mu_s = _pool_box()
    rng = np.random.default_rng(5)
    wisps = (f == 0) & (rng.random(f.shape) < 0.05)
    f[wisps], T[wisps] = 1e-4, 1500.0
    mu = f * _props(mu_s).mu1_of_T(T) + (1 - f) * S.gas.viscosity_Pa_s
    rho_f = face_mean(4420.0 * f + (1 - f))
    V = ViscousSolve(mu, tuple(r / 1e-7 for r in rho_f), h)
    exact = _random_faces(rng, f.shape)
    for a, x in enumerate(exact):
        zero_walls(x, a)
    rhs = tuple(np.empty_like(x) for x in exact)
    V.apply(exact, rhs)
    U = tuple(np.zeros_like(x) for x in exact)
    rel = V.solve(rhs, U)
    err = max(float(np.abs(u - x).max()) for u, x in zip(U, exact)) / max(float(np.abs(x).max()) for x in exact)
    print(f"{V.iterations} CG iterations to {rel:.1e}; velocity error {err:.1e} of max |u|")
    assert rel <= VISCOUS_TOL and V.iterations < VISCOUS_MAX_ITER
    assert err <= 1e-8
