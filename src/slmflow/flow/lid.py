"""Absorbing lid (config flow.lid = absorbing): metal that reaches the top layer of cells leaves the
domain, as spatter would through an open top.

The flow's box is closed (solver.py: walls on six sides), so with the default lid (`wall`) the splash a
recoil-driven depression throws up collects under the lid and the pool's size is the box's (metrics:
domain_bound). With `absorbing`, after each flow step every cell of the domain's top layer that holds metal
becomes gas at its own temperature: α1 → 0 and h → ρ2C2(T − T0), the gas enthalpy of the property tables
(thermal.enthalpy_of with α' = 0). The metal volume and the enthalpy removed are returned so that the melt
stage books them (the spatter's volume and energy), and the metal volume and the energy balance still
close. The velocities are left as they are: the gas keeps the face velocities, and the spatter's momentum
leaves with its mass (the face masses follow α1).
"""

from __future__ import annotations

import numpy as np


def metal_to_gas(alpha: np.ndarray, T: np.ndarray, h: np.ndarray, mask: np.ndarray, rho_c2: float, T0: float,
                 cell_volume: float) -> tuple[float, float]:
    """Turn the metal of the cells in mask (a boolean array or a view of one) into gas at their own T, in
    place: α1 → 0, h → ρ2C2(T − T0). Returns the metal volume [m³] and the enthalpy [J] removed."""
    if not mask.any():
        return 0.0, 0.0
    gas_h = rho_c2 * (T[mask] - T0)
    energy = float(np.sum(h[mask] - gas_h)) * cell_volume
    volume = float(np.sum(alpha[mask])) * cell_volume
    h[mask] = gas_h
    alpha[mask] = 0.0
    return volume, energy


def absorb_at_lid(alpha: np.ndarray, T: np.ndarray, h: np.ndarray, rho_c2: float, T0: float,
                  cell_volume: float) -> tuple[float, float]:
    """Turn the metal of the top layer (arrays (z, y, x), layer z = −1) into gas, in place. Returns the metal
    volume [m³] and the enthalpy [J] taken out of the domain."""
    return metal_to_gas(alpha[-1], T[-1], h[-1], alpha[-1] > 0.0, rho_c2, T0, cell_volume)
