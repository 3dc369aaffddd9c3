"""Standard VOF advection cases (VALIDATION.md): the reversed single vortex (Basilisk's
src/test/reversed.c setup), Zalesak's slotted disc and LeVeque's 3-D deformation field. Each runs one
period and returns E1 = Σ |α − α0| ΔV, the relative volume error and the bounds of α; the tests and the
benchmark both call these, so a number in the README is the number a test checks.

Velocities come from stream functions at cell edges, so they are divergence-free on the grid to
round-off. The step uses the velocity at mid-step; Δt = min(Δt_max, ½ Δx / max|u|) with max|u| taken
over the whole step, shortened to land on the period.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..flow.plic import volume_fraction_of
from ..flow.vof import MAX_SWEEP_COURANT, VOFAdvection
from .driver import land_even, march

#: Sub-samples per direction of a cut cell in the initial fractions (2-D; 3-D uses half, 8³ per cell).
INIT_SUBSAMPLES = 16
#: Largest time step of the reversed-vortex and LeVeque cases (VALIDATION.md / Basilisk: Δt ≤ 0.1).
DT_MAX = 0.1


def _next_dt(T: float, dt_max: float, umax_over, dx: float):
    """The step rule: Δt ≤ dt_max and ½ Δx / max|u| over the step (umax_over(t0, t1) bounds |u| on it),
    split evenly to land on T."""
    def next_dt(t):
        dt = land_even(t, T, dt_max)
        while True:
            u = umax_over(t, t + dt)
            new = min(dt, MAX_SWEEP_COURANT * dx / u) if u > 0 else dt
            new = land_even(t, T, new)
            if new >= dt:
                return dt
            dt = new
    return next_dt


def _peak(fun, a: float, b: float, peaks) -> float:
    """max |fun| over [a, b] for fun = sin or cos of an angle: the ends, or 1 at an interior peak."""
    if any(a < p < b for p in peaks):
        return 1.0
    return max(abs(fun(a)), abs(fun(b)))


def _run(f, vel, T, dt_max, umax_over, dx, shape):
    f0 = f.copy()
    adv = VOFAdvection(shape, (dx, dx, dx))
    seen = {"fmin": 1.0, "fmax": 0.0, "courant": 0.0}

    def advance(t, dt):
        uvw = vel(t + 0.5 * dt)
        seen["courant"] = max(seen["courant"], adv.max_sweep_courant(*uvw, dt))
        adv.step(f, *uvw, dt)
        seen["fmin"], seen["fmax"] = min(seen["fmin"], float(f.min())), max(seen["fmax"], float(f.max()))
    t0 = time.perf_counter()
    _, n = march(T, _next_dt(T, dt_max, umax_over, dx), advance)
    wall = time.perf_counter() - t0
    fmin, fmax, courant = seen["fmin"], seen["fmax"], seen["courant"]
    dV = dx * dx * (dx if shape[2] > 1 else 1.0)        # a 2-D case is a slab of unit thickness
    return {"E1": float(np.abs(f - f0).sum() * dV),
            "volume_rel_error": float(abs(f.sum() - f0.sum()) / f0.sum()), "alpha_min": fmin, "alpha_max": fmax,
            "max_sweep_courant": courant, "steps": n, "wall_s": wall, "ns_per_cell_step": 1e9 * wall / (n * f.size)}


def reversed_vortex(N: int, T: float = 15.0) -> dict:
    """Circle R = 0.2 at (0.3, 0.263662) in the unit square, ψ = −(1.5/π) sin(2πt/T) sin(πx) sin(πy)."""
    dx = 1.0 / N
    x = (np.arange(N) + 0.5) * dx
    f = volume_fraction_of(lambda X, Y, Z: 0.2 - np.sqrt((X - 0.3) ** 2 + (Y - 0.263662) ** 2), INIT_SUBSAMPLES,
                           x, x, np.array([0.5 * dx]), dx, dx, dx)
    xv = np.arange(N + 1) * dx
    psi = -1.5 / math.pi * np.sin(math.pi * xv)[:, None] * np.sin(math.pi * xv)[None, :]
    u1 = (-(psi[:, 1:] - psi[:, :-1]) / dx)[:, :, None]
    v1 = ((psi[1:, :] - psi[:-1, :]) / dx)[:, :, None]
    w = np.zeros((N, N, 2))
    umax = max(np.abs(u1).max(), np.abs(v1).max())
    om = 2 * math.pi / T
    peaks = [math.pi / 2 + k * math.pi for k in range(3)]

    def vel(t):
        s = math.sin(om * t)
        return s * u1, s * v1, w

    return _run(f, vel, T, DT_MAX, lambda a, b: umax * _peak(math.sin, om * a, om * b, peaks), dx, (N, N, 1))


def zalesak(N: int) -> dict:
    """Slotted disc (R = 0.15 at (0.5, 0.75), slot 0.05 wide up to y = 0.85) rotated once about the centre
    of the unit square, ψ = (ω/2) r², ω = 2π (one turn in t = 1)."""
    dx = 1.0 / N
    x = (np.arange(N) + 0.5) * dx

    def phi(X, Y, Z):
        disc = 0.15 - np.sqrt((X - 0.5) ** 2 + (Y - 0.75) ** 2)
        slot = np.minimum(0.025 - np.abs(X - 0.5), 0.85 - Y)
        return np.minimum(disc, -slot)

    f = volume_fraction_of(phi, INIT_SUBSAMPLES, x, x, np.array([0.5 * dx]), dx, dx, dx)
    xv = np.arange(N + 1) * dx
    om = 2 * math.pi
    psi = 0.5 * om * ((xv[:, None] - 0.5) ** 2 + (xv[None, :] - 0.5) ** 2)
    u = (-(psi[:, 1:] - psi[:, :-1]) / dx)[:, :, None]
    v = ((psi[1:, :] - psi[:-1, :]) / dx)[:, :, None]
    w = np.zeros((N, N, 2))
    umax = max(np.abs(u).max(), np.abs(v).max())
    turn = 1.0                                       # period of one rotation; Δt set by the Courant limit alone
    return _run(f, lambda t: (u, v, w), turn, turn, lambda a, b: umax, dx, (N, N, 1))


def leveque(N: int, T: float = 3.0) -> dict:
    """LeVeque's 3-D deformation: sphere R = 0.15 at (0.35, 0.35, 0.35) in the unit cube,
    u = 2 sin²(πx) sin(2πy) sin(2πz) g, v = −sin(2πx) sin²(πy) sin(2πz) g, w = −sin(2πx) sin(2πy) sin²(πz) g,
    g = cos(πt/T), built from two stream functions (x–y and x–z) on cell edges."""
    dx = 1.0 / N
    x = (np.arange(N) + 0.5) * dx
    xv = np.arange(N + 1) * dx
    f = volume_fraction_of(lambda X, Y, Z: 0.15 - np.sqrt((X - 0.35) ** 2 + (Y - 0.35) ** 2 + (Z - 0.35) ** 2),
                           INIT_SUBSAMPLES // 2, x, x, x, dx, dx, dx)
    s2 = lambda q: np.sin(math.pi * q) ** 2          # noqa: E731
    s1 = lambda q: np.sin(2 * math.pi * q)           # noqa: E731
    psi = -(s2(xv)[:, None, None] * s2(xv)[None, :, None] * s1(x)[None, None, :]) / math.pi   # (N+1, N+1, N)
    chi = -(s2(xv)[:, None, None] * s1(x)[None, :, None] * s2(xv)[None, None, :]) / math.pi   # (N+1, N, N+1)
    u1 = -(psi[:, 1:, :] - psi[:, :-1, :]) / dx - (chi[:, :, 1:] - chi[:, :, :-1]) / dx
    v1 = (psi[1:, :, :] - psi[:-1, :, :]) / dx
    w1 = (chi[1:, :, :] - chi[:-1, :, :]) / dx
    umax = max(np.abs(u1).max(), np.abs(v1).max(), np.abs(w1).max())
    om = math.pi / T
    peaks = [0.0, math.pi]

    def vel(t):
        g = math.cos(om * t)
        return g * u1, g * v1, g * w1

    return _run(f, vel, T, DT_MAX, lambda a, b: umax * _peak(math.cos, om * a, om * b, peaks), dx, (N, N, N))
