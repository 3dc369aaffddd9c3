"""Momentum advection of the momentum equation (paper Eq. 8, ∇·(ρ u ⊗ u) on the left), conservative and
consistent with the VOF's mass fluxes (Rudman 1998, Int. J. Numer. Meth. Fluids 28:357, on the MAC grid
itself rather than a refined one; Arrufat et al. 2021, Comput. Fluids 215:104785).

Each split VOF sweep along d (vof.py) moves a metal volume F and a gas volume s − F through every cell
face (s = u_d Δt/Δx), i.e. the mass M = ρ1 F + ρ2 (s − F), and changes a cell's density by
ρ_c ← ρ_c − (M_+ − M_−) + ρ*_c Δs, with ρ*_c = ρ1 c + ρ2 (1 − c) its Weymouth–Yue dilation term.
The momentum control volume of a face a sits across the two cells L, R beside it and holds the mass
ρ_f = (ρ_L + ρ_R)/2 (projection.face_mean); the same sweep moves through its sides the mean of the two
cells' mass fluxes (at the cell centres when d = a, at the edges when d ≠ a), carrying u_a at the upwind
side, and adds the mean of the two dilation terms at the face's velocity of the start of the step (frozen, like c,
so that they cancel over the three sweeps as the cells' ∇·u = 0 does):

    (ρ_f u_a) ← ρ_f u_a − Σ_sides M_cv φ + ½(D_L + D_R) u_aⁿ,   ρ_f ← ρ_f − Σ_sides M_cv + ½(D_L + D_R),
    u_a ← (ρ_f u_a) / ρ_f,

so ρ_f stays exactly the face mean of the cells' new densities, momentum moves with the mass that
carries it (metal that enters a gas face brings its own momentum; the gas's velocity is not handed to the
metal), and Σ ρ_f u_a changes only through the walls. φ is the upwind value of u_a, second order by a
minmod-limited MUSCL slope where the side moves at most MAX_MASS_COURANT of the mass of either control
volume beside it — everywhere inside one phase, where the mass Courant number is the VOF's volume one,
≤ ½ — and first-order upwind elsewhere (and next to a wall). The first-order update is a convex
combination of old values, hence bounded; the slope at a side where heavy metal passes a light face
overshot (a droplet's gas wake reached 4 × the droplet's speed). The advecting velocity is the step's projected one, frozen over the sweeps, as for α1 and the
enthalpy (energy_advection.py).

Stable time step (this term's limit): Δt ≤ Δx / Σ_d max|u_d| (CFL 1).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from ..jit import by_size
from .projection import FRAMES


#: The MUSCL slope is used where a side moves at most this fraction of the mass of either control volume
#: beside it (everywhere in one phase at the VOF's Courant ≤ ½); elsewhere the side is first-order upwind.
MAX_MASS_COURANT = 0.5

@njit(cache=True, inline="always")
def _minmod(a, b):
    if a * b <= 0.0:
        return 0.0
    return a if abs(a) < abs(b) else b


@njit(cache=True, parallel=True)
def _own_sweep_kernel(u, u0, rho, M, D):
    """A sweep along the component's own axis (frame axis 0): u, rho on the faces (n0+1, n1, n2), u0 the
    velocity the dilation term carries (frozen over the step), M the cells' mass fluxes on the same faces,
    D the cells' dilation terms (n0, n1, n2)."""
    n0 = u.shape[0] - 1
    n1, n2 = u.shape[1], u.shape[2]
    for j in prange(n1):
        Fm = np.empty(n0)
        Mc = np.empty(n0)
        for k in range(n2):
            for c in range(n0):                      # the control volumes' sides: the cell centres
                m = 0.5 * (M[c, j, k] + M[c + 1, j, k])
                Mc[c] = m
                second = abs(m) <= MAX_MASS_COURANT * min(rho[c, j, k], rho[c + 1, j, k])
                if m > 0.0:
                    slope = _minmod(u[c, j, k] - u[c - 1, j, k], u[c + 1, j, k] - u[c, j, k]) if c > 0 and second else 0.0
                    Fm[c] = m * (u[c, j, k] + 0.5 * slope)
                elif m < 0.0:
                    slope = _minmod(u[c + 1, j, k] - u[c, j, k], u[c + 2, j, k] - u[c + 1, j, k]) if c + 2 <= n0 and second else 0.0
                    Fm[c] = m * (u[c + 1, j, k] - 0.5 * slope)
                else:
                    Fm[c] = 0.0
            for i in range(1, n0):
                dil = 0.5 * (D[i - 1, j, k] + D[i, j, k])
                r_new = rho[i, j, k] - (Mc[i] - Mc[i - 1]) + dil
                u[i, j, k] = (rho[i, j, k] * u[i, j, k] - (Fm[i] - Fm[i - 1]) + dil * u0[i, j, k]) / r_new
                rho[i, j, k] = r_new


@njit(cache=True, parallel=True)
def _cross_sweep_kernel(u, u0, rho, M, D):
    """A sweep along frame axis 1 for the component of frame axis 0: u, u0, rho (n0+1, n1, n2) as in
    _own_sweep, M the cells' mass fluxes (n0, n1+1, n2), D the cells' dilation terms (n0, n1, n2)."""
    n0 = u.shape[0] - 1
    n1, n2 = u.shape[1], u.shape[2]
    for i in prange(1, n0):
        Fm = np.empty(n1 + 1)
        Mc = np.empty(n1 + 1)
        for k in range(n2):
            Mc[0] = Mc[n1] = Fm[0] = Fm[n1] = 0.0   # the sides on the box's walls carry nothing
            for j in range(1, n1):                   # the control volumes' sides: the edges
                m = 0.5 * (M[i - 1, j, k] + M[i, j, k])
                Mc[j] = m
                second = abs(m) <= MAX_MASS_COURANT * min(rho[i, j - 1, k], rho[i, j, k])
                if m > 0.0:
                    slope = _minmod(u[i, j - 1, k] - u[i, j - 2, k], u[i, j, k] - u[i, j - 1, k]) if j >= 2 and second else 0.0
                    Fm[j] = m * (u[i, j - 1, k] + 0.5 * slope)
                elif m < 0.0:
                    slope = _minmod(u[i, j, k] - u[i, j - 1, k], u[i, j + 1, k] - u[i, j, k]) if j + 1 < n1 and second else 0.0
                    Fm[j] = m * (u[i, j, k] - 0.5 * slope)
                else:
                    Fm[j] = 0.0
            for j in range(n1):
                dil = 0.5 * (D[i - 1, j, k] + D[i, j, k])
                r_new = rho[i, j, k] - (Mc[j + 1] - Mc[j]) + dil
                u[i, j, k] = (rho[i, j, k] * u[i, j, k] - (Fm[j + 1] - Fm[j]) + dil * u0[i, j, k]) / r_new
                rho[i, j, k] = r_new


@njit(cache=True, parallel=True)
def _mass_fluxes_kernel(Ud, metal_flux, c, axis, r, rho1, rho2, M, D):
    """M = ρ2 u_d r + (ρ1 − ρ2) F on the faces normal to axis (the sweep's mass fluxes, fractions of a cell
    volume) and D = (ρ2 + (ρ1 − ρ2) c) (u_d⁺ − u_d⁻) r in the cells (their dilation terms)."""
    drho = rho1 - rho2
    for i in prange(M.shape[0]):
        for j in range(M.shape[1]):
            for k in range(M.shape[2]):
                M[i, j, k] = rho2 * Ud[i, j, k] * r + drho * metal_flux[i, j, k]
    for i in prange(D.shape[0]):
        for j in range(D.shape[1]):
            for k in range(D.shape[2]):
                if axis == 0:
                    du = Ud[i + 1, j, k] - Ud[i, j, k]
                elif axis == 1:
                    du = Ud[i, j + 1, k] - Ud[i, j, k]
                else:
                    du = Ud[i, j, k + 1] - Ud[i, j, k]
                D[i, j, k] = (rho2 + drho * c[i, j, k]) * du * r


_own_sweep = by_size(_own_sweep_kernel)
_cross_sweep = by_size(_cross_sweep_kernel)
_mass_fluxes = by_size(_mass_fluxes_kernel)


def _frame(a: int, d: int) -> tuple[int, int, int]:
    """Axis order bringing component a to axis 0 and, for a cross sweep, the sweep axis d to axis 1."""
    if d == a:
        return FRAMES[a]
    return (a, d, 3 - a - d)


def momentum_sweep(U: tuple[np.ndarray, ...], U0: tuple[np.ndarray, ...], rho_f: list[np.ndarray], axis: int,
                   metal_flux: np.ndarray, c: np.ndarray, r: float, rho1: float, rho2: float) -> None:
    """One split sweep along `axis` of the three momentum components (U and the control-volume masses
    rho_f updated in place), with the advecting velocity U0 (frozen over the step's sweeps; it is also the
    velocity the dilation term carries, so that those terms cancel over the sweeps as ∇·U0 = 0 does), the
    VOF sweep's metal fluxes (fractions of a cell volume), its dilation indicator c and r = Δt/Δx."""
    Ud = U0[axis]
    M, D = np.empty(Ud.shape), np.empty(c.shape)
    _mass_fluxes(Ud, metal_flux, np.ascontiguousarray(c, dtype=float), axis, float(r), float(rho1), float(rho2), M, D)
    for a in range(3):
        if U[a].shape[a] <= 2:                       # one cell along a: only wall faces, nothing moves
            continue
        perm = _frame(a, axis)
        args = (U[a].transpose(perm), U0[a].transpose(perm), rho_f[a].transpose(perm), M.transpose(perm),
                D.transpose(perm))
        (_own_sweep if axis == a else _cross_sweep)(*args)


def advection_dt(U: tuple[np.ndarray, ...], dx: float) -> float:
    """This term's stable step Δx / Σ_d max|u_d| [s] (inf at rest)."""
    s = sum(float(np.abs(x).max()) if x.size else 0.0 for x in U)
    return dx / s if s > 0 else np.inf
