"""Heat losses at the metal–gas interface (paper Eq. 11, last three terms), each its own kernel:

    convection   h_c (T − T_ref)
    radiation    ε σ_sb (T⁴ − T_ref⁴)                       (the paper has ε = 1)
    evaporation  0.82 L_v M p0 / √(2π M R T) · exp(L_v M (T − T_LV)/(R T T_LV))

each times the interface density |∇α'| [1/m] and the weight 2Cρ_T/(C1ρ1 + C2ρ2) that puts the loss on
the metal side (Eq. 11). |∇α'| is by central differences (interface_density: jumps across the faces where α'
is not monotone); for a flat plate the weighted density sums to
exactly 1/Δx over the column (loss per unit area). The kernels loop over the interface cells only and
take the loss straight out of the enthalpy; each returns the power it removed [W]. Terms switched off in
``physics`` are not built.

The exponent is written with R·T·T_LV as in Eq. 8 (Eq. 11 as printed drops the T; VALIDATION.md).
``physics.evaporation_law: as_printed`` takes Eq. 11 as printed, exp(L_v M (T − T_LV)/(R T_LV)): its
exponent grows by L_v M/(R T_LV) per kelvin (8.0 for Ti-6Al-4V), so the loss pins the surface within a
kelvin or two of T_LV whatever the laser brings. An explicit step of so stiff a term diverges (the loss of
one step would exceed the cell's enthalpy many times over), so that kernel solves each interface cell's
backward-Euler balance h(T*) = h − Δt·q(T*) by bisection on the cell's own enthalpy table.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .config import Scene
from .materials import R_GAS, SIGMA_SB, Material, PropertyTables
from .thermal import invert_enthalpy, lerp


@njit(cache=True, parallel=True)
def _face_jump_density(alpha, inv_2dx, mag):
    """mag = |∇α'| from the mean absolute face jumps per axis (interface_density), one pass."""
    nz, ny, nx = alpha.shape
    for z in prange(nz):
        for y in range(ny):
            for x in range(nx):
                c = alpha[z, y, x]
                gz = (abs(alpha[z + 1, y, x] - c) if z + 1 < nz else 0.0) + (abs(c - alpha[z - 1, y, x]) if z > 0 else 0.0)
                gy = (abs(alpha[z, y + 1, x] - c) if y + 1 < ny else 0.0) + (abs(c - alpha[z, y - 1, x]) if y > 0 else 0.0)
                gx = (abs(alpha[z, y, x + 1] - c) if x + 1 < nx else 0.0) + (abs(c - alpha[z, y, x - 1]) if x > 0 else 0.0)
                mag[z, y, x] = math.sqrt(gz * gz + gy * gy + gx * gx) * inv_2dx


def interface_density(alpha: np.ndarray, dx: float) -> tuple[np.ndarray, np.ndarray]:
    """(flat indices, |∇α'|) of the cells where it is non-zero. Each axis contributes the mean of the
    absolute jumps of α' across the cell's two faces, (|α_{i+1} − α_i| + |α_i − α_{i−1}|)/(2Δx) (a domain
    side has no jump): where α' is monotone along the axis, that is the central difference |α_{i+1} −
    α_{i−1}|/(2Δx); where it is not, as in a one-cell fragment of spatter or a one-cell-thick sheet, the
    central difference is 0 in the metal cell and the loss would fall on the gas beside it with weight ≈ 0,
    so nothing would cool the fragment: a 300 W track's fragment in the beam reached 20 000 K (measured)."""
    mag = np.empty_like(alpha)
    _face_jump_density(np.ascontiguousarray(alpha, dtype=np.float64), 0.5 / dx, mag)
    idx = np.flatnonzero(mag.ravel() > 0)
    return idx, mag.ravel()[idx].copy()


@njit(cache=True)
def _weight(ak, Ti, c1, c2, T0, inv_dT):
    c1i = lerp(c1, Ti, T0, inv_dT)
    return 2.0 * (ak * c1i + (1.0 - ak) * c2) / (c1i + c2)


@njit(cache=True)
def convection_loss(idx, grad, a, T, hv, dt, hc, Tref, c1, c2, T0, inv_dT, vol):
    hf, af, Tf = hv.ravel(), a.ravel(), T.ravel()
    P = 0.0
    for n in range(idx.size):
        c = idx[n]
        q = grad[n] * _weight(af[c], Tf[c], c1, c2, T0, inv_dT) * hc * (Tf[c] - Tref)
        hf[c] -= dt * q
        P += q * vol
    return P


@njit(cache=True)
def radiation_loss(idx, grad, a, T, hv, dt, eps_sb, Tref, c1, c2, T0, inv_dT, vol):
    hf, af, Tf = hv.ravel(), a.ravel(), T.ravel()
    P = 0.0
    Tr4 = Tref ** 4
    for n in range(idx.size):
        c = idx[n]
        q = grad[n] * _weight(af[c], Tf[c], c1, c2, T0, inv_dT) * eps_sb * (Tf[c] ** 4 - Tr4)
        hf[c] -= dt * q
        P += q * vol
    return P


#: The factor of Eq. 11's evaporation flux (the paper's 0.82, after its ref. [52]) [-].
EVAPORATION_FACTOR = 0.82


@njit(cache=True, inline="always")
def _evaporation_prefactor(LvM, p0, M, Ti):
    """0.82 L_v M p0 / √(2π M R T) of Eq. 11 [W/m²], the flux before its exponential."""
    return EVAPORATION_FACTOR * LvM * p0 / math.sqrt(2.0 * math.pi * M * R_GAS * Ti)


@njit(cache=True)
def evaporation_loss(idx, grad, a, T, hv, dt, LvM, p0, M, Tlv, c1, c2, T0, inv_dT, vol):
    hf, af, Tf = hv.ravel(), a.ravel(), T.ravel()
    P = 0.0
    for n in range(idx.size):
        c = idx[n]
        Ti = Tf[c]
        flux = _evaporation_prefactor(LvM, p0, M, Ti) * math.exp(LvM * (Ti - Tlv) / (R_GAS * Ti * Tlv))
        q = grad[n] * _weight(af[c], Ti, c1, c2, T0, inv_dT) * flux
        hf[c] -= dt * q
        P += q * vol
    return P


#: Bisection halvings of the implicit as-printed evaporation: a 10⁴ K bracket to below 1e-10 K.
_BISECT = 48


@njit(cache=True)
def evaporation_loss_as_printed(idx, grad, a, T, hv, dt, LvM, p0, M, Tlv, c1, c2, T0, inv_dT, vol, h1):
    """Eq. 11's evaporation with its exponent as printed, L_v M (T − T_LV)/(R T_LV), backward Euler per cell.

    With the prefactor and the weight at Tⁿ, the loss is q(T*) = G·e^{β(T* − T_LV)}, β = L_v M/(R T_LV),
    and the cell's enthalpy after it is h(T*) = h − Δt·q(T*) on the cell's table (α' fixed). The left side
    rises with T* and the right side falls, so the root is unique: bisection between the table's bottom and
    the temperature of h with no loss. exp overflows to inf above ~88 K over T_LV, which reads as 'too hot'."""
    hf, af, Tf = hv.ravel(), a.ravel(), T.ravel()
    P = 0.0
    dT = 1.0 / inv_dT
    beta = LvM / (R_GAS * Tlv)
    for n in range(idx.size):
        c = idx[n]
        Ti, ak, hc = Tf[c], af[c], hf[c]
        G = grad[n] * _weight(ak, Ti, c1, c2, T0, inv_dT) * _evaporation_prefactor(LvM, p0, M, Ti)
        hi = invert_enthalpy(hc, ak, Ti, h1, c2, T0, dT)
        if not hi == hi:          # off the table: the guard of the conduction step reports it
            continue
        lo = T0
        for _ in range(_BISECT):
            mid = 0.5 * (lo + hi)
            if ak * lerp(h1, mid, T0, inv_dT) + (1.0 - ak) * c2 * (mid - T0) + dt * G * math.exp(beta * (mid - Tlv)) > hc:
                hi = mid
            else:
                lo = mid
        loss = dt * G * math.exp(beta * (lo - Tlv))
        hf[c] = hc - loss
        P += loss / dt * vol
    return P


class SurfaceLosses:
    """The active loss terms of a scene, over the interface of a fixed α'."""

    def __init__(self, scene: Scene, material: Material, tables: PropertyTables, alpha: np.ndarray, dx: float):
        self.idx, self.grad = interface_density(alpha, dx)
        self.alpha = alpha
        self.dx = dx
        self.vol = dx ** 3
        s, env, ph, tb = material.spec, scene.environment, scene.physics, tables
        common = (tb.c1, tb.rho_c2, tb.T0, 1.0 / tb.dT, self.vol)
        self.terms: list[tuple[str, object, tuple]] = []
        if ph.convection:
            self.terms.append(("convection", convection_loss, (s.convection_W_per_m2_K, env.ambient_K) + common))
        if ph.radiation:
            self.terms.append(("radiation", radiation_loss, (s.emissivity * SIGMA_SB, env.ambient_K) + common))
        if ph.evaporation:
            LvM = s.latent_vaporization_J_per_kg * s.molar_mass_kg_per_mol
            args = (LvM, env.pressure_Pa, s.molar_mass_kg_per_mol, s.boiling_K) + common
            if ph.evaporation_law == "as_printed":
                self.terms.append(("evaporation", evaporation_loss_as_printed, args + (tb.h1,)))
            else:
                self.terms.append(("evaporation", evaporation_loss, args))

    def update(self, alpha: np.ndarray) -> None:
        """Follow a moved interface (the flow changed α')."""
        self.idx, self.grad = interface_density(alpha, self.dx)
        self.alpha = alpha

    @property
    def names(self) -> list[str]:
        return [n for n, _, _ in self.terms]

    def apply(self, T: np.ndarray, hv: np.ndarray, dt: float) -> dict[str, float]:
        """Remove dt × each active loss from h; returns the power of each term [W]."""
        return {name: kern(self.idx, self.grad, self.alpha, T, hv, dt, *args) for name, kern, args in self.terms}
