"""Absorbing lid (config flow.lid = absorbing): metal that reaches the top layer of cells leaves the
domain, as spatter would through an open top.

The flow's box is closed (solver.py: walls on six sides), so with the default lid (`wall`) the splash a
recoil-driven depression throws up collects under the lid and the pool's size is the box's (metrics:
domain_bound). With `absorbing`, after each flow step every cell of the domain's top layer that holds metal
becomes gas at its own temperature (metal_removal.metal_to_gas), and the metal volume and enthalpy
removed are booked by the melt stage as the spatter's. The velocities are left as they are: the gas
keeps the face velocities, and the spatter's momentum leaves with its mass (the face masses follow α1).
"""

from __future__ import annotations

import numpy as np

from .metal_removal import metal_to_gas


def absorb_at_lid(alpha: np.ndarray, T: np.ndarray, hv: np.ndarray, rho_c2: float, T0: float,
                  cell_volume: float) -> tuple[float, float]:
    """Turn the metal of the top layer (arrays (z, y, x), layer z = −1) into gas, in place. Returns the metal
    volume [m³] and the enthalpy [J] taken out of the domain."""
    return metal_to_gas(alpha[-1], T[-1], hv[-1], alpha[-1] > 0.0, rho_c2, T0, cell_volume)
