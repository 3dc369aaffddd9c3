"""Neumann one-phase melting (VALIDATION.md reference case): interface within 1 % at t = 0.72 s.

A 1-D column along z: the bottom cell is held at T_m + ΔT (Dirichlet), the rest starts solid just below
the mushy range. The front is located from the melted volume, Σ α_m Δz, measured from the wall (the
fixed cell's centre), which is what an enthalpy method conserves.
"""

import math

import numpy as np
import pytest

from slmflow.analytic import neumann_front
from slmflow.materials import build_tables, load_material
from slmflow.thermal import Conduction

from ..conftest import DATA

K, RHO, C, L, DT_WALL, T_END = 100.0, 2500.0, 1000.0, 4e5, 200.0, 0.72


def test_neumann_front_within_1_percent():
    mat = load_material(str(DATA / "neumann_metal.yaml"))
    s = mat.spec
    tb = build_tables(mat, T_min=900.0, T_max=1300.0, dT=(s.liquidus_K - s.solidus_K) / 40)
    Tm = 0.5 * (s.solidus_K + s.liquidus_K)
    dz, n = 50e-6, 400
    a = np.ones((n, 1, 1))
    T = np.full(a.shape, Tm - (s.liquidus_K - s.solidus_K))
    T[0] = Tm + DT_WALL
    cond = Conduction(tb, dz, a)
    h = cond.enthalpy(T)
    h_wall = h[0].copy()
    cond.prepare(T)
    t, cfl = 0.0, 0.9
    while t < T_END * (1 - 1e-12):
        dt = min(cfl * cond.max_dt(), T_END - t)
        bad = cond.step(h, T, dt)
        assert bad == 0
        h[0], T[0] = h_wall, Tm + DT_WALL
        t += dt
    s_num = float(np.sum(mat.melt_fraction(T[1:, 0, 0])) * dz) + 0.5 * dz
    s_ref = float(neumann_front(T_END, alpha=K / (RHO * C), stefan=C * DT_WALL / L))
    print(f"Neumann front: {s_num * 1e3:.4f} mm vs {s_ref * 1e3:.4f} mm ({s_num / s_ref - 1:+.3%})")
    assert s_ref == pytest.approx(2 * 0.46479 * math.sqrt(K / (RHO * C) * T_END), rel=1e-4)
    assert abs(s_num / s_ref - 1) <= 0.01
