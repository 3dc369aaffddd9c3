"""Powder particles moved by the melt (issue 30 §2, §4): the fluid force of Eq. 5 against Archimedes and
Stokes, its reaction on the fluid, a moved particle's heat, a particle at rest on the plate, and what is
built when (coupling/fluid_force.py, coupling/motion.py, verification/particle_in_liquid.py)."""

import numpy as np
import pytest

from slmflow.config import validate_scene
from slmflow.constants import STANDARD_GRAVITY
from slmflow.coupling.fluid_force import exchange_density, particle_sums
from slmflow.coupling.motion import ParticleMotion
from slmflow.coupling.penalization import ParticlePenalization, penalization_coefficient
from slmflow.coupling.resolved import VOXEL_SUBSAMPLES, MeltingCriterion, PowderInGrid, voxelise
from slmflow.dem.contact import ContactLaw
from slmflow.dem.engine import Particles
from slmflow.flow.energy_advection import temperature_of
from slmflow.flow.projection import face_mean
from slmflow.flow.terms import FaceContext
from slmflow.grid import Grid
from slmflow.materials import build_tables, load_material
from slmflow.melt_model import MeltModel
from slmflow.verification.particle_in_liquid import CONTACT, ParticleInLiquid
from slmflow.verification.powder import lattice_bed, powder_track_scene

DX = 4e-6


def _haberman(lam):
    """Wall factor U/U_s of a sphere on the axis of a cylinder, λ = d/D_c (VALIDATION.md)."""
    return (1 - 2.105 * lam + 2.0865 * lam ** 3 - 1.7068 * lam ** 5 + 0.72603 * lam ** 6) / (1 - 0.75857 * lam ** 5)


def test_fluid_force_is_what_the_fluid_lost():
    """Newton's third law: the particles' share of the damping, summed over particles, equals the momentum per
    second the penalization takes from the fluid on the interior faces, Σ_f (D_f u_f − S_f) Δx³, to round-off
    (three overlapping particles, random velocities and targets)."""
    rng = np.random.default_rng(5)
    shape = (14, 15, 16)
    g = Grid(*shape, DX)
    pos = np.array([[6.1, 7.3, 6.8], [9.4, 7.9, 7.2], [7.7, 5.2, 8.9]]) * DX
    p = Particles.create(pos, np.array([2.6, 2.2, 3.1]) * DX, 4420.0)
    pw = PowderInGrid(p, g, MeltingCriterion("any_cell_liquidus", 0.5, 1e9, 1e9), np.zeros(shape))
    phi = pw.phi
    D = penalization_coefficient(phi, 1e13, 1e-3)
    U = tuple(rng.normal(size=tuple(n + (a == d) for a, n in enumerate(shape))) for d in range(3))
    V = tuple(rng.normal(size=shape) * (phi > 0) for _ in range(3))
    pen = ParticlePenalization(1e13, 1e-3)
    pen.target = V
    ctx = FaceContext(np.zeros(shape), np.full(shape, 300.0), None, DX, None, phi)
    Df, S = face_mean(D), pen.face_source(ctx)
    lost = []
    for a in range(3):
        inner = [slice(None)] * 3
        inner[a] = slice(1, -1)
        lost.append(float((Df[a] * U[a] - S[a])[tuple(inner)].sum()) * DX ** 3)
    e = exchange_density(D, U, V)
    n = p.n
    F, Tq, C, Cr = np.zeros((n, 3)), np.zeros((n, 3)), np.zeros(n), np.zeros(n)
    z = np.zeros(shape)
    particle_sums(pw.offsets, pw.cells, pw.fracs, np.arange(n), phi.reshape(-1), g.ny, g.nx, 0, 0, 0, *shape,
                  *e, z, z, z, z, np.ones(shape), D, z, p.pos, p.rad, DX, 1e-7, F, Tq, C, Cr)
    total = F.sum(axis=0)                                  # (x, y, z)
    for a, comp in ((0, 2), (1, 1), (2, 0)):
        assert total[comp] == pytest.approx(lost[a], rel=1e-12, abs=1e-12 * np.abs(lost).max())


def test_archimedes_on_a_fixed_sphere():
    """A fixed sphere (D = 9Δx) in liquid at rest under gravity feels ρ_f V g upward within 2 % (VALIDATION.md;
    measured 0.02 %), nothing sideways."""
    n, r = 24, 4.5 * DX
    c = ParticleInLiquid((n, n, n), DX, (n * DX / 2,) * 3, r, 4420.0, 4000.0, 0.05, fixed=True)
    for _ in range(6):
        c.step(1e-7)
    W = 4000.0 * 4 / 3 * np.pi * r ** 3 * STANDARD_GRAVITY
    F = c.force
    assert F[2] / W == pytest.approx(1.0, abs=0.02)
    assert np.abs(F[:2]).max() <= 1e-6 * W


@pytest.mark.slow
def test_stokes_settling_at_nine_cells():
    """A sphere (D = 9Δx, Ti-6Al-4V in a liquid of 4000 kg/m³ and 0.1 Pa s, Re ~ 1e-6) settles at the Stokes
    velocity times the wall factor of its closed 4d × 4d × 8d box: between Haberman's factors for the inscribed
    and the equal-area cylinder (0.505 and 0.556), so within 10 % of their mean (measured 0.509 U_s)."""
    D = 9
    nxy, nz = 4 * D, 8 * D
    r, mu = D / 2 * DX, 0.1
    c = ParticleInLiquid((nz, nxy, nxy), DX, (nxy * DX / 2, nxy * DX / 2, nz * DX / 2), r, 4420.0, 4000.0, mu)
    d = 2 * r
    Us = (4420.0 - 4000.0) * STANDARD_GRAVITY * d ** 2 / (18 * mu)
    tau = 4420.0 * d ** 2 / (18 * mu)
    for _ in range(160):
        c.step(tau / 5)
    lam = d / (nxy * DX)
    expected = 0.5 * (_haberman(lam) + _haberman(lam / 1.128))
    U = -c.velocity[2] / Us
    assert U == pytest.approx(expected, rel=0.10)
    assert np.abs(c.velocity[:2]).max() <= 1e-6 * Us


def test_translated_hot_particle_keeps_its_heat():
    """A hot particle (2000 K in 300 K gas) carried 9 cells along x in steps of 0.3Δx: the grid's enthalpy is
    unchanged to round-off, the particle's metal enthalpy within 1 %, and its field moved with it (the hottest
    -weighted centre within half a cell of the particle's)."""
    shape = (20, 20, 40)
    g = Grid(*shape, DX)
    tb = build_tables(load_material("Ti6Al4V"))
    p = Particles.create(np.array([[8.0 * DX, 10.0 * DX, 10.0 * DX]]), np.array([4.5 * DX]), 4420.0)
    pw = PowderInGrid(p, g, MeltingCriterion("any_cell_liquidus", 0.5, 1e9, 1e9), np.zeros(shape))
    motion = ParticleMotion(pw, ContactLaw(*CONTACT), np.zeros((0, 8)), 0.15, -np.inf,
                            STANDARD_GRAVITY, tb)
    metal = np.minimum(pw.phi, 1.0)
    T = np.where(pw.phi > 0, 2000.0, 300.0)
    from slmflow.thermal import Conduction
    hv = Conduction(tb, DX, metal).enthalpy(T)

    def heat():
        c, f = pw.cells, pw.fracs
        return float((f * np.interp(T.reshape(-1)[c], tb.T0 + tb.dT * np.arange(tb.h1.size), tb.h1)).sum())

    H0, Q0 = hv.sum(), heat()
    for _ in range(30):
        p.pos[0, 0] += 0.3 * DX
        assert motion._revoxelise(np.array([0]), T, hv)
        metal = np.minimum(pw.phi, 1.0)
        T_old = T.copy()
        temperature_of(hv, metal, T_old, tb.h1, tb.rho_c2, tb.T0, tb.dT, T)
    assert hv.sum() == pytest.approx(H0, rel=1e-12)
    assert heat() == pytest.approx(Q0, rel=0.01)
    w = pw.phi * (T - 300.0)
    x = (np.arange(shape[2]) + 0.5) * DX
    assert abs(float((w.sum(axis=(0, 1)) * x).sum() / w.sum()) - p.pos[0, 0]) <= 0.5 * DX
    # the re-voxelised sphere is the sphere where it now is
    off, cells, fr = voxelise(p.pos, p.rad, np.array([0]), DX, *shape, VOXEL_SUBSAMPLES)
    assert np.array_equal(np.sort(pw.cells), np.sort(cells))


def test_particle_resting_on_the_plate_in_still_gas_stays_at_rest():
    """A particle (D = 9Δx) on a solid plate in still gas, awake all along (no sleeping): |v| ≤ 1e-4 m/s over
    50 µs, the plate's metal at rest."""
    n, r = 20, 4.5 * DX
    plate = 5
    c = ParticleInLiquid((n, n, n), DX, (n * DX / 2, n * DX / 2, plate * DX + r), r, 4420.0, 4000.0, 0.005,
                         plate_cells=plate, liquid=False)
    worst = 0.0
    while c.time < 50e-6:
        c.step(1e-7 * 5)
        worst = max(worst, float(np.linalg.norm(c.velocity)))
    assert worst <= 1e-4
    assert max(float(np.abs(u[:plate]).max()) for u in c.state.U) <= 1e-6


def test_motion_is_built_only_where_the_scene_needs_it():
    """The particle_motion operator exists with powder, flow and physics.particle_motion, and not otherwise;
    cold particles far from the beam sleep (no DEM step, no re-voxelisation)."""
    bed = lattice_bed((160, 160), 80, 30)
    d = powder_track_scene(t_end_us=5.0)
    assert "particle_motion" not in [o.name for o in MeltModel(validate_scene(d), particles=bed).operators]
    d["physics"]["particle_motion"] = True
    m = MeltModel(validate_scene(d), particles=bed)
    assert [o.name for o in m.operators][-1] == "particle_motion"
    for _ in range(5):
        m.step(m.stable_dt())
    assert not m.motion.awake.any() and m.motion.dem_steps == 0
    d["physics"]["flow"] = False
    assert "particle_motion" not in [o.name for o in MeltModel(validate_scene(d), particles=bed).operators]


@pytest.mark.slow
def test_particle_striking_the_melt_at_two_metres_per_second():
    """Hard case: a 30 µm particle falling at 2 m/s onto a molten plate surface (5 µm cells, 25 µs): no NaN, α1
    bounded, metal volume (melt + powder + ejected) closed to 1e-10 and energy to 1 % (measured 2e-13 and
    1e-11), and the particle stopped at the melt (its momentum taken up by the fluid)."""
    from slmflow.config import UM
    d = powder_track_scene(power_W=20.0, t_end_us=25.0)
    d["physics"]["particle_motion"] = True
    sc = validate_scene(d)
    r = 15 * UM
    p = Particles.create(np.array([[80 * UM, 80 * UM, (80 + 15 + 10) * UM]]), np.array([r]), 4420.0,
                         vel=np.array([[0.0, 0.0, -2.0]]))
    T = np.full(sc.domain.shape, 300.0)
    T[12:16] = 2100.0                     # the plate's top 20 µm molten
    m = MeltModel(sc, particles=p, T=T)
    V0, E0 = m.metal_volume(), m.stored_energy()
    lo, hi = 0.0, 1.0
    while m.time < sc.t_end_s * (1 - 1e-12):
        m.step(min(m.stable_dt(), sc.t_end_s - m.time))
        lo, hi = min(lo, m.alpha.min()), max(hi, m.alpha.max())
    tl = m.tally
    assert np.isfinite(m.T).all() and lo >= -1e-8 and hi <= 1 + 1e-8
    V = m.metal_volume() + tl.ejected_volume + tl.powder_overlap_volume
    assert abs(V / V0 - 1) <= 1e-10
    change = m.stored_energy() - E0
    bal = change - tl.absorbed + tl.lost_total + tl.boundary - tl.dissipated + tl.ejected
    assert abs(bal) <= 1e-2 * abs(change)
    assert np.linalg.norm(m.powder.p.vel[0]) < 0.1 and m.motion.revoxelised > 0
