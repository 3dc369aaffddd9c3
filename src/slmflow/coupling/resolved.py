"""Powder particles in the melt grid: the fictitious domain of the resolved CFD–DEM (paper §2.2–2.3).

Each particle of the bed that lies wholly inside the melt grid is voxelised: the volume fraction f_pc of
every cell c it covers (the paper's 1 − ε_p, per particle). The cells' sum over particles is the
**particle fraction** φ_p = 1 − ε_p (stored as ``particle_fraction``: 1 inside a particle, 0 in gas or melt),
and the metal the energy equation sees is α' = α1 + φ_p (Eq. 7, 11–12; α1 is melt and bulk metal). So a
particle is metal in the energy equation — it has a resolved temperature field over its cells, not one
temperature — and the laser's Beer–Lambert sum runs down each column through powder and melt alike.

Voxelisation. A cell wholly inside the sphere counts 1, one wholly outside 0; a cut cell counts the share
of its VOXEL_SUBSAMPLES³ sub-cell centres inside the sphere (midpoint rule, converging as 1/n per cell and
much faster for the sum: over random centres the volume is within 0.14 / 0.05 / 0.05 % of 4/3 πr³ at D = 6 /
9 / 12 Δx, against the 0.5 % asked; DESIGN.md names the exact sphere–cube intersection of Strobl et al. 2016 as the alternative).
The per-particle cell lists (CSR: offsets, flat cell indices, fractions) are kept, so a particle's cells are
read without a search and a particle is removed by subtracting exactly what it added.
Where particles overlap each other or the plate (DEM contacts), their fractions are trimmed so that
α1 + φ_p ≤ 1.

Melting (steps 2–3 of §2.3). A particle whose cells reach the melting criterion is removed from the powder
and becomes melt: α1 gains its fractions and φ_p loses them, cell by cell, so α' — and with it the
enthalpy, the temperature and the metal volume — is unchanged by the conversion (energy and volume closed
to round-off). The criterion (config powder.melting): the paper's, any of its cells above the liquidus
(§2.2), or a volume fraction of the particle above the solidus.

The particles do not move in this version (no fluid force of Eq. 5, no DEM sub-cycling): with physics.flow
they are resting obstacles to the melt (coupling/penalization.py). The flow can then fill a cell a
particle partly covers (α1 + φ_p > 1); the energy sees min(1, α1 + φ_p) there, and a conversion adds α1
only up to 1 and books the rest (``powder_overlap_volume``), the one place the metal volume is not closed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from ..dem.engine import Particles
from ..grid import Grid

#: Sub-cell samples per cell edge in a cell the sphere's surface cuts (max volume error 0.05 % at D = 9Δx).
VOXEL_SUBSAMPLES = 8

#: |φ_p| left in a cell after its particles are converted, below which it is round-off of the sum and set to 0.
PHI_ROUNDOFF = 1e-12

#: Particle states (the ``particle_state`` variable of melt.nc).
POWDER, MELTED, OUTSIDE, EJECTED = 0, 1, 2, 3
STATE_NAMES = {POWDER: "powder", MELTED: "melted", OUTSIDE: "outside the melt grid",
               EJECTED: "ejected: moved out of the melt grid"}


@njit(cache=True, inline="always")
def _span(c, r, dx, n):
    """First and last cell index along an axis that the interval [c − r, c + r] touches, clipped."""
    lo = max(int(math.floor((c - r) / dx)), 0)
    hi = min(int(math.floor((c + r) / dx)), n - 1)
    return lo, hi


@njit(cache=True)
def _cell_fraction(x0, y0, z0, dx, cx, cy, cz, r, nsub):
    """Volume fraction of the cube [x0, x0 + dx]×… inside the sphere (centre c, radius r)."""
    r2 = r * r
    ex = max(x0 - cx, 0.0, cx - x0 - dx)
    ey = max(y0 - cy, 0.0, cy - y0 - dx)
    ez = max(z0 - cz, 0.0, cz - z0 - dx)
    if ex * ex + ey * ey + ez * ez >= r2:
        return 0.0
    fx = max(abs(x0 - cx), abs(x0 + dx - cx))
    fy = max(abs(y0 - cy), abs(y0 + dx - cy))
    fz = max(abs(z0 - cz), abs(z0 + dx - cz))
    if fx * fx + fy * fy + fz * fz <= r2:
        return 1.0
    hs = dx / nsub
    c = 0
    for a in range(nsub):
        zz = z0 + (a + 0.5) * hs - cz
        for b in range(nsub):
            yy = y0 + (b + 0.5) * hs - cy
            for e in range(nsub):
                xx = x0 + (e + 0.5) * hs - cx
                if xx * xx + yy * yy + zz * zz <= r2:
                    c += 1
    return c / nsub ** 3


@njit(cache=True)
def voxelise(pos, rad, members, dx, nz, ny, nx, nsub):
    """Cell lists of the spheres `members` (indices into pos, rad): (offsets, cells, fractions) in CSR form,
    particle members[i] covering cells[offsets[i]:offsets[i + 1]] (flat indices into (nz, ny, nx)) with
    the volume fractions fractions[…] > 0."""
    m = members.size
    counts = np.zeros(m, np.int64)
    for i in range(m):                   # pass 1: how many cells each bounding box holds
        p = members[i]
        x0, x1 = _span(pos[p, 0], rad[p], dx, nx)
        y0, y1 = _span(pos[p, 1], rad[p], dx, ny)
        z0, z1 = _span(pos[p, 2], rad[p], dx, nz)
        counts[i] = max(x1 - x0 + 1, 0) * max(y1 - y0 + 1, 0) * max(z1 - z0 + 1, 0)
    offsets = np.zeros(m + 1, np.int64)
    cells = np.empty(counts.sum(), np.int64)
    fracs = np.empty(counts.sum())
    n = 0
    for i in range(m):                   # pass 2: the cells with a non-zero fraction
        p = members[i]
        cx, cy, cz, r = pos[p, 0], pos[p, 1], pos[p, 2], rad[p]
        x0, x1 = _span(cx, r, dx, nx)
        y0, y1 = _span(cy, r, dx, ny)
        z0, z1 = _span(cz, r, dx, nz)
        for k in range(z0, z1 + 1):
            for j in range(y0, y1 + 1):
                for l in range(x0, x1 + 1):
                    f = _cell_fraction(l * dx, j * dx, k * dx, dx, cx, cy, cz, r, nsub)
                    if f > 0.0:
                        cells[n] = (k * ny + j) * nx + l
                        fracs[n] = f
                        n += 1
        offsets[i + 1] = n
    return offsets, cells[:n].copy(), fracs[:n].copy()


@njit(cache=True)
def trim_to_room(cells, fracs, alpha, phi):
    """Scale every particle's fraction in a cell where α1 + φ_p > 1 (touching particles overlap a little, and
    so does a particle resting on the plate) by (1 − α1)/φ_p, so that α1 + φ_p ≤ 1 and a converted particle
    cannot push α1 above 1; φ_p is summed from the trimmed fractions (flat fields). Returns the volume trimmed [cells]."""
    phi[:] = 0.0
    for q in range(cells.size):
        phi[cells[q]] += fracs[q]
    scale = np.ones(phi.size)
    for c in range(phi.size):
        if phi[c] > 0.0 and alpha[c] + phi[c] > 1.0:
            scale[c] = max(1.0 - alpha[c], 0.0) / phi[c]
    trimmed = 0.0
    phi[:] = 0.0
    for q in range(cells.size):
        c = cells[q]
        f = fracs[q] * scale[c]
        trimmed += fracs[q] - f
        fracs[q] = f
        phi[c] += f
    return trimmed


@njit(cache=True)
def heat_state(offsets, cells, fracs, live, T, Ts, Tl, above_solidus, any_liquid):
    """Per particle i with live[i]: the volume fraction of it above the solidus (into above_solidus[i]) and
    whether any of its cells is above the liquidus (into any_liquid[i]); T is the flat temperature."""
    for i in range(offsets.size - 1):
        if not live[i]:
            continue
        v = 0.0
        hot = 0.0
        liquid = False
        for q in range(offsets[i], offsets[i + 1]):
            f = fracs[q]
            t = T[cells[q]]
            v += f
            if t > Ts:
                hot += f
            if t > Tl:
                liquid = True
        above_solidus[i] = hot / v if v > 0.0 else 0.0
        any_liquid[i] = liquid


@njit(cache=True)
def convert(offsets, cells, fracs, which, alpha, phi):
    """Particles `which` become melt: α1 gains each cell's fraction, φ_p loses it (flat fields); φ_p's
    round-off residue below PHI_ROUNDOFF is set to zero. Where the flow has filled a cell the particle partly
    covers (α1 + φ_p > 1), α1 gains only up to 1. Returns the metal volume moved and the part of it
    dropped so [cells]."""
    moved = 0.0
    dropped = 0.0
    for i in which:
        for q in range(offsets[i], offsets[i + 1]):
            c = cells[q]
            f = fracs[q]
            add = min(f, max(1.0 - alpha[c], 0.0))
            alpha[c] += add
            phi[c] -= f
            if abs(phi[c]) < PHI_ROUNDOFF:
                phi[c] = 0.0
            moved += f
            dropped += f - add
    return moved, dropped


@dataclass(frozen=True)
class MeltingCriterion:
    """When a particle becomes melt: ``any_cell_liquidus`` (the paper, §2.2) or ``solidus_volume_fraction``
    (at least `fraction` of its volume above the solidus)."""

    kind: str
    fraction: float
    solidus_K: float
    liquidus_K: float


class PowderInGrid:
    """The bed's particles on the melt grid: which take part, their cells, φ_p, and their melting record.
    `alpha` is the grid's α1 before the particles come in (the plate): the particles are trimmed to the room
    it leaves (trim_to_room; the volume trimmed is ``trimmed_volume``).

    Particles are in the melt grid's coordinates (the bed's own, shifted in z so the substrate tops meet:
    io/particles.bed_in_grid). A particle takes part when its whole sphere lies inside the grid; the others
    are ``outside`` and carried through unchanged.
    """

    def __init__(self, particles: Particles, grid: Grid, criterion: MeltingCriterion, alpha: np.ndarray):
        self.p = particles
        self.grid = grid
        self.criterion = criterion
        pos, r = particles.pos, particles.rad
        Lx, Ly, Lz = grid.size
        inside = ((pos[:, 0] - r >= 0) & (pos[:, 0] + r <= Lx) & (pos[:, 1] - r >= 0) & (pos[:, 1] + r <= Ly)
                  & (pos[:, 2] - r >= 0) & (pos[:, 2] + r <= Lz))
        self.members = np.flatnonzero(inside).astype(np.int64)
        self.offsets, self.cells, self.fracs = voxelise(pos, r, self.members, grid.dx, grid.nz, grid.ny, grid.nx,
                                                        VOXEL_SUBSAMPLES)
        n = particles.n
        self.state = np.full(n, OUTSIDE, np.int8)
        self.state[self.members] = POWDER
        self.melt_time = np.full(n, np.nan)                # when it became melt [s]
        self.solidus_fraction_peak = np.zeros(n)          # highest volume fraction above the solidus reached
        self.phi = np.zeros(grid.shape)
        self.trimmed_volume = trim_to_room(self.cells, self.fracs, alpha.reshape(-1), self.phi.reshape(-1)) * grid.cell_volume
        self._above = np.zeros(self.members.size)
        self._liquid = np.zeros(self.members.size, np.bool_)

    # --- what the particles hold -----------------------------------------------------------------
    @property
    def live(self) -> np.ndarray:
        """Members still powder (bool per member)."""
        return self.state[self.members] == POWDER

    def counts(self) -> dict[str, int]:
        return {name: int(np.count_nonzero(self.state == s)) for s, name in
                ((POWDER, "powder"), (MELTED, "melted"), (OUTSIDE, "outside"))}

    # --- a step -------------------------------------------------------------------------------------
    def melt(self, T: np.ndarray, alpha: np.ndarray, time: float) -> tuple[float, float]:
        """Record the particles' heating at T and turn those that meet the criterion into melt (α1 gains,
        φ_p loses, in place). Returns the metal volume converted and the part of it dropped where the flow
        had filled the cells already [m³] (convert)."""
        live = self.live
        if not live.any():
            return 0.0, 0.0
        c = self.criterion
        heat_state(self.offsets, self.cells, self.fracs, live, T.reshape(-1), c.solidus_K, c.liquidus_K,
                   self._above, self._liquid)
        idx = self.members[live]
        self.solidus_fraction_peak[idx] = np.maximum(self.solidus_fraction_peak[idx], self._above[live])
        if c.kind == "any_cell_liquidus":
            go = live & self._liquid
        else:
            go = live & (self._above >= c.fraction)
        which = np.flatnonzero(go).astype(np.int64)
        if which.size == 0:
            return 0.0, 0.0
        moved, dropped = convert(self.offsets, self.cells, self.fracs, which, alpha.reshape(-1), self.phi.reshape(-1))
        self.state[self.members[which]] = MELTED
        self.melt_time[self.members[which]] = time
        return moved * self.grid.cell_volume, dropped * self.grid.cell_volume
