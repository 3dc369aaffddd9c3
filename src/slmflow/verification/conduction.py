"""The Eagar–Tsai verification case (VALIDATION.md): the quasi-steady conduction pool of a moving Gaussian
surface source in a constant-property metal, against the Eagar–Tsai quadrature (analytic.eagar_tsai_pool).

Constant properties, no latent heat, no losses (data/const_metal.yaml beside this file, liquidus 1300 K); the laser
puts each column's power in its top metal cell (a surface flux in finite volumes). The semi-infinite body
is approximated by a box whose side and bottom walls are held at T0 (fixed_cells.py) — with adiabatic
walls a 1500×500×250 µm box would warm by ~100 K over the run. The beam travels 1200 µm, 4 pool lengths,
so the pool is steady (measured: the length changes by < 0.1 % between 800 and 1200 µm of travel).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..analytic import eagar_tsai_pool
from ..config import validate_scene
from ..diagnostics import melt_pool_size
from ..melt_model import MeltModel
from .driver import march
from .fixed_cells import FixedCells

#: The case's constants: beam radius R0 [µm], absorbed power [W], speed [m/s]; the material file's ρ, C,
#: diffusivity and the rise from T0 to its liquidus [K].
R0_UM, Q_W, V = 80.0, 30.0, 0.5
RHO, C, ALPHA, T_RISE = 4000.0, 500.0, 1e-5, 1000.0
T_LIQUIDUS = 1300.0
CONST_METAL = Path(__file__).resolve().parent / "data" / "const_metal.yaml"


def eagar_tsai_reference() -> tuple[float, float, float]:
    """Length, width, depth [m] of the analytic pool."""
    return eagar_tsai_pool(T_RISE, Q=Q_W, rho=RHO, c=C, alpha=ALPHA, sigma=R0_UM * 1e-6 / 2, v=V)


def eagar_tsai_case(dx_um: float, size=(1500, 500, 250), travel: float = 1200, material: str | Path = CONST_METAL):
    """Run the case at cell size dx_um [µm]; returns the pool's (length, width, depth) [m]."""
    Lx, Ly, Lz = size
    sc = validate_scene(dict(
        material=str(material),
        domain=dict(size_um=[Lx, Ly, Lz], cell_um=dx_um, substrate_um=Lz - dx_um),
        laser=dict(power_W=Q_W, radius_um=R0_UM, speed_m_per_s=V, absorption_model="surface"),
        scan=dict(start_um=[100, Ly / 2], length_um=travel),
        physics=dict(evaporation=False, radiation=False, convection=False),
        numerics=dict(t_end_us=travel / V, checkpoint_every_us=travel / V)))
    m = MeltModel(sc)
    fixed = np.zeros(m.grid.shape, bool)
    fixed[0] = fixed[:, 0] = fixed[:, -1] = fixed[:, :, 0] = fixed[:, :, -1] = True
    fixed[-1] = False  # the gas layer on top stays free
    m.insert_after("conduction", FixedCells(m, fixed))
    t_end = sc.t_end_s
    march(t_end, lambda t: min(m.stable_dt(), t_end - t), lambda t, dt: m.step(dt))
    return melt_pool_size(m.T, m.alpha, m.grid.dx, T_LIQUIDUS, m.bed_top)
