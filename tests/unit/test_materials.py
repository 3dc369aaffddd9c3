"""The material laws pinned at several temperatures (paper Eq. 9, 13, 14, 15; VALIDATION.md)."""

import math

import numpy as np
import pytest
from scipy.special import erf

from slmflow.errors import InputError
from slmflow.materials import MATERIALS_DIR, build_tables, gamma2, load_material

TI = load_material("Ti6Al4V")


@pytest.mark.parametrize("T, rho, C, k", [
    (300.0, 4420.0, 411.5, 19.0),
    (1500.0, 4420 - 0.154 * (1500 - 298), 411.5 + 0.2 * 1500 + 5e-7 * 1500 ** 2, -0.797 + 0.0182 * 1500 - 2e-6 * 1500 ** 2),
    (1950.0, 3920 - 0.680 * (1950 - 1923), 830.0, 33.4),
    (2500.0, 3920 - 0.680 * (2500 - 1923), 830.0, 34.6),
])
def test_ti64_eq15(T, rho, C, k):
    assert TI.density([T])[0] == pytest.approx(rho, rel=1e-12)
    assert TI.heat_capacity([T])[0] == pytest.approx(C, rel=1e-12)
    assert TI.conductivity([T])[0] == pytest.approx(k, rel=1e-12)


def test_melt_fraction_and_surface_tension_eq9():
    Ts, Tl = 1878.0, 1923.0
    assert TI.melt_fraction([0.5 * (Ts + Tl)])[0] == pytest.approx(0.5)
    assert TI.melt_fraction([Tl])[0] == pytest.approx(0.5 * (1 + erf(2.0)))
    assert TI.surface_tension([Tl])[0] == pytest.approx(1.5)            # continuous at Tl
    assert TI.surface_tension([Tl + 100])[0] == pytest.approx(1.5 - 0.026)
    assert TI.surface_tension([300.0])[0] == pytest.approx(0.0, abs=1e-12)


def test_viscosity_eq14_limits():
    mu = TI.viscosity([1878.0, 1923.0, math.sqrt(1878.0 * 1923.0)])
    w = 0.5 * math.erfc(-2.0)
    assert mu[0] == pytest.approx(math.exp(w * math.log(1.41 / 0.005) + math.log(0.005)))
    assert mu[1] == pytest.approx(0.005 * (1.41 / 0.005) ** (0.5 * math.erfc(2.0)))
    assert mu[2] == pytest.approx(math.sqrt(1.41 * 0.005), rel=1e-12)  # log-midpoint at the log-mean T


@pytest.mark.parametrize("T, p", [(2500, 7.1e3), (3000, 3.8e4), (3133, 5.45e4), (3300, 8.2e4), (3500, 1.27e5)])
def test_recoil_pressure_validation_table(T, p):
    assert TI.recoil_pressure([float(T)], 101000.0)[0] == pytest.approx(p, rel=0.02)


def test_recoil_from_boiling_is_zero_below_T_LV_and_eq8_above():
    """config flow.recoil_onset = boiling: no recoil below T_LV (Eq. 8 there gives 1.8e4 Pa at 2750 K),
    Eq. 8 unchanged at and above it."""
    T_LV = TI.spec.boiling_K
    T = np.array([300.0, 2750.0, T_LV - 1e-9, T_LV, 3500.0])
    all_T, boiling = TI.recoil_pressure(T, 101000.0), TI.recoil_pressure(T, 101000.0, from_boiling=True)
    assert all_T[1] == pytest.approx(1.78e4, rel=0.01)
    assert np.all(boiling[:3] == 0.0)
    assert np.array_equal(boiling[3:], all_T[3:])
    assert boiling[3] == pytest.approx(0.54 * 101000.0, rel=1e-12)


def test_flow_recoil_follows_config_recoil_onset(small_scene_dict):
    """The melt stage's flow takes its recoil law from config flow.recoil_onset (melt_flow.flow_properties)."""
    from slmflow.config import validate_scene
    from slmflow.flow.melt_flow import flow_properties
    T = np.array([2750.0, 3500.0])
    p0 = small_scene_dict.get("environment", {}).get("pressure_Pa", 101000.0)
    for onset, below in (("all", True), ("boiling", False)):
        small_scene_dict["flow"] = {"recoil_onset": onset}
        p = flow_properties(validate_scene(small_scene_dict), TI).recoil_of_T(T)
        assert (p[0] > 0) == below
        assert p[1] == pytest.approx(float(TI.recoil_pressure([3500.0], p0)[0]), rel=1e-12)


def test_gamma2_four_cell_rule_and_eq13():
    dx = 4e-6
    g2 = gamma2(dx)
    # 99 % absorbed within 4 cells: γ2 = ln(100) / (4 Δx) = 4.60517 / 16 µm, worked by hand (pins the rule's
    # constants and the 1/m unit; the old check restated the formula and could not fail)
    assert g2 == pytest.approx(2.87823e5, rel=1e-5)
    g = TI.attenuation([300.0, 0.5 * (1923 + 3133), 5000.0], dx)
    assert g[0] == pytest.approx(1.44e4, rel=1e-9)
    assert g[1] == pytest.approx(0.5 * (1.44e4 + g2))
    assert g[2] == pytest.approx(g2, rel=1e-6)


@pytest.mark.parametrize("name", sorted(p.stem for p in MATERIALS_DIR.glob("*.yaml")))
def test_every_material_loads_and_tables_are_monotone(name):
    mat = load_material(name)
    tb = build_tables(mat)
    assert np.all(np.diff(tb.h1) > 0), "enthalpy must increase with T for the inversion"
    assert mat.spec.sources
    # across the mushy range the table's enthalpy rises by the sensible part plus ρ(T_mid)·L_f·Δα_m
    s = mat.spec
    w = s.liquidus_K - s.solidus_K
    ia, ib = (int(round((T - tb.T0) / tb.dT)) for T in (s.solidus_K - 2 * w, s.liquidus_K + 2 * w))
    Ta, Tb = tb.T0 + tb.dT * ia, tb.T0 + tb.dT * ib
    sensible = np.sum(0.5 * (tb.c1[ia + 1:ib + 1] + tb.c1[ia:ib])) * tb.dT
    rho_mid = mat.density([0.5 * (s.solidus_K + s.liquidus_K)])[0]
    dm = mat.melt_fraction([Tb])[0] - mat.melt_fraction([Ta])[0]
    assert tb.h1[ib] - tb.h1[ia] - sensible == pytest.approx(rho_mid * s.latent_fusion_J_per_kg * dm, rel=1e-9)


def test_unknown_material_names_the_allowed_ones():
    with pytest.raises(InputError, match="allowed: .*Ti6Al4V"):
        load_material("unobtainium")
