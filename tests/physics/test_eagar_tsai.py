"""Quasi-steady conduction pool of a moving Gaussian surface source against the Eagar–Tsai quadrature
(VALIDATION.md): length, width and depth within 2 % at Δx = R0/8.

Constant properties, no latent heat, no losses; the laser puts each column's power in its top metal
cell (a surface flux in finite volumes). The semi-infinite body is approximated by a 1500×500×250 µm box
whose side and bottom walls are held at T0 (Dirichlet cells) — with adiabatic walls the box would warm by
~100 K over the run. The beam travels 1200 µm, 4 pool lengths, so the pool is steady (measured: the
length changes by < 0.1 % between 800 and 1200 µm of travel).
"""

import numpy as np
import pytest

from slmflow.analytic import eagar_tsai_pool
from slmflow.config import validate_scene
from slmflow.diagnostics import melt_pool_size
from slmflow.melt_model import MeltModel

from ..conftest import DATA

R0_UM, Q_W, V = 80.0, 30.0, 0.5
RHO, C, ALPHA, T_RISE = 4000.0, 500.0, 1e-5, 1000.0   # tests/data/const_metal.yaml, liquidus 1300 K


def run_case(dx_um, size=(1500, 500, 250), travel=1200):
    Lx, Ly, Lz = size
    sc = validate_scene(dict(
        material=str(DATA / "const_metal.yaml"),
        domain=dict(size_um=[Lx, Ly, Lz], cell_um=dx_um, substrate_um=Lz - dx_um),
        laser=dict(power_W=Q_W, radius_um=R0_UM, speed_m_per_s=V, absorption_model="surface"),
        scan=dict(start_um=[100, Ly / 2], length_um=travel),
        physics=dict(evaporation=False, radiation=False, convection=False),
        numerics=dict(t_end_us=travel / V, checkpoint_every_us=travel / V)))
    probe = MeltModel(sc)
    fixed = np.zeros(probe.grid.shape, bool)
    fixed[0] = fixed[:, 0] = fixed[:, -1] = fixed[:, :, 0] = fixed[:, :, -1] = True
    fixed[-1] = False  # the gas layer on top stays free
    m = MeltModel(sc, material=probe.material, tables=probe.tables, fixed=fixed)
    while m.time < sc.t_end_s * (1 - 1e-12):
        m.step(min(m.stable_dt(), sc.t_end_s - m.time))
    return melt_pool_size(m.T, m.alpha, m.grid.dx, 1300.0, m.bed_top)


@pytest.mark.slow
def test_eagar_tsai_pool_within_2_percent():
    ref = eagar_tsai_pool(T_RISE, Q=Q_W, rho=RHO, c=C, alpha=ALPHA, sigma=R0_UM * 1e-6 / 2, v=V)
    got = run_case(R0_UM / 8)
    errors = [g / r - 1 for g, r in zip(got, ref)]
    print("Eagar-Tsai L, W, D [um]:", [round(g * 1e6, 2) for g in got], "ref", [round(r * 1e6, 2) for r in ref],
          "rel. errors", [f"{e:+.2%}" for e in errors])
    for name, e in zip(("length", "width", "depth"), errors):
        assert abs(e) <= 0.02, f"{name} off by {e:+.2%}"
