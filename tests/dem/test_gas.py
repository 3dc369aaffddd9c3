"""Unresolved CFD–DEM verification (VALIDATION.md "Gas–particle drag"): a settling sphere reaches the
Stokes / Schiller–Naumann terminal velocity; a fixed bed's pressure drop matches the Hill–Koch β the
solver uses and Ergun's correlation."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from slmflow.coupling.drag import C135_64, drag_coefficient, hill_koch_F0
from slmflow.coupling.unresolved import GasCoupling
from slmflow.dem.contact import ContactLaw
from slmflow.dem.engine import DEM, Particles
from slmflow.dem.walls import plane
from slmflow.materials import load_material

GAS = load_material("Ti6Al4V").spec.gas        # ρ = 1 kg/m³, μ = 1.5e-5 Pa s (paper Table 3)
RHO_P = 4420.0
G = 9.81


def test_hill_koch_coefficient_and_stokes_limit():
    assert C135_64 == 2.109375                      # not the integer-division 2
    assert hill_koch_F0(0.0) == 1.0
    d, u = 20e-6, 1e-4
    C = drag_coefficient(1.0, d, u, GAS.viscosity_Pa_s / GAS.density_kg_per_m3, GAS.density_kg_per_m3)
    assert C == pytest.approx(3 * math.pi * GAS.viscosity_Pa_s * d, rel=1e-3)   # Stokes at Re → 0
    # continuity of F0 at φ = 0.4 is not exact in the published fit; it is within 5 %
    assert hill_koch_F0(0.3999) == pytest.approx(hill_koch_F0(0.4), rel=0.05)


def test_settling_sphere_terminal_velocity():
    d = 10e-6
    cell = 500e-6                                   # 50 d: φ of the cell ≈ 4e-6, an isolated sphere
    box = np.array([3 * cell, 3 * cell, 4 * cell])
    gas = GasCoupling(GAS, (0, 0, 0), box, cell, couple_every=10)
    p = Particles.create([[1.5 * cell, 1.5 * cell, 3.5 * cell]], [d / 2], RHO_P)
    dem = DEM(p, ContactLaw(1e8, 0.34, 0.5, 0.5, 0.0), np.array([plane((0, 0, 0), (0, 0, 1))]), dt=1e-6)
    tau = RHO_P * d ** 2 / (18 * GAS.viscosity_Pa_s)
    for _ in range(int(8 * tau / dem.dt)):
        gas.apply(dem)
        dem.step()
    # slip velocity against the gas at the particle (the drag law's input)
    uf = 0.5 * (gas.uz[:-1] + gas.uz[1:])[tuple(np.array(p.pos[0] // gas.dx, int)[::-1])]
    slip = -(p.vel[0, 2] - uf)
    mu, rf = GAS.viscosity_Pa_s, GAS.density_kg_per_m3
    weight = (RHO_P - rf) * math.pi / 6 * d ** 3 * G

    def sn(v):
        Re = rf * v * d / mu
        return 3 * math.pi * mu * d * v * (1 + 0.15 * Re ** 0.687) - weight
    v_sn = brentq(sn, 1e-6, 10.0)
    v_stokes = weight / (3 * math.pi * mu * d)
    Re = rf * v_sn * d / mu
    assert Re < 0.1
    assert abs(slip / v_sn - 1) < 0.02
    assert abs(slip / v_stokes - 1) < 0.02
    assert abs(-p.vel[0, 2] / v_sn - 1) < 0.02      # the gas it drags along is small too


@pytest.mark.parametrize("U", [0.1, 1.0])
def test_fixed_bed_pressure_drop(U):
    """Superficial gas speeds of the roller's order (Re_p 0.24 and 2.4). Note: in creeping flow the dense
    Hill–Koch branch F0 = 10φ/ε³ is exactly 1.2 × Ergun's viscous term (it is Carman–Kozeny's 180 against
    Ergun's 150), so there the two correlations differ by 20.0 % whatever the solver does."""
    d = 36e-6
    cell = 4 * d                                    # 4 × 4 × 4 spheres per gas cell, simple cubic
    n = (2, 2, 6)
    box = np.array(n) * cell
    k = np.arange(4 * n[0]) * d + d / 2
    kz = np.arange(4 * n[2]) * d + d / 2
    pos = np.array([(x, y, z) for z in kz for y in np.arange(4 * n[1]) * d + d / 2 for x in k])
    rad = np.full(len(pos), d / 2)
    gas = GasCoupling(GAS, (0, 0, 0), box, cell, inflow_superficial=U, gravity=(0, 0, 0))
    vel = np.zeros_like(pos)
    for _ in range(30):
        gas.update(pos, vel, rad, 1e-3)
    eps = gas.eps
    assert np.allclose(eps, 1 - math.pi / 6)
    e = float(eps.mean())
    u_int = U / e
    mu, rf = GAS.viscosity_Pa_s, GAS.density_kg_per_m3
    C = drag_coefficient(e, d, u_int, mu / rf, rf)
    expect = C * (len(pos) / np.prod(box)) * u_int     # Σ F_d / V = n V_p β u_r / ε
    dpdz = gas.pressure_drop()
    assert dpdz == pytest.approx(expect, rel=0.01)
    ergun = 150 * mu * (1 - e) ** 2 * U / (e ** 3 * d ** 2) + 1.75 * rf * (1 - e) * U ** 2 / (e ** 3 * d)
    assert abs(dpdz / ergun - 1) < 0.2


def test_particles_leaving_or_entering_drive_no_gas_flow():
    """The overflow drain deletes particles and rain enters the gas box from above: ε changes, but only
    particle motion may act as a volume source (∂ε/∂t), so resting particles leave the gas at rest."""
    rng = np.random.default_rng(2)
    cell = 150e-6
    box = np.array([3 * cell, 2 * cell, 2 * cell])
    gas = GasCoupling(GAS, (0, 0, 0), box, cell, couple_every=1)
    pos = rng.uniform(20e-6, box - 20e-6, size=(200, 3))
    rad = np.full(200, 15e-6)
    pid = np.arange(200)
    vel = np.zeros_like(pos)
    gas.update(pos, vel, rad, 1e-5, pid=pid)
    keep = pos[:, 0] < 1.5 * cell                     # drain half of them ...
    above = pos[:20] + [0, 0, 2 * cell]               # ... and add 20 from above the box
    gas.update(np.vstack([pos[keep], above]), np.zeros((keep.sum() + 20, 3)), np.concatenate([rad[keep], rad[:20]]),
               1e-5, pid=np.concatenate([pid[keep], 1000 + np.arange(20)]))
    assert max(np.abs(u).max() for u in (gas.ux, gas.uy, gas.uz)) < 1e-12
