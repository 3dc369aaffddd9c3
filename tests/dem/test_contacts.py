"""DEM contact verification (VALIDATION.md "DEM contacts"): Hertz duration, restitution, energy at e = 1,
momentum conservation, Coulomb limit in oblique impacts, rolling-resistance stopping distance."""

import math

import numpy as np
import pytest

from slmflow.dem.contact import ContactLaw
from slmflow.dem.engine import DEM, Particles
from slmflow.dem.walls import plane

R = 15e-6          # VALIDATION.md reference sphere
RHO = 4420.0
E_TI = 110e9
NU = 0.34
NO_WALLS = np.zeros((0, 8))
#: steps per elastic contact duration in these tests (accuracy, not the production time step)
STEPS_PER_CONTACT = 400


def collide(v, e, steps=STEPS_PER_CONTACT):
    """Two equal spheres approaching head-on at ±v; returns (duration of the overlap, restitution, KE ratio)."""
    law = ContactLaw(E_TI, NU, e, 0.5, 0.0)
    tc = law.hertz_time(R, RHO, 2 * v)
    gap = 1e-3 * R
    p = Particles.create([[0, 0, 0], [2 * R + gap, 0, 0]], [R, R], RHO, vel=[[v, 0, 0], [-v, 0, 0]])
    d = DEM(p, law, NO_WALLS, dt=tc / steps, gravity=(0, 0, 0))
    ke0 = d.kinetic_energy()

    def overlap():
        return 2 * R - (p.pos[1, 0] - p.pos[0, 0])

    # overlap(t) crosses zero twice; locate both crossings by linear interpolation between steps
    t_in = t_out = None
    prev = overlap()
    while t_out is None:
        d.step()
        cur = overlap()
        if t_in is None and prev <= 0 < cur:
            t_in = d.time - d.dt * cur / (cur - prev)
        elif t_in is not None and prev > 0 >= cur:
            t_out = d.time - d.dt * (-cur) / (prev - cur)
        prev = cur
        assert d.steps < 20 * steps
    e_meas = (p.vel[1, 0] - p.vel[0, 0]) / (2 * v)
    return (t_out - t_in) / tc, e_meas, d.kinetic_energy() / ke0, d.momentum()


@pytest.mark.parametrize("v", [0.1, 1.0])
def test_head_on_elastic_duration_and_energy(v):
    dur, e, ke, mom = collide(v, 1.0)
    assert abs(dur - 1) < 0.02            # Hertz t_c = 2.868 (m*²/(R* Y*² v))^(1/5) within 2 %
    assert abs(ke - 1) < 1e-6             # e = 1: kinetic energy recovered within 1e-6
    assert np.abs(mom).max() < 1e-25


@pytest.mark.parametrize("v", [0.1, 1.0])
@pytest.mark.parametrize("e", [0.3, 0.5, 0.9])
def test_head_on_restitution(v, e):
    dur, e_meas, _, _ = collide(v, e)
    assert abs(e_meas / e - 1) < 0.01     # within 1 % of the configured value
    if e == 0.5:                          # damped contact lasts ≈ 1.09 t_c (VALIDATION.md)
        assert abs(dur - 1.093) < 0.02


def test_momentum_conserved_in_a_dense_cloud():
    from slmflow.dem.bed import insertion_positions
    rng = np.random.default_rng(3)
    n = 300
    law = ContactLaw(1e8, NU, 0.5, 0.5, 0.1)
    rad = rng.uniform(9e-6, 20e-6, size=n)
    pos = insertion_positions(rad, (0, 0), (300e-6, 300e-6), 0.0, rng)
    centre = pos.mean(axis=0)
    vel = -(pos - centre) / 2e-4 + rng.normal(0, 0.05, size=(n, 3))   # a cloud collapsing within ~0.2 ms
    p = Particles.create(pos, rad, RHO, vel=vel)
    d = DEM(p, law, NO_WALLS, dt=2e-8, gravity=(0, 0, 0))
    m0 = d.momentum()
    most = 0
    for _ in range(200):
        d.run(100)
        most = max(most, d.contacts)
    assert most > n // 3                  # many simultaneous contacts were exercised
    scale = np.abs(p.mass[:, None] * vel).sum()
    assert np.abs(d.momentum() - m0).max() < 1e-13 * scale


def wall_impact(vn, vt, mu, e=0.5):
    """A sphere hits the plane z = 0 with normal speed vn and tangential speed vt (no spin, no gravity)."""
    law = ContactLaw(E_TI, NU, e, mu, 0.0)
    tc = law.hertz_time(R, RHO, vn) * 2 ** 0.4   # wall: m* = m, R* = R (vs equal spheres)
    p = Particles.create([[0, 0, R * 1.0001]], [R], RHO, vel=[[vt, 0, -vn]])
    d = DEM(p, law, np.array([plane((0, 0, 0), (0, 0, 1))]), dt=tc / STEPS_PER_CONTACT, gravity=(0, 0, 0))
    while not (p.pos[0, 2] > R * 1.0001 and p.vel[0, 2] > 0):
        d.step()
    return p.vel[0].copy(), p.omg[0].copy()


def test_oblique_impact_sliding_regime_follows_coulomb():
    vn, vt, mu, e = 0.5, 1.0, 0.2, 0.5
    v, w = wall_impact(vn, vt, mu, e)
    # sliding throughout: tangential impulse = μ × the compressive normal impulse, which is κ (1 + e) m vn
    # (κ > 1: the dashpot pulls at the end of the contact, and friction needs compression)
    kappa = compressive_impulse_ratio(vn, e)   # ≈ 1.034 at e = 0.5 (independent ODE solution below)
    assert abs(v[2] / vn - e) < 0.01
    jt = mu * kappa * (1 + e) * vn
    assert v[0] == pytest.approx(vt - jt, rel=0.01)
    assert w[1] * R == pytest.approx(2.5 * jt, rel=0.01)   # ω = (5/2) J_t/(m R)


def compressive_impulse_ratio(vn, e):
    """∫max(Fn, 0) dt / ∫Fn dt of the damped Hertz wall contact, from an independent ODE solution."""
    from scipy.integrate import solve_ivp
    law = ContactLaw(E_TI, NU, e, 0.0, 0.0)
    m = RHO * 4 / 3 * math.pi * R ** 3
    k = 4 / 3 * law.Y_star * math.sqrt(R)
    c = 2 * math.sqrt(5 / 6) * abs(law.beta) * math.sqrt(2 * law.Y_star * math.sqrt(R) * m)

    def force(x, v):
        x = max(x, 0.0)
        return k * x ** 1.5 + c * x ** 0.25 * v

    def rhs(t, s):   # s = (overlap, overlap rate, compressive impulse, net impulse)
        f = force(s[0], s[1])
        return [s[1], -f / m, max(f, 0.0), f]

    end = lambda t, s: s[0] if t > 0 else 1.0  # noqa: E731
    end.terminal, end.direction = True, -1
    tc = law.hertz_time(R, RHO, vn) * 2 ** 0.4
    sol = solve_ivp(rhs, (0, 5 * tc), [0.0, vn, 0.0, 0.0], events=end, rtol=1e-10, atol=1e-20, max_step=tc / 500)
    return sol.y[2, -1] / sol.y[3, -1]


def test_oblique_impact_sticking_regime_stays_inside_coulomb():
    vn, vt, mu, e = 1.0, 0.05, 0.5, 0.5
    v, w = wall_impact(vn, vt, mu, e)
    jt = vt - v[0]                                 # tangential impulse per unit mass
    assert 0 < jt < mu * (1 + e) * vn * 0.5        # well inside the Coulomb bound: the contact stuck
    assert w[1] * R == pytest.approx(2.5 * jt, rel=1e-6)   # spin from the same impulse (angular momentum about the contact)


def test_rolling_resistance_stopping_distance():
    """CDT: a sphere rolling on a plane decelerates at (5/7) μr g; it stops after 7 v0² / (10 μr g)."""
    mur, v0, g = 0.1, 0.02, 9.81
    law = ContactLaw(1e8, NU, 0.5, 0.5, mur)
    r = 20e-6
    p = Particles.create([[0, 0, r]], [r], RHO)
    d = DEM(p, law, np.array([plane((0, 0, 0), (0, 0, 1))]), dt=0.1 * law.rayleigh_time(r, RHO), gravity=(0, 0, -g))
    d.run(20000)                                    # settle on the plane
    p.vel[0] = (v0, 0, 0)
    p.omg[0] = (0, v0 / r, 0)                       # rolling without slip about +y
    x0 = p.pos[0, 0]
    while p.omg[0, 1] > 1e-6 * v0 / r:
        d.step()
        assert d.time < 1.0
    expect = 7 * v0 ** 2 / (10 * mur * g)
    assert abs((p.pos[0, 0] - x0) / expect - 1) < 0.05
