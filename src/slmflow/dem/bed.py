"""Building and measuring powder beds: system setup from a powder scene, random sequential insertion, static
equilibrium, packing fraction (exact slab profile along z and a voxel count in a core box)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..config import UM, US, PowderScene, PowderSettings
from ..errors import InputError
from ..materials import Material
from .contact import ContactLaw
from .psd import sample_diameters

#: Bulk packing of a loose layer used to size how much powder a run needs (the result is measured, not
#: assumed; this only decides how many particles to insert).
NOMINAL_PACKING = 0.55


def contact_law(scene: PowderSettings, mat: Material) -> ContactLaw:
    """The Hertz–Mindlin law of a powder's contact settings (a PowderScene, or a melt scene's powder section)."""
    c = scene.contact
    E = c.young_modulus_Pa if c.young_modulus_Pa is not None else mat.spec.young_modulus_Pa
    nu = mat.spec.poisson_ratio
    if E is None or nu is None:
        raise InputError(f"material {mat.spec.name!r}: young_modulus_Pa and poisson_ratio are needed by the DEM "
                         f"(add them to the material file)")
    return ContactLaw(E, nu, c.restitution, c.friction, c.rolling_friction)


def solid_density(mat: Material, T_K: float = 300.0) -> float:
    return float(mat.density(np.array([T_K]))[0])


def draw_radii(scene: PowderScene, rng: np.random.Generator, volume_m3: float) -> np.ndarray:
    """Radii [m] whose total sphere volume first exceeds volume_m3 (drawn in batches, deterministic); refused
    (InputError) when that is more particles than a run may hold (resources.check_particles)."""
    from ..resources import check_particles
    ps = scene.psd
    if ps.kind == "tabulated":
        e, f = np.asarray(ps.table_edges_um), np.asarray(ps.table_fractions)
        mean_d = float(np.sum(0.5 * (e[1:] + e[:-1]) * f) / np.sum(f))
    else:
        mean_d = ps.mean_diameter_um
    check_particles(volume_m3, mean_d * UM, "powder")
    out = np.empty(0)
    vol = 0.0
    while vol < volume_m3:
        d = sample_diameters(rng, 64, ps.kind, mean_d=ps.mean_diameter_um, sigma_ln=ps.sigma_ln,
                             d_min=ps.min_diameter_um, d_max=ps.max_diameter_um,
                             table_d=ps.table_edges_um, table_frac=ps.table_fractions) * 0.5 * UM
        v = 4.0 / 3.0 * np.pi * d ** 3
        k = int(np.searchsorted(np.cumsum(v), volume_m3 - vol)) + 1
        out = np.concatenate([out, d[:k]])
        vol += float(v[:k].sum())
    return out


@njit(cache=True)
def _rsa(radii, lo0, lo1, hi0, hi1, z0, height, seed, max_tries):
    """Random sequential addition: each sphere at a uniformly random non-overlapping spot of the box
    [lo, hi] × [z0, z0 + height] (walls included); the box grows by 10 % when max_tries fail in a row."""
    np.random.seed(seed)
    n = radii.size
    pos = np.empty((n, 3))
    H = height
    for i in range(n):
        r = radii[i]
        tries = 0
        while True:
            x = lo0 + r + np.random.random() * (hi0 - lo0 - 2 * r)
            y = lo1 + r + np.random.random() * (hi1 - lo1 - 2 * r)
            z = z0 + r + np.random.random() * max(H - 2 * r, 0.0)
            ok = True
            for j in range(i):
                dx = x - pos[j, 0]
                dy = y - pos[j, 1]
                dz = z - pos[j, 2]
                s = r + radii[j]
                if dx * dx + dy * dy + dz * dz < s * s:
                    ok = False
                    break
            if ok:
                pos[i, 0] = x
                pos[i, 1] = y
                pos[i, 2] = z
                break
            tries += 1
            if tries >= max_tries:
                H *= 1.1
                tries = 0
    return pos


#: Solid fraction of the insertion box for random sequential addition (RSA jams near 0.38; 0.25 places
#: every sphere in a few tries).
INSERT_PACKING = 0.25
INSERT_TRIES = 200


def insertion_positions(radii: np.ndarray, lo, hi, z0: float, rng: np.random.Generator) -> np.ndarray:
    """Non-overlapping centres filling x, y of [lo, hi] from height z0 up (random sequential addition)."""
    dmax = 2.0 * float(radii.max())
    if hi[0] - lo[0] < dmax or hi[1] - lo[1] < dmax:
        raise InputError(f"insertion region {1e6 * (hi[0] - lo[0]):.0f} × {1e6 * (hi[1] - lo[1]):.0f} µm is smaller "
                         f"than one particle of {1e6 * dmax:.0f} µm")
    vol = float(np.sum(4.0 / 3.0 * np.pi * radii ** 3))
    height = max(dmax, vol / (INSERT_PACKING * (hi[0] - lo[0]) * (hi[1] - lo[1])))
    seed = int(rng.integers(0, 2 ** 31 - 1))
    return _rsa(radii, lo[0], lo[1], hi[0], hi[1], z0, height, seed, INSERT_TRIES)


@njit(cache=True)
def slab_profile(z, rad, edges):
    """Solid volume of the spheres in each z slab [edges[k], edges[k+1]) (exact sphere–slab volumes)."""
    nb = edges.size - 1
    out = np.zeros(nb)
    for i in range(z.size):
        r = rad[i]
        for k in range(nb):
            a = max(edges[k], z[i] - r) - z[i]
            b = min(edges[k + 1], z[i] + r) - z[i]
            if b > a:  # ∫_a^b π (r² − u²) du
                out[k] += math.pi * (r * r * (b - a) - (b ** 3 - a ** 3) / 3.0)
    return out


@njit(cache=True)
def _voxel_count(pos, rad, lo, h, n0, n1, n2):
    inside = np.zeros((n2, n1, n0), np.bool_)
    for i in range(pos.shape[0]):
        r = rad[i]
        a0 = max(0, int((pos[i, 0] - r - lo[0]) / h))
        a1 = min(n0, int((pos[i, 0] + r - lo[0]) / h) + 1)
        b0 = max(0, int((pos[i, 1] - r - lo[1]) / h))
        b1 = min(n1, int((pos[i, 1] + r - lo[1]) / h) + 1)
        c0 = max(0, int((pos[i, 2] - r - lo[2]) / h))
        c1 = min(n2, int((pos[i, 2] + r - lo[2]) / h) + 1)
        for c in range(c0, c1):
            dz = lo[2] + (c + 0.5) * h - pos[i, 2]
            for b in range(b0, b1):
                dy = lo[1] + (b + 0.5) * h - pos[i, 1]
                for a in range(a0, a1):
                    dx = lo[0] + (a + 0.5) * h - pos[i, 0]
                    if dx * dx + dy * dy + dz * dz < r * r:
                        inside[c, b, a] = True
    return inside.sum()


def packing_in_box(pos: np.ndarray, rad: np.ndarray, lo, hi, voxel: float) -> float:
    """Solid fraction of the box [lo, hi] by voxel centres (voxel ≲ d/10: error well below 1 %)."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    n = np.maximum(1, np.floor((hi - lo) / voxel).astype(int))
    sel = np.all((pos > lo - rad[:, None]) & (pos < lo + n * voxel + rad[:, None]), axis=1)
    cnt = _voxel_count(np.ascontiguousarray(pos[sel]), rad[sel], lo, voxel, int(n[0]), int(n[1]), int(n[2]))
    return cnt / float(n.prod())


def settle_time_steps(scene: PowderScene, dt: float) -> tuple[int, int]:
    """(steps between equilibrium checks, maximum steps) for the settle section."""
    s = scene.settle
    every = max(1, int(round(s.check_every_us * US / dt)))
    return every, int(math.ceil(s.max_time_us * US / dt))
