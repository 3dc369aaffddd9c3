"""Analytic reference solutions used by the verification tests and benchmarks (VALIDATION.md)."""

from __future__ import annotations

import math

import numpy as np
from scipy import integrate, optimize, special


def eagar_tsai_rise(x, y, z, *, Q, rho, c, alpha, sigma, v):
    """T − T0 of the Eagar–Tsai solution (Eagar & Tsai 1983) in the beam frame, z ≥ 0 the depth.

    Gaussian surface source of power Q and standard deviation σ moving in +x at speed v over a
    semi-infinite body with constant ρ, c, α. With t = s² the integrand has no singularity at 0.
    """
    def f(s):
        t = s * s
        den = 2 * alpha * t + sigma ** 2
        arg = -((x + v * t) ** 2 + y ** 2) / (4 * alpha * t + 2 * sigma ** 2) - (z * z / (4 * alpha * t) if t > 0 else (0.0 if z == 0 else math.inf))
        return 2.0 / den * math.exp(arg)
    val, _ = integrate.quad(f, 0.0, math.inf, epsabs=0.0, epsrel=1e-10, limit=400)
    return Q / (math.pi * rho * c * math.sqrt(4 * math.pi * alpha)) * val


def eagar_tsai_pool(T_rise_l, *, Q, rho, c, alpha, sigma, v):
    """(length, width, depth) [m] of the region with T − T0 ≥ T_rise_l."""
    kw = dict(Q=Q, rho=rho, c=c, alpha=alpha, sigma=sigma, v=v)
    F = lambda x, y=0.0, z=0.0: eagar_tsai_rise(x, y, z, **kw) - T_rise_l  # noqa: E731
    scale = max(sigma, alpha / v)
    res = optimize.minimize_scalar(lambda x: -F(x), bounds=(-20 * scale, 2 * sigma), method="bounded",
                                   options={"xatol": 1e-10})
    xp = res.x
    if F(xp) <= 0:
        return 0.0, 0.0, 0.0

    def root(fun, a, b):
        while fun(b) > 0:
            b = a + 2 * (b - a)
        return optimize.brentq(fun, a, b, xtol=1e-12, rtol=1e-12)

    x_front = root(lambda x: F(x), xp, xp + 4 * sigma)
    x_rear = root(lambda x: F(x), xp, xp - 10 * scale)
    inner = lambda x, which: root(lambda s: F(x, s, 0.0) if which == "y" else F(x, 0.0, s), 0.0, 4 * sigma)  # noqa: E731
    half_w = -optimize.minimize_scalar(lambda x: -inner(x, "y") if F(x) > 0 else 0.0, bounds=(x_rear, x_front),
                                       method="bounded", options={"xatol": 1e-10}).fun
    depth = -optimize.minimize_scalar(lambda x: -inner(x, "z") if F(x) > 0 else 0.0, bounds=(x_rear, x_front),
                                      method="bounded", options={"xatol": 1e-10}).fun
    return x_front - x_rear, 2 * half_w, depth


def neumann_lambda(stefan: float) -> float:
    """Root λ of λ·exp(λ²)·erf(λ) = St/√π (one-phase Neumann melting)."""
    return optimize.brentq(lambda l: l * math.exp(l * l) * special.erf(l) - stefan / math.sqrt(math.pi), 1e-9, 5.0, xtol=1e-14)


def neumann_front(t, *, alpha, stefan):
    """Melt-front position s(t) = 2λ√(αt) [m]."""
    return 2 * neumann_lambda(stefan) * np.sqrt(alpha * np.asarray(t))


def marangoni_lubrication(z, *, depth, stress, viscosity):
    """Velocity u(z) of the thermocapillary return flow in a thin liquid layer (lubrication limit, far from
    the ends of a closed box): no slip at the bottom z = 0, the shear stress τ = dσ/dx at the free surface
    z = d, and no net flux through a section,

        u(z) = (τ / μ) (3 z² / (4 d) − z / 2),

    so the surface moves at τd/(4μ) toward higher σ and the flow reverses at z = 2d/3."""
    z = np.asarray(z, float)
    return stress / viscosity * (0.75 * z * z / depth - 0.5 * z)
