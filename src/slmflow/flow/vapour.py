"""Metal hotter than config flow.vaporize_above_K is vapour: it leaves the domain.

Eq. 11's evaporation loss is the flux times the interface density |∇α'| times the weight
2Cρ_T/(C1ρ1 + C2ρ2), which puts it on the metal side of a resolved surface. A sub-cell fragment of
spatter (α1 = a ≪ 1 in a cell of gas) has density ~√3·a/Δx and weight ~2a, so its loss per unit of its
heat capacity falls like a, while the laser heats it at the rate of a surface cell: below a ≈ 0.05 no
temperature balances the two (the flux saturates near 1e11 W/m² as T → ∞), and a fragment in the beam of a
300 W track ran off the top of the property table (20 000 K, measured). Such metal is vapour: after each
flow step every cell whose metal is hotter than the limit becomes gas at its own temperature (α1 → 0,
h → ρ2C2(T − T0)), and the metal volume and enthalpy removed are returned for the melt stage to book with
the metal that left through the lid (so the balances close). The default limit, 10 000 K, is three times
the boiling point and above every peak temperature of the 300 W tracks' flow runs (≤ 6 400 K).
"""

from __future__ import annotations

import numpy as np

from .metal_removal import metal_to_gas


def vaporize_hot_metal(alpha: np.ndarray, T: np.ndarray, hv: np.ndarray, rho_c2: float, T0: float, T_vapour: float,
                       cell_volume: float) -> tuple[float, float]:
    """Turn the metal of every cell at or above T_vapour into gas, in place. Returns the metal volume [m³]
    and the enthalpy [J] removed. The whole grid is searched after every flow step, so the usual case (nothing
    that hot) returns after one pass over T (2.6 ms on 2.7 M cells, against 6.5 ms for the mask)."""
    if float(T.max()) < T_vapour:
        return 0.0, 0.0
    return metal_to_gas(alpha, T, hv, (alpha > 0.0) & (T >= T_vapour), rho_c2, T0, cell_volume)
