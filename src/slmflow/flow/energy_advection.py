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
def _energy_sweep_kernel(hv, T, Tn, c, U, flux, axis, r, H1, c2, T0, dT):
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
    n0, n1, n2 = hv.shape
    for i in prange(n0):
        for j in range(n1):
            for k in range(n2):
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
def _temperature_of_kernel(hv, a, Tguess, H1, c2, T0, dT, T_out):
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


energy_sweep = by_size(_energy_sweep_kernel)
temperature_of = by_size(_temperature_of_kernel)


@njit(cache=True, parallel=True)
def _normal_heat_kernel(u, v, w, mu, dx, phi):
    """phi = Σ_a 2μ (∂_a u_a)² from each cell's two faces."""
    n0, n1, n2 = mu.shape
    for i in prange(n0):
        for j in range(n1):
            for k in range(n2):
                du = (u[i + 1, j, k] - u[i, j, k]) / dx
                dv = (v[i, j + 1, k] - v[i, j, k]) / dx
                dw = (w[i, j, k + 1] - w[i, j, k]) / dx
                m2 = 2.0 * mu[i, j, k]
                phi[i, j, k] = (m2 * (du * du) + m2 * (dv * dv)) + m2 * (dw * dw)


@njit(cache=True, parallel=True)
def _shear_heat_kernel(ua, ub, Eab, a, b, dx, e, phi):
    """For the edges of the axis pair (a, b): e = μ_e s² on every edge, s = ∂_b u_a + ∂_a u_b with the
    no-slip ghost −u past a wall; then phi += ¼ of the four edges round each cell. Eab and e have the
    cells' shape +1 along a and b."""
    ax0, ax1, ax2 = int(a == 0), int(a == 1), int(a == 2)      # unit steps along a ...
    bx0, bx1, bx2 = int(b == 0), int(b == 1), int(b == 2)      # ... and along b
    na, nb = phi.shape[a], phi.shape[b]
    n0, n1, n2 = e.shape
    for p0 in prange(n0):
        for p1 in range(n1):
            for p2 in range(n2):
                pa = p0 * ax0 + p1 * ax1 + p2 * ax2
                pb = p0 * bx0 + p1 * bx1 + p2 * bx2
                # ∂_b u_a: u_a on this edge's b-side faces, (p) and (p − b)
                hi = ua[p0, p1, p2] if pb < nb else -ua[p0 - bx0, p1 - bx1, p2 - bx2]
                lo = ua[p0 - bx0, p1 - bx1, p2 - bx2] if pb > 0 else -ua[p0, p1, p2]
                s1 = (hi - lo) / dx
                # ∂_a u_b: u_b at (p) and (p − a)
                hi = ub[p0, p1, p2] if pa < na else -ub[p0 - ax0, p1 - ax1, p2 - ax2]
                lo = ub[p0 - ax0, p1 - ax1, p2 - ax2] if pa > 0 else -ub[p0, p1, p2]
                s = s1 + (hi - lo) / dx
                e[p0, p1, p2] = Eab[p0, p1, p2] * s * s
    m0, m1, m2 = phi.shape
    for i in prange(m0):
        for j in range(m1):
            for k in range(m2):
                acc = e[i, j, k] + e[i + bx0, j + bx1, k + bx2]
                acc += e[i + ax0, j + ax1, k + ax2]
                acc += e[i + ax0 + bx0, j + ax1 + bx1, k + ax2 + bx2]
                phi[i, j, k] += 0.25 * acc


_normal_heat = by_size(_normal_heat_kernel)
_shear_heat = by_size(_shear_heat_kernel)


def dissipation(U: tuple[np.ndarray, ...], mu: np.ndarray, dx: float, E: dict | None = None) -> np.ndarray:
    """Φ [W/m³] at the cell centres, the discrete dissipation of the viscous operator (viscosity.py):
    2μ (∂_a u_a)² in each cell from its two faces, and μ_e (∂_b u_a + ∂_a u_b)² on each edge (the edge's
    harmonic μ_e, no-slip ghosts at the walls), a quarter of each edge to each of its four cells (a wall edge's
    half volume to its two). Written this way the heat equals the kinetic energy the viscous term removes;
    a cell-centred strain with the cell's μ would put a solid cell's μ = 10^7.5 Pa s on the melt's shear
    next to it and heat that cell by 1e4 K in one step (measured). E: the edge viscosities of mu
    (viscosity.edge_viscosities), when the caller has them already."""
    phi = np.empty_like(mu)
    _normal_heat(*U, mu, dx, phi)
    if E is None:
        E = edge_viscosities(mu)
    for (a, b), Eab in E.items():
        if mu.shape[a] == 1 or mu.shape[b] == 1:
            continue                                     # a one-cell axis is a symmetry direction
        _shear_heat(U[a], U[b], Eab, a, b, dx, np.empty_like(Eab), phi)
    return phi
