"""Cleanup of suspended melt after a melt (paper §2.3 and the build cycle: "a suspended-melt cleanup"):
metal not connected to the substrate or the part — spatter in flight or landed on nothing, droplets
thrown up by the recoil, balls on loose powder — is removed before the track is replaced by particles and
the next layer is spread.

Metal cells are those with α1 > laser.METAL_MIN (any real metal; the round-off residue a moving interface
leaves in the gas is below it, and the laser treats it as gas too); they are labelled in 6-connected components (scipy.ndimage.label), and a
component is part of the build when it touches the domain's bottom layer (the substrate). The others become
gas at their own temperature through the one conversion the lid and the vapour use
(flow/metal_removal.metal_to_gas), so the volume and the enthalpy removed are booked the same way.
Unmelted powder (φ_p) is not touched: a partly melted particle stuck to the track stays what it is.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from .flow.metal_removal import metal_to_gas
from .laser import METAL_MIN


@dataclass(frozen=True)
class Removed:
    """What the cleanup took out: pieces, their metal volume [m³], mass [kg], enthalpy [J], and the hottest
    of their cells [K] (above the solidus: the melt was not yet solid)."""

    count: int
    volume: float
    mass: float
    enthalpy: float
    peak_T: float


def suspended_metal(alpha: np.ndarray) -> tuple[np.ndarray, int]:
    """(mask, count): the metal cells not connected to the bottom layer, and how many pieces they form."""
    labels, n = ndimage.label(alpha > METAL_MIN)
    if n == 0:
        return np.zeros(alpha.shape, bool), 0
    attached = np.zeros(n + 1, bool)
    attached[np.unique(labels[0])] = True
    attached[0] = True                          # label 0 is the gas
    loose = ~attached[labels]
    return loose, int(n + 1 - attached.sum())


def remove_suspended(alpha: np.ndarray, T: np.ndarray, hv: np.ndarray, rho_c2: float, T0: float, cell_volume: float,
                     density_of_T) -> Removed:
    """Remove the suspended metal from α1 and the enthalpy hv in place (module docstring)."""
    mask, count = suspended_metal(alpha)
    if count == 0:
        return Removed(0, 0.0, 0.0, 0.0, float("nan"))
    mass = float(np.sum(alpha[mask] * density_of_T(T[mask]))) * cell_volume
    peak = float(T[mask].max())
    volume, energy = metal_to_gas(alpha, T, hv, mask, rho_c2, T0, cell_volume)
    return Removed(count, volume, mass, energy, peak)
