"""Energy equation of the melting stage (paper Eq. 11), the terms that need no flow: conduction with
T-dependent k, latent heat of fusion through α_m, and (in surface_losses.py) convection, radiation and
evaporation; the laser source S1 is in laser.py.

Formulation. The state is the volumetric enthalpy h [J/m³] of each cell,

    h(T, α') = α'·h1(T) + (1 − α')·ρ2C2·(T − T_min),   h1(T) = ∫ρ1C1 dT + ρ1(T_mid)·L_f·α_m(T)/α1,

which is Eq. 11's ∂(CρT)/∂t + L_f ∂(ρα_m)/∂t with the mixture rules of Eq. 7 written as a conserved
quantity (see materials.PropertyTables). Forward Euler in finite volumes,

    h_i^{n+1} = h_i^n + Δt [ Σ_faces k_f (T_j − T_i)/Δx² + S1_i − losses_i ],

with k_f the harmonic mean of the cell conductivities k = α'k1(T) + (1 − α')k2 (Eq. 7): the fluxes
telescope, so the stored enthalpy changes by exactly the absorbed minus the lost energy (round-off
closure, tested). T^{n+1} is recovered from h^{n+1} by inverting the tabulated h(T, α') (monotone,
piecewise linear: exact inverse). The walls are adiabatic (paper §3.1: zero gradient); cells listed in
``fixed`` keep their temperature (Dirichlet cells, used by verification cases) and the energy they take
in is booked as boundary heat.

Stable time step (this term's own limit): Δt ≤ cfl · min_i C_i Δx² / Σ_f k_f, with C_i the sensible
volumetric heat capacity (the latent part only adds capacity). The update kernel returns this bound for
the conductivities it used; the step controller applies it to the next step.

The advection term ∇·(Cρ_T u T) of Eq. 11 and the viscous dissipation are not here: with physics.flow
they move the same enthalpy with the VOF's own fluxes (flow/energy_advection.py), after this step.
"""

from __future__ import annotations

import math

import numpy as np
from numba import get_num_threads, njit, prange

from .materials import PropertyTables


@njit(cache=True, inline="always")
def lerp(table, T, T0, inv_dT):
    x = (T - T0) * inv_dT
    i = int(x)
    if i < 0:
        i = 0
    elif i > table.size - 2:
        i = table.size - 2
    f = x - i
    return table[i] + f * (table[i + 1] - table[i])


@njit(cache=True, parallel=True)
def cell_conductivity(T, a, k1, k2, T0, inv_dT, k):
    """k = α'·k1(T) + (1 − α')·k2 (Eq. 7) into the preallocated k."""
    nz, ny, nx = T.shape
    for z in prange(nz):
        for y in range(ny):
            for x in range(nx):
                ak = a[z, y, x]
                k[z, y, x] = ak * lerp(k1, T[z, y, x], T0, inv_dT) + (1.0 - ak) * k2


@njit(cache=True, inline="always")
def _face(ki, kj):
    s = ki + kj
    return 2.0 * ki * kj / s if s > 0.0 else 0.0


@njit(cache=True, parallel=True)
def stability_rate(T, a, k, c1, c2, T0, inv_dT, inv_dx2):
    """max_i Σ_f k_f / (C_i Δx²) [1/s]: the explicit conduction limit is Δt ≤ 1 / this."""
    nz, ny, nx = T.shape
    rmax = 0.0
    for z in prange(nz):
        for y in range(ny):
            for x in range(nx):
                ki = k[z, y, x]
                s = 0.0
                if x > 0:
                    s += _face(ki, k[z, y, x - 1])
                if x < nx - 1:
                    s += _face(ki, k[z, y, x + 1])
                if y > 0:
                    s += _face(ki, k[z, y - 1, x])
                if y < ny - 1:
                    s += _face(ki, k[z, y + 1, x])
                if z > 0:
                    s += _face(ki, k[z - 1, y, x])
                if z < nz - 1:
                    s += _face(ki, k[z + 1, y, x])
                ak = a[z, y, x]
                ci = ak * lerp(c1, T[z, y, x], T0, inv_dT) + (1.0 - ak) * c2
                rmax = max(rmax, s * inv_dx2 / ci)
    return rmax


@njit(cache=True, inline="always")
def invert_enthalpy(hv, ak, Tguess, h1, c2, T0, dT):
    """T with α'·h1(T) + (1 − α')·c2·(T − T0) = hv, by a walk from Tguess on the table; NaN if off-table."""
    n = h1.size
    i = int((Tguess - T0) / dT)
    if i < 0:
        i = 0
    elif i > n - 2:
        i = n - 2
    b = 1.0 - ak
    lo = ak * h1[i] + b * c2 * (i * dT)
    hi = ak * h1[i + 1] + b * c2 * ((i + 1) * dT)
    while hv < lo:
        i -= 1
        if i < 0:
            return math.nan
        hi = lo
        lo = ak * h1[i] + b * c2 * (i * dT)
    while hv > hi:
        i += 1
        if i > n - 2:
            return math.nan
        lo = hi
        hi = ak * h1[i + 1] + b * c2 * ((i + 1) * dT)
    return T0 + dT * (i + (hv - lo) / (hi - lo))


# Fast-math flags for the update kernel: reassociation, reciprocal and contraction let LLVM vectorise the
# stencil rows; 'nnan'/'ninf' are deliberately left out so the NaN guard below is not optimised away.
# error_model="numpy" drops Python's ZeroDivisionError branch from every division (the denominators are
# positive by construction), which is what lets the rows vectorise at all.
_FAST = {"nsz", "arcp", "contract", "afn", "reassoc"}
_KERNEL = dict(cache=True, fastmath=_FAST, error_model="numpy")


@njit(cache=True, inline="always", fastmath=_FAST, error_model="numpy")
def _harmonic(ki, kj):
    return 2.0 * ki * kj / (ki + kj)


@njit(cache=True, inline="always")
def _read_brackets(idx, ta, tb, al, au, bl, bu):
    """al, au = ta[idx], ta[idx + 1] and bl, bu = tb[idx], tb[idx + 1]: the table values at both ends of each
    cell's bracket. A row whose cells share one bracket (a cold row at the initial temperature) broadcasts
    them instead of gathering per cell; the equality test is an integer min/max, which vectorises."""
    lo = idx[0]
    hi = idx[0]
    for x in range(idx.size):
        lo = min(lo, idx[x])
        hi = max(hi, idx[x])
    if lo == hi:
        al[:], au[:], bl[:], bu[:] = ta[lo], ta[lo + 1], tb[lo], tb[lo + 1]
        return
    for x in range(idx.size):
        i = idx[x]
        al[x], au[x] = ta[i], ta[i + 1]
        bl[x], bu[x] = tb[i], tb[i + 1]


@njit(parallel=True, **_KERNEL)
def conduct_update(hv, T, k, a, dt, inv_dx2, h1, c1, k1, c2, k2, T0, dT, blocks):
    """One explicit conduction step of Eq. 11 on enthalpy, all in place: h += Δt·(Σ fluxes), then
    T = T(h) and k = k(T) overwrite the old fields.

    Returns (rate, bad): rate = max_i Σ_f k_f/(C_i Δx²) for the k used here (the next step's limit);
    bad = number of cells whose new temperature is not finite or off the property table (those keep
    their old T and k).

    The domain is cut into `blocks` (the thread count) slabs of y rows, run in parallel; each slab walks its
    rows plane by plane and computes every face conductivity once: x faces per row, the y face above a row
    kept for the next row, the z face above a row kept for the same row of the next plane (walls are zero
    faces: adiabatic). Slabs in y, not z, give every thread the same mix of metal and gas planes. A face's
    flux enters its two cells with opposite signs, so the fluxes telescope.

    In place, without a second T and k: the only old values a row needs after they are overwritten are
    the row below's T (kept from the previous row) and the plane below's T (kept per row of the slab,
    like the z faces); the conductivities of both are already in the kept faces. A slab's edge rows read
    the neighbouring slab's rows, which are copied before the parallel walk. This saves the write-allocate
    reads of two output arrays: 7 arrays of traffic per cell (read h, T, k, α'; write h, T, k) instead of 9.

    Then, per row, the stability rate from C(T_old), and the inversion of the tabulated h(T, α'): the new
    enthalpy (conduction here, plus the laser and losses applied before this kernel) is placed on the line
    of T_old's table bracket, which names the new bracket, and inverted exactly on that one (table reads,
    then vectorised arithmetic); the few cells whose slope changes on the way (the edges of the latent
    range) take the table walk (invert_enthalpy). Rows with no metal (pure gas: h = c2 (T − T0), constant
    k2) need no table. Conductivities are positive (materials.py), so the harmonic mean needs no zero guard.
    """
    nz, ny, nx = hv.shape
    inv_dT = 1.0 / dT
    n = h1.size
    T_top = T0 + dT * (n - 1)
    top = n - 2.0  # the last bracket
    c = dt * inv_dx2
    nblock = max(1, min(ny, blocks))
    rate_bits = np.zeros(nblock, np.int64)  # per-block results, reduced after the parallel loop
    bad = np.zeros(nblock, np.int64)
    # the old T and k of each slab's edge neighbours: [block, 0] the row below y0, [block, 1] the row above
    # y1 - 1 (unused at the domain's walls)
    edge_T = np.zeros((nblock, 2, nz, nx))
    edge_k = np.ones((nblock, 2, nz, nx))
    for blk in prange(nblock):
        y0 = blk * ny // nblock
        y1 = (blk + 1) * ny // nblock
        if y0 > 0:
            edge_T[blk, 0] = T[:, y0 - 1]
            edge_k[blk, 0] = k[:, y0 - 1]
        if y1 < ny:
            edge_T[blk, 1] = T[:, y1]
            edge_k[blk, 1] = k[:, y1]
    for blk in prange(nblock):
        y0 = blk * ny // nblock
        y1 = (blk + 1) * ny // nblock
        gz = np.zeros((y1 - y0, nx))  # conductivity of the z face below each cell of the block's plane
        Tz = np.zeros((y1 - y0, nx))  # old T of the plane below (read where gz is a wall only as 0·ΔT)
        gy = np.empty(nx)             # conductivity of the y face below each cell of the current row
        Ty = np.empty(nx)             # old T of the row below
        gx = np.zeros(nx + 1)         # x faces of the row; gx[0] = gx[nx] = 0 are the walls
        Tp = np.empty(nx + 2)         # the row's old T with a copied ghost at each end
        kp = np.empty(nx)             # the row's old k
        s_row = np.empty(nx)
        s_bits = s_row.view(np.int64)  # positive doubles order as their bit patterns: an integer max vectorises
        idx = np.empty(nx, np.int64)
        hl, hu = np.empty(nx), np.empty(nx)
        cl, cu = np.empty(nx), np.empty(nx)
        kl, ku = np.empty(nx), np.empty(nx)
        slow = np.empty(nx, np.int64)
        rb = 0
        nbad = 0
        for z in range(nz):
            wzp = 1.0 if z < nz - 1 else 0.0
            zp = min(z + 1, nz - 1)
            if y0 > 0:
                ke, Te = edge_k[blk, 0, z], edge_T[blk, 0, z]
                for x in range(nx):
                    gy[x] = _harmonic(ke[x], k[z, y0, x])
                    Ty[x] = Te[x]
            else:
                gy[:] = 0.0
                Ty[:] = 0.0
            for y in range(y0, y1):
                wyp = 1.0 if y < ny - 1 else 0.0
                Tr, kr, hr, ar = T[z, y], k[z, y], hv[z, y], a[z, y]
                if y == y1 - 1 and y1 < ny:
                    Typ, kyp = edge_T[blk, 1, z], edge_k[blk, 1, z]
                else:
                    yp = min(y + 1, ny - 1)
                    Typ, kyp = T[z, yp], k[z, yp]
                Tzp, kzp = T[zp, y], k[zp, y]
                gzr, Tzr = gz[y - y0], Tz[y - y0]
                for x in range(nx - 1):
                    gx[x + 1] = _harmonic(kr[x], kr[x + 1])
                Tp[0] = Tr[0]
                Tp[nx + 1] = Tr[nx - 1]
                for x in range(nx):
                    Tp[x + 1] = Tr[x]
                    kp[x] = kr[x]
                for x in range(nx):
                    Ti = Tp[x + 1]
                    ki = kp[x]
                    f1 = gx[x]
                    f2 = gx[x + 1]
                    f3 = gy[x]
                    f4 = wyp * _harmonic(ki, kyp[x])
                    f5 = gzr[x]
                    f6 = wzp * _harmonic(ki, kzp[x])
                    q = (f1 * (Tp[x] - Ti) + f2 * (Tp[x + 2] - Ti) + f3 * (Ty[x] - Ti) + f4 * (Typ[x] - Ti)
                         + f5 * (Tzr[x] - Ti) + f6 * (Tzp[x] - Ti))
                    s_row[x] = f1 + f2 + f3 + f4 + f5 + f6
                    hr[x] += c * q
                    gy[x] = f4
                    gzr[x] = f6
                    Ty[x] = Ti
                    Tzr[x] = Ti
                metal = 0.0
                for x in range(nx):
                    metal += ar[x]
                if metal == 0.0:  # pure gas: h = c2 (T − T0), k = k2
                    for x in range(nx):
                        Tn = T0 + hr[x] / c2
                        s_row[x] = s_row[x] / c2
                        slow[x] = 0 if (Tn >= T0) & (Tn <= T_top) else 1
                        Tr[x] = Tn
                        kr[x] = k2
                else:
                    for x in range(nx):
                        idx[x] = min(max(int((Tp[x + 1] - T0) * inv_dT), 0), n - 2)
                    _read_brackets(idx, h1, c1, hl, hu, cl, cu)
                    for x in range(nx):  # the rate from C(T_old); the new bracket by the old bracket's line
                        ak = ar[x]
                        b = 1.0 - ak
                        i = idx[x]
                        fr = (Tp[x + 1] - T0) * inv_dT - i
                        s_row[x] = s_row[x] / (ak * (cl[x] + fr * (cu[x] - cl[x])) + b * c2)
                        lo = ak * hl[x] + b * c2 * (i * dT)
                        hi = ak * hu[x] + b * c2 * ((i + 1) * dT)
                        xe = i + (hr[x] - lo) / (hi - lo)
                        xe = xe if xe >= 0.0 else 0.0  # (a NaN lands here too)
                        xe = xe if xe <= top else top
                        idx[x] = int(xe)
                    _read_brackets(idx, h1, k1, hl, hu, kl, ku)
                    for x in range(nx):
                        ak = ar[x]
                        b = 1.0 - ak
                        i = idx[x]
                        lo = ak * hl[x] + b * c2 * (i * dT)
                        hi = ak * hu[x] + b * c2 * ((i + 1) * dT)
                        t = (hr[x] - lo) / (hi - lo)
                        slow[x] = 0 if (t >= 0.0) & (t <= 1.0) else 1
                        Tr[x] = T0 + dT * (i + t)
                        kr[x] = ak * (kl[x] + t * (ku[x] - kl[x])) + b * k2
                nslow = 0
                for x in range(nx):
                    rb = max(rb, s_bits[x])
                    nslow += slow[x]
                if nslow > 0:  # left the table bracket (or not finite): walk the table
                    for x in range(nx):
                        if slow[x]:
                            Tn = invert_enthalpy(hr[x], ar[x], Tp[x + 1], h1, c2, T0, dT)
                            if not math.isfinite(Tn):
                                nbad += 1
                                Tr[x] = Tp[x + 1]
                                kr[x] = kp[x]
                                continue
                            Tr[x] = Tn
                            ak = ar[x]
                            xi = (Tn - T0) * inv_dT
                            i = min(max(int(xi), 0), n - 2)
                            kr[x] = ak * (k1[i] + (xi - i) * (k1[i + 1] - k1[i])) + (1.0 - ak) * k2
        rate_bits[blk] = rb
        bad[blk] = nbad
    return rate_bits.view(np.float64).max() * inv_dx2, bad.sum()


@njit(cache=True, parallel=True)
def enthalpy_of(T, a, h1, c2, T0, dT, hv):
    """h(T, α') into the preallocated h (same piecewise-linear table the inversion uses)."""
    nz, ny, nx = T.shape
    inv_dT = 1.0 / dT
    for z in prange(nz):
        for y in range(ny):
            for x in range(nx):
                ak = a[z, y, x]
                Ti = T[z, y, x]
                hv[z, y, x] = ak * lerp(h1, Ti, T0, inv_dT) + (1.0 - ak) * c2 * (Ti - T0)


class Conduction:
    """Conduction + latent heat (Eq. 11) on a fixed metal distribution α' (no flow yet)."""

    def __init__(self, tables: PropertyTables, dx: float, alpha: np.ndarray):
        self.tb = tables
        self.inv_dx2 = 1.0 / dx ** 2
        self.alpha = alpha
        self.k = np.empty_like(alpha)
        self.rate = math.nan

    def enthalpy(self, T: np.ndarray) -> np.ndarray:
        """h(T, α') [J/m³] from the same table the inversion uses."""
        hv = np.empty_like(T)
        tb = self.tb
        enthalpy_of(T, self.alpha, tb.h1, tb.rho_c2, tb.T0, tb.dT, hv)
        return hv

    def prepare(self, T: np.ndarray, rate: float | None = None) -> None:
        """Conductivities of T; the stability rate from T unless given (a restart passes the stored one)."""
        tb = self.tb
        cell_conductivity(T, self.alpha, tb.k1, tb.k2, tb.T0, 1.0 / tb.dT, self.k)
        if rate is None:
            rate = stability_rate(T, self.alpha, self.k, tb.c1, tb.rho_c2, tb.T0, 1.0 / tb.dT, self.inv_dx2)
        self.rate = float(rate)

    def max_dt(self) -> float:
        """This term's stable time step [s] (before the cfl factor)."""
        return 1.0 / self.rate if self.rate > 0 else math.inf

    def step(self, hv: np.ndarray, T: np.ndarray, dt: float) -> int:
        """Advance h, T and the conductivities in place by dt; returns the number of cells off the property
        table (they keep their old T)."""
        tb = self.tb
        rate, bad = conduct_update(hv, T, self.k, self.alpha, dt, self.inv_dx2, tb.h1, tb.c1, tb.k1,
                                   tb.rho_c2, tb.k2, tb.T0, tb.dT, get_num_threads())
        self.rate = rate
        return int(bad)
