"""Hertz–Mindlin contact with Coulomb friction and constant-directional-torque rolling resistance: the
F_p-p, F_p-w, M_t and M_r of the paper's Eq. 1 (refs. [115–117] there; the form of LIGGGHTS
``normal_model_hertz`` / ``tangential_model history`` / ``rolling_friction cdt``, formulas in
VALIDATION.md "DEM contacts").

Per contact, with overlap δ > 0, unit normal n (from particle i towards the other body), effective radius
R*, mass m*, effective moduli Y*, G*:

    Sn = 2Y*√(R*δ),  St = 8G*√(R*δ),   β = ln e / √(ln²e + π²)
    Fn = (4/3) Y* √R* δ^{3/2} + γn v_n,     γn = −2√(5/6) β √(Sn m*)       (normal, on i: −Fn n)
    Ft = −St ξ − γt v_t,  |Ft| ≤ μ max(Fn, 0),    γt = −2√(5/6) β √(St m*)       (tangential, ξ the history)
    Mr = −min(μr R* max(Fn, 0), cap) ω̂_rel                                       (rolling resistance, CDT)

v_n = (v_rel·n) > 0 while approaching. The normal force is not clipped at zero: with this damping the
restitution coefficient is exactly e at every impact speed (the dashpot pulls slightly at the end of the
contact, which lasts ≈ 1.09 t_c at e = 0.5). ξ is the accumulated tangential displacement, rotated into
the current tangent plane each step (magnitude kept) and rescaled to the Coulomb limit while sliding.
The CDT torque is capped at the value that would bring the relative spin to rest within one step, so a
sphere at rest does not chatter (Zhou et al. 1999 discuss the model; the cap is ours).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from numba import njit

#: √(5/6), of the Hertz–Mindlin damping (Tsuji et al. 1992 as written in LIGGGHTS)
SQRT_5_6 = math.sqrt(5.0 / 6.0)


@dataclass(frozen=True)
class ContactLaw:
    """Material constants of one particle material against itself (walls are the same material)."""

    young_Pa: float         # Young's modulus E (possibly softened, see config)
    poisson: float          # ν
    restitution: float      # e (normal)
    friction: float         # μ (sliding, Coulomb)
    rolling_friction: float # μr (CDT rolling-resistance coefficient, dimensionless)

    @property
    def Y_star(self) -> float:
        """1/Y* = 2(1 − ν²)/E for two bodies of this material."""
        return self.young_Pa / (2.0 * (1.0 - self.poisson ** 2))

    @property
    def G_star(self) -> float:
        """1/G* = 2·2(2 − ν)(1 + ν)/E (shear modulus G = E/(2(1 + ν)), 1/G* = Σ (2 − ν_i)/G_i)."""
        return self.young_Pa / (4.0 * (2.0 - self.poisson) * (1.0 + self.poisson))

    @property
    def beta(self) -> float:
        """β = ln e / √(ln² e + π²) (≤ 0; 0 for e = 1)."""
        le = math.log(self.restitution)
        return le / math.sqrt(le * le + math.pi ** 2)

    def params(self) -> tuple[float, float, float, float, float]:
        """(Y*, G*, β, μ, μr): the scalars the kernels take."""
        return self.Y_star, self.G_star, self.beta, self.friction, self.rolling_friction

    def hertz_time(self, radius_m: float, density: float, speed: float) -> float:
        """Elastic (e = 1) Hertz contact duration of two equal spheres at impact speed [s]:
        t_c = 2.868 (m*² / (R* Y*² v))^{1/5}."""
        m = density * 4.0 / 3.0 * math.pi * radius_m ** 3
        return 2.868 * ((0.5 * m) ** 2 / (0.5 * radius_m * self.Y_star ** 2 * speed)) ** 0.2

    def rayleigh_time(self, radius_m: float, density: float) -> float:
        """Rayleigh time t_R = π R √(ρ/G) / (0.1631 ν + 0.8766) [s], G the shear modulus."""
        G = self.young_Pa / (2.0 * (1.0 + self.poisson))
        return math.pi * radius_m * math.sqrt(density / G) / (0.1631 * self.poisson + 0.8766)


@njit(cache=True, inline="always")
def hertz_mindlin(nx, ny, nz, delta, vx, vy, vz, Rs, ms, Y, G, beta, mu, hist, h, dt):
    """Force on body i of one contact; updates the tangential history hist[h, 0:3] in place.

    (nx, ny, nz): unit normal from i to the other body; delta > 0: overlap; (vx, vy, vz): velocity of
    i's contact point relative to the other's. Returns (fx, fy, fz, max(Fn, 0)) — the last for the rolling resistance."""
    sd = math.sqrt(Rs * delta)
    Sn = 2.0 * Y * sd
    St = 8.0 * G * sd
    vn = vx * nx + vy * ny + vz * nz
    gn = -2.0 * SQRT_5_6 * beta * math.sqrt(Sn * ms)
    gt = -2.0 * SQRT_5_6 * beta * math.sqrt(St * ms)
    Fn = (4.0 / 3.0) * Y * delta * sd + gn * vn   # (4/3) Y* √R* δ^{3/2} + γn v_n
    # tangential relative velocity
    tx = vx - vn * nx
    ty = vy - vn * ny
    tz = vz - vn * nz
    # history: rotate into the current tangent plane, keep its magnitude, then add v_t dt
    hx, hy, hz = hist[h, 0], hist[h, 1], hist[h, 2]
    old = math.sqrt(hx * hx + hy * hy + hz * hz)
    hn = hx * nx + hy * ny + hz * nz
    hx -= hn * nx
    hy -= hn * ny
    hz -= hn * nz
    new = math.sqrt(hx * hx + hy * hy + hz * hz)
    if new > 0.0:
        s = old / new
        hx *= s
        hy *= s
        hz *= s
    hx += tx * dt
    hy += ty * dt
    hz += tz * dt
    fx = -St * hx - gt * tx
    fy = -St * hy - gt * ty
    fz = -St * hz - gt * tz
    ft = math.sqrt(fx * fx + fy * fy + fz * fz)
    fmax = mu * max(Fn, 0.0)   # no friction while the dashpot pulls (tensile normal force)
    if ft > fmax:  # sliding: Coulomb limit, history rescaled to the elastic part that matches it
        s = fmax / ft
        fx *= s
        fy *= s
        fz *= s
        if St > 0.0:
            hx = -fx / St
            hy = -fy / St
            hz = -fz / St
    hist[h, 0] = hx
    hist[h, 1] = hy
    hist[h, 2] = hz
    return -Fn * nx + fx, -Fn * ny + fy, -Fn * nz + fz, max(Fn, 0.0)


@njit(cache=True, inline="always")
def rolling_torque(wx, wy, wz, Rs, Fn_abs, mur, cap):
    """CDT rolling resistance on body i for relative spin ω_rel = (wx, wy, wz): −min(μr R*|Fn|, cap) ω̂."""
    w = math.sqrt(wx * wx + wy * wy + wz * wz)
    if w == 0.0 or mur == 0.0:
        return 0.0, 0.0, 0.0
    m = min(mur * Rs * Fn_abs, cap * w)
    return -m * wx / w, -m * wy / w, -m * wz / w
