"""Advection of the energy equation (paper Eq. 11, ∇·(Cρ u T) on the left) with the VOF's own fluxes,
and viscous dissipation.

The state is the volumetric enthalpy h = α1 H1(T) + (1 − α1) G2(T) (thermal.py; H1 the metal's enthalpy
with latent heat, G2 = ρ2C2 (T − T0) the gas's). Each split VOF sweep (vof.py) moves a metal volume F_m
and a gas volume F_g = u Δt/Δx − F_m through every face; the same sweep moves the energy

    E = F_m H1(T_up) + F_g G2(T_up),   h_i ← h_i − (E_{i+½} − E_{i−½}) + [c H1(T_i) + (1 − c) G2(T_i)] Δu Δt/Δx,

with the Weymouth–Yue dilation term of the VOF sweep carried over with the same c and, like c, its
enthalpy frozen at the start of the step: the dilation terms of the sweeps then add up to
[c H1 + (1 − c) G2](Tⁿ) ∇·u = 0 per cell, so the energy is conserved exactly. Every face flux
telescopes, so the energy in a closed box is conserved to round-off, and a moving isothermal melt stays
exactly isothermal: h_new = α1_new H1(T) + (1 − α1_new) G2(T) sweep by sweep. T_up is the upwind cell's
temperature after the previous sweep (T is recovered from h and α1 between sweeps: with the temperature of
the start of the step, metal that passes through a cell in two sweeps would leave at the wrong enthalpy and
can drive a nearly empty cell's h negative).

Dissipation Φ = μ (2 Σ_a (∂_a u_a)² + Σ_{a<b} (∂_b u_a + ∂_a u_b)²) at the cell centres (cell-centred
velocity gradients); it returns the energy it adds so the caller books it.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from ..jit import by_size
from ..thermal import invert_enthalpy
from .viscosity import edge_viscosities


@njit(cache=True, parallel=True)
def _energy_sweep(hv, T, Tn, c, U, flux, axis, r, H1, c2, T0, dT):
    """One split sweep's energy transport along axis (U face velocities, flux the VOF's metal fluxes,
    r = Δt/Δx; T the current temperature for the face fluxes, Tn the start-of-step one for the dilation
    term); hv updated in place."""
    inv = 1.0 / dT
    n_ax = hv.shape[axis]
    E = np.zeros(U.shape)
    for i0 in prange(U.shape[0]):
        i = np.int64(i0)                   # signed, like j and k: (i, j, k)[axis] and q − 1 below
        for j in range(U.shape[1]):
            for k in range(U.shape[2]):
                s = U[i, j, k] * r
                if s == 0.0:
                    continue
                q = (i, j, k)[axis]
                up = q - 1 if s > 0.0 else q
                up = min(max(up, 0), n_ax - 1)
                ci, cj, ck = i, j, k
                if axis == 0:
                    ci = up
                elif axis == 1:
                    cj = up
                else:
                    ck = up
                Tu = T[ci, cj, ck]
                fm = flux[i, j, k]
                x = (Tu - T0) * inv                   # H1(Tu), the table's linear interpolation, inline
                q = min(max(int(x), 0), H1.size - 2)
                H = H1[q] + (x - q) * (H1[q + 1] - H1[q])
                E[i, j, k] = fm * H + (s - fm) * c2 * (Tu - T0)
    nx, ny, nz = hv.shape
    for i in prange(nx):
        for j in range(ny):
            for k in range(nz):
                if axis == 0:
                    dE = E[i + 1, j, k] - E[i, j, k]
                    du = U[i + 1, j, k] - U[i, j, k]
                elif axis == 1:
                    dE = E[i, j + 1, k] - E[i, j, k]
                    du = U[i, j + 1, k] - U[i, j, k]
                else:
                    dE = E[i, j, k + 1] - E[i, j, k]
                    du = U[i, j, k + 1] - U[i, j, k]
                Ti = Tn[i, j, k]
                ci_ = c[i, j, k]
                x = (Ti - T0) * inv
                q = min(max(int(x), 0), H1.size - 2)
                H = H1[q] + (x - q) * (H1[q + 1] - H1[q])
                hv[i, j, k] += -dE + (ci_ * H + (1.0 - ci_) * c2 * (Ti - T0)) * du * r


@njit(cache=True, parallel=True)
def _temperature_of(hv, a, Tguess, H1, c2, T0, dT, T_out):
    """T from h and α1 (the thermal model's table inversion) for every cell; returns the number off-table.
    The threads share the y planes (the costly inversions are the mushy and cut cells, in a few z planes)."""
    bad = 0
    for j in prange(hv.shape[1]):
        for i in range(hv.shape[0]):
            for k in range(hv.shape[2]):
                t = invert_enthalpy(hv[i, j, k], a[i, j, k], Tguess[i, j, k], H1, c2, T0, dT)
                if np.isnan(t):
                    bad += 1
                    t = Tguess[i, j, k]
                T_out[i, j, k] = t
    return bad


energy_sweep = by_size(_energy_sweep)
temperature_of = by_size(_temperature_of)


def dissipation(U: tuple[np.ndarray, ...], mu: np.ndarray, h: float) -> np.ndarray:
    """Φ [W/m³] at the cell centres, the discrete dissipation of the viscous operator (viscosity.py):
    2μ (∂_a u_a)² in each cell from its two faces, and μ_e (∂_b u_a + ∂_a u_b)² on each edge (the edge's
    harmonic μ_e, no-slip ghosts at the walls), a quarter of each edge to each of its four cells (a wall edge's
    half volume to its two). Written this way the heat equals the kinetic energy the viscous term removes;
    a cell-centred strain with the cell's μ would put a solid cell's μ = 10^7.5 Pa s on the melt's shear
    next to it and heat that cell by 1e4 K in one step (measured)."""
    phi = np.zeros_like(mu)
    for a in range(3):
        phi += 2.0 * mu * (np.diff(U[a], axis=a) / h) ** 2
    E = edge_viscosities(mu)
    for (a, b), Eab in E.items():
        if mu.shape[a] == 1 or mu.shape[b] == 1:
            continue                                     # a one-cell axis is a symmetry direction
        s = _mirror_diff(U[a], b, h) + _mirror_diff(U[b], a, h)
        e = Eab * s * s
        acc = 0.0
        for da in (0, 1):
            for db in (0, 1):
                sl = [slice(None)] * 3
                sl[a] = slice(da, da + mu.shape[a])
                sl[b] = slice(db, db + mu.shape[b])
                acc = acc + e[tuple(sl)]
        phi += 0.25 * acc
    return phi


def _mirror_diff(u: np.ndarray, axis: int, h: float) -> np.ndarray:
    """∂u/∂x_axis on the edges along a cell direction of u, with the no-slip ghost −u past each wall."""
    first = -np.take(u, [0], axis=axis)
    last = -np.take(u, [-1], axis=axis)
    return np.diff(np.concatenate([first, u, last], axis=axis), axis=axis) / h
