"""Powder cases shared by the tests and the benchmarks: a dense bed made by hand and a short track over it.

``lattice_bed``: one layer of equal spheres on a square lattice whose spacing is their diameter, each resting
on the plate: every particle touches its four neighbours and the plate at the start (the issue's hard case
of a touching bed), and the bed's solid fraction is π/6 of the layer.
"""

from __future__ import annotations

import numpy as np

from ..config import UM
from ..dem.engine import Particles

#: Ti-6Al-4V solid density [kg/m³] (materials/Ti6Al4V.yaml at room temperature).
TI64_DENSITY = 4420.0


def lattice_bed(size_um: tuple[float, float], substrate_um: float, diameter_um: float,
                density: float = TI64_DENSITY) -> Particles:
    """Spheres of `diameter_um` on a square lattice of pitch D over [0, Lx] × [0, Ly], resting on the plate."""
    r = 0.5 * diameter_um * UM
    xs = np.arange(r, size_um[0] * UM - r * (1 - 1e-9), 2 * r)
    ys = np.arange(r, size_um[1] * UM - r * (1 - 1e-9), 2 * r)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    pos = np.stack([X.ravel(), Y.ravel(), np.full(X.size, substrate_um * UM + r)], axis=1)
    return Particles.create(pos, np.full(X.size, r), density)


def powder_track_scene(power_W: float = 300.0, cell_um: float = 5.0, t_end_us: float = 60.0) -> dict:
    """A short 300 W Gaussian track (R0 = 40 µm, 1.5 m/s, absorptivity 0.4) along the middle of a 30 µm
    lattice bed on a 160 × 160 µm plate, with the melt-pool flow and an absorbing lid: the powder hard case.
    The outer rows of the bed lie beyond the beam and stay powder."""
    return {
        "material": "Ti6Al4V",
        "domain": {"size_um": [160, 160, 160], "cell_um": cell_um, "substrate_um": 80, "powder_layer_um": 30},
        "laser": {"power_W": power_W, "radius_um": 40, "distribution": "gaussian", "speed_m_per_s": 1.5,
                  "absorptivity": 0.4},
        "scan": {"start_um": [30, 75], "length_um": 90},
        "physics": {"flow": True, "powder": True},
        "flow": {"lid": "absorbing"},
        "numerics": {"t_end_us": t_end_us, "checkpoint_every_us": t_end_us / 4},
    }
