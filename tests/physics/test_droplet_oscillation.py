"""Rayleigh–Lamb l = 2 oscillation of a Ti-6Al-4V droplet (D = 40 µm, 2.5 µm cells, in the 4420× lighter
gas, low viscosity: Ohnesorge 0.003) run by the melt-pool FlowSolver: the period within 5 % of
2π/ω, ω² = 8σ/(ρR³) (issue 3 §3). Measured +3.2 % at 2.5 µm (+3.3 % at 2 µm, +11.9 % at 4 µm)."""

import pytest

from slmflow.verification.capillary import oscillating_droplet


@pytest.mark.slow
def test_l2_oscillation_period_matches_rayleigh_lamb():
    r = oscillating_droplet(dx_um=2.5, periods=1.3)
    print(f"period {r['period_s'] * 1e6:.3f} µs vs Rayleigh–Lamb {r['period_exact_s'] * 1e6:.3f} µs "
          f"({r['period_rel_error']:+.3f}); volume error {r['volume_rel_error']:.1e}; {r['steps']} steps, {r['wall_s']:.0f} s")
    assert abs(r["period_rel_error"]) <= 0.05
    assert r["volume_rel_error"] <= 1e-10


#: A droplet only 6 cells across (D = 60 µm at 10 µm, a melted powder particle on the paper studies' grid):
#: its period within this of Rayleigh–Lamb. Measured +23.5 % with the smoothed-normal curvature of small
#: bodies (curvature.FILL_MIN_SHARE); the fill it replaces gave −78 %, a fit to noise: no oscillation.
SMALL_DROPLET_PERIOD_BOUND = 0.35


def test_a_droplet_six_cells_across_still_oscillates():
    r = oscillating_droplet(D_um=60.0, dx_um=10.0, amplitude=0.2, periods=1.3, box_diameters=2.0)
    print(f"D = 6 cells: period {r['period_s'] * 1e6:.3f} µs vs Rayleigh–Lamb {r['period_exact_s'] * 1e6:.3f} µs "
          f"({r['period_rel_error']:+.3f}), max |u| {r['max_velocity_m_per_s']:.2f} m/s, {r['steps']} steps")
    assert abs(r["period_rel_error"]) <= SMALL_DROPLET_PERIOD_BOUND
    assert r["volume_rel_error"] <= 1e-10
