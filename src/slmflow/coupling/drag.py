"""Hill–Koch drag (paper Eq. 2; Hill, Koch & Ladd 2001, in the form VALIDATION.md gives):

    φ = 1 − ε,  F0 = (1 + 3√(φ/2) + (135/64) φ ln φ + 16.14 φ) / (1 + 0.681 φ − 8.48 φ² + 8.16 φ³)  (φ < 0.4)
                F0 = 10 φ / ε³                                                                        (φ ≥ 0.4)
    F3 = 0.0673 + 0.212 φ + 0.0232 / ε⁵,   F = ε (F0 + ½ F3 Re_p),   Re_p = d ε |u_r| / ν
    β = 18 ν ρ ε F / d²,   F_d = V_p β (u_f − v_p) / ε

135/64 is evaluated in floating point (a widely copied C++ version computes it by integer division as 2).
At φ → 0 the drag is Stokes' 3πμ d u_r (1 + 0.045 Re_p). Buoyancy is −ρ_f V_p g (upward; the paper prints
F_b = ρ_f V_p g, which has the sign of g — with it a fluid at rest would not be hydrostatic).
"""

from __future__ import annotations

import math

from numba import njit

#: the (135/64) φ ln φ coefficient, exactly
C135_64 = 135.0 / 64.0


@njit(cache=True)
def hill_koch_F0(phi):
    if phi <= 0.0:
        return 1.0
    eps = 1.0 - phi
    if phi < 0.4:
        return ((1.0 + 3.0 * math.sqrt(0.5 * phi) + C135_64 * phi * math.log(phi) + 16.14 * phi)
                / (1.0 + 0.681 * phi - 8.48 * phi * phi + 8.16 * phi ** 3))
    return 10.0 * phi / eps ** 3


@njit(cache=True)
def drag_coefficient(eps, d, ur, nu, rho):
    """V_p β / ε [kg/s]: the drag force is this times (u_f − v_p)."""
    phi = 1.0 - eps
    Re = d * eps * ur / nu
    F3 = 0.0673 + 0.212 * phi + 0.0232 / eps ** 5
    F = eps * (hill_koch_F0(phi) + 0.5 * F3 * Re)
    beta = 18.0 * nu * rho * eps * F / (d * d)
    return math.pi / 6.0 * d ** 3 * beta / eps
