"""Metal that leaves the domain as gas (the absorbing lid, lid.py, and vapour, vapour.py): the one
conversion both use, so that the volume and enthalpy they book are computed the same way.

A cell's metal becomes gas at the cell's own temperature: α1 → 0 and h → ρ2C2(T − T0), the gas enthalpy
of the property tables (thermal.enthalpy_of with α' = 0). The metal volume and the enthalpy removed are
returned for the melt stage to book, so the metal volume and the energy balance still close.
"""

from __future__ import annotations

import numpy as np


def metal_to_gas(alpha: np.ndarray, T: np.ndarray, hv: np.ndarray, mask: np.ndarray, rho_c2: float, T0: float,
                 cell_volume: float) -> tuple[float, float]:
    """Turn the metal of the cells in mask (a boolean array or a view of one) into gas at their own T, in
    place: α1 → 0, h → ρ2C2(T − T0). Returns the metal volume [m³] and the enthalpy [J] removed."""
    if not mask.any():
        return 0.0, 0.0
    gas_h = rho_c2 * (T[mask] - T0)
    energy = float(np.sum(hv[mask] - gas_h)) * cell_volume
    volume = float(np.sum(alpha[mask])) * cell_volume
    hv[mask] = gas_h
    alpha[mask] = 0.0
    return volume, energy
