"""Walls of the DEM scene: infinite planes (substrate, container sides) and the roller, a cylinder with
its axis along y that translates in x and spins about its axis (paper §3.1: radius 1000 µm, length
500 µm across the bed). A wall acts on a particle through the same Hertz–Mindlin law as a particle of
infinite mass and radius (R* = r for a plane, R* = rRc/(r + Rc) for the roller); fixed particles (a
solidified track) are walls too but live in the particle arrays (see engine.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Roller:
    """Cylinder, axis ∥ y through (x_m, z_m), spanning y ∈ [y0_m, y1_m]; moves with vx [m/s] and spins
    with omega_y [rad/s], right-handed about +y. The surface velocity at the roller's lowest point is
    vx − ω_y·R along x: ω_y = vx/R is rolling without slip on the bed, ω_y < 0 counter-rotation
    (the lowest point moves forward faster than the axis)."""

    x_m: float
    z_m: float
    radius_m: float
    y0_m: float
    y1_m: float
    vx_m_per_s: float
    omega_y: float

    def as_array(self) -> np.ndarray:
        """(x, z, R, y0, y1, vx, ω_y, 1) for the kernel; active flag last."""
        return np.array([self.x_m, self.z_m, self.radius_m, self.y0_m, self.y1_m, self.vx_m_per_s, self.omega_y, 1.0])


NO_ROLLER = np.zeros(8)


def plane(point, inward_normal, z_min: float = -np.inf, z_max: float = np.inf) -> np.ndarray:
    """One plane wall: (px, py, pz, nx, ny, nz, z_min, z_max), the normal pointing into the region the
    particles fill; it acts only on particles whose centre height is within [z_min, z_max] (a container
    wall that ends at the build height, a feed-box wall above the bed)."""
    n = np.asarray(inward_normal, float)
    return np.concatenate([np.asarray(point, float), n / np.linalg.norm(n), [z_min, z_max]])


def box_planes(lo, hi, *, x_high_top: float = np.inf) -> np.ndarray:
    """Planes of an axis-aligned box [lo, hi]: bottom z = lo_z and the four sides; the side x = hi ends at
    height x_high_top (the container wall of the build area; above it powder overflows)."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    return np.array([plane(lo, (0, 0, 1)), plane(lo, (1, 0, 0)), plane(lo, (0, 1, 0)), plane(hi, (0, -1, 0)),
                     plane(hi, (-1, 0, 0), z_max=x_high_top)])
