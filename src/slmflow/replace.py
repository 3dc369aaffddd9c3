"""Replacing the solidified track by fixed particles of grid size (paper §2.3, the build cycle), so that the
next layer's powder lands on the real track.

Only where powder can touch: a cell of the part (α1 ≥ ½ after the cleanup) becomes a fixed sphere of
diameter Δx at its centre when it lies above the plate's top (the DEM's floor is the plate plane, so the
part below it needs no particles) and has a face neighbour that is open gas (α1 + φ_p < ½): the exposed
surface of the track, not its inside. Unmelted powder (partly melted particles stuck to the track among it)
stays what it is and is carried over; melted particles are gone (they are in the part). A carried particle
that overlaps the part's stand-ins is fused to the track (sintered where the melt touched it): it is fixed
for the next spreading, as the track is, instead of being shot out of the overlap by the contact law.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage
from scipy.spatial import cKDTree

from .diagnostics import METAL_THRESHOLD as SOLID_FRACTION    # metal of the part at α1 ≥ ½, open gas at α1 + φ_p < ½


def exposed_part_cells(alpha: np.ndarray, phi: np.ndarray, k_floor: int) -> np.ndarray:
    """Mask (z, y, x) of the part's cells at z index ≥ k_floor with an open-gas face neighbour (the domain's
    sides and bottom are not open; its top is)."""
    part = alpha >= SOLID_FRACTION
    gas = np.concatenate([(alpha + phi) < SOLID_FRACTION, np.ones((1,) + alpha.shape[1:], bool)])  # + the gas above the lid
    faces = ndimage.generate_binary_structure(3, 1)
    open_nb = ndimage.binary_dilation(gas, structure=faces)[:-1]
    mask = part & open_nb
    mask[:k_floor] = False
    return mask


def grid_particles(mask: np.ndarray, dx: float) -> tuple[np.ndarray, np.ndarray]:
    """(positions (n, 3) [m], radii (n,)) of one sphere of diameter dx at the centre of every cell in mask."""
    k, j, i = np.nonzero(mask)
    pos = np.stack([(i + 0.5) * dx, (j + 0.5) * dx, (k + 0.5) * dx], axis=1)
    return pos, np.full(k.size, 0.5 * dx)


def fused_to_part(pos: np.ndarray, rad: np.ndarray, part_pos: np.ndarray, part_radius: float) -> np.ndarray:
    """Mask of the particles (pos, rad) that overlap any of the part's stand-ins (centres part_pos, all of
    radius part_radius, as grid_particles makes them)."""
    if rad.size == 0 or part_pos.shape[0] == 0:
        return np.zeros(rad.size, bool)
    d, _ = cKDTree(part_pos).query(pos)
    return d < rad + part_radius
