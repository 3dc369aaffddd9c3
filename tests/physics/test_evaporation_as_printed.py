"""Eq. 11's evaporation loss with its exponent as the paper prints it (physics.evaporation_law: as_printed).

The printed exponent L_v M (T − T_LV)/(R T_LV) grows by β = L_v M/(R T_LV) per kelvin (8.0 for Ti-6Al-4V),
so the loss is solved backward Euler per cell. Above T_LV the metal's tables are held constant, so a metal
cell's enthalpy is linear there, h = h_b + C (T − T_LV), and the balance C (x − x_h) = −A e^{βx}
(x = T* − T_LV, x_h the no-loss temperature less T_LV, A = Δt × the loss at T_LV) has the closed form
x = x_h − W(βA/C · e^{β x_h})/β, W the Lambert function.
"""

import math

import numpy as np
import pytest
from scipy.special import lambertw

from slmflow.config import validate_scene
from slmflow.io.checkpoint import read_checkpoint
from slmflow.materials import R_GAS, build_tables, load_material
from slmflow.stages.melt import run_melt
from slmflow.surface_losses import EVAPORATION_FACTOR, _weight, evaporation_loss_as_printed
from slmflow.thermal import lerp


def _lambertw_of_exp(L):
    """W(e^L), also where e^L overflows: Newton on w + ln w = L from scipy's value or from L."""
    w = float(lambertw(math.exp(L)).real) if L < 700 else L - math.log(L)
    for _ in range(50):
        w -= (w + math.log(w) - L) / (1 + 1 / w)
    return w


@pytest.mark.parametrize("T_h", [3140.0, 3300.0, 5000.0])
def test_implicit_loss_matches_the_lambert_solution(T_h):
    mat = load_material("Ti6Al4V")
    tb = build_tables(mat)
    s = mat.spec
    LvM, p0, dt, grad = s.latent_vaporization_J_per_kg * s.molar_mass_kg_per_mol, 101000.0, 1e-7, 1.0 / 10e-6
    Tn = 3000.0                                   # the temperature the prefactor and weight are taken at
    h = lambda T: float(lerp(tb.h1, T, tb.T0, 1.0 / tb.dT))
    hv = np.array([[[h(T_h)]]])
    P = evaporation_loss_as_printed(np.array([0]), np.array([grad]), np.ones((1, 1, 1)), np.full((1, 1, 1), Tn), hv,
                                    dt, LvM, p0, s.molar_mass_kg_per_mol, s.boiling_K, tb.c1, tb.rho_c2, tb.T0,
                                    1.0 / tb.dT, 1e-15, tb.h1)
    A = dt * grad * _weight(1.0, Tn, tb.c1, tb.rho_c2, tb.T0, 1.0 / tb.dT) * EVAPORATION_FACTOR * LvM * p0 \
        / math.sqrt(2 * math.pi * s.molar_mass_kg_per_mol * R_GAS * Tn)
    C = float(tb.c1[-1])                          # ρ1C1 above T_LV (held constant)
    beta = LvM / (R_GAS * s.boiling_K)
    x_h = T_h - s.boiling_K
    x = x_h - _lambertw_of_exp(math.log(beta * A / C) + beta * x_h) / beta
    T_star = s.boiling_K + (hv[0, 0, 0] - h(s.boiling_K)) / C
    print(f"no-loss {T_h:.0f} K -> {T_star:.4f} K (Lambert: {s.boiling_K + x:.4f} K), loss {P:.3e} W")
    assert abs(T_star - (s.boiling_K + x)) < 1e-6
    assert P == pytest.approx((h(T_h) - hv[0, 0, 0]) / dt * 1e-15, rel=1e-12)
    assert s.boiling_K < T_star < s.boiling_K + 2.0, "the printed law pins the surface within a kelvin or two of T_LV"


def test_a_track_with_the_printed_law_closes_and_stays_at_boiling(tmp_path, small_scene_dict):
    # The beam absorbed in the top metal cell, where the loss acts (with γ2's four cells the cells under the
    # surface take a third of the beam and only conduction cools them).
    small_scene_dict["laser"].update(power_W=300, absorption_model="surface")
    small_scene_dict["physics"] = {"evaporation": True, "radiation": True, "convection": True,
                                   "evaporation_law": "as_printed"}
    # The loss is solved at the temperature the laser leaves; conduction (from Tⁿ) comes after it, so the
    # surface ends each step below T_LV by about one step's conduction: a first-order splitting lag.
    lag = {}
    for dt_us in (0.1, 0.02):
        small_scene_dict["numerics"].update(t_end_us=40, checkpoint_every_us=20, dt_max_us=dt_us)
        ds = read_checkpoint(run_melt(validate_scene(small_scene_dict), tmp_path / f"m{dt_us}.nc", progress=False))
        err = np.abs(ds["balance_error"].values).max()
        peak = ds["peak_T"].values[-1]
        lag[dt_us] = 3133.0 - peak
        print(f"as printed, Δt {dt_us} µs: peak {peak:.2f} K, evaporation {ds.attrs['lost_evaporation_J']:.3e} J of "
              f"{ds['absorbed_energy'].values[-1]:.3e} J absorbed, max |error| = {err:.2e}")
        assert err <= 5e-3
        assert ds["peak_T"].values.max() < 3133.0 + 2.0
    assert 0 < lag[0.02] < 3.0
    # first order, less the ~1 K by which the pinned cell stands over T_LV: 8.9 K against 1.3 K (measured)
    assert lag[0.1] > 4.0 * lag[0.02], "the lag shrinks with Δt"
