"""Thin-layer Marangoni return flow (issue 3 §3): a 20 µm liquid layer (10 cells) under gas in a closed
box six depths long, driven by a uniform ∂T/∂x through dσ/dT, run by the FlowSolver with surface tension
and Marangoni stress for six settling times. At mid-box the velocity profile must match the lubrication
solution u = (τ/μ)(3z²/(4d) − z/2) within 2 % of its surface speed τd/(4μ)."""

import numpy as np
import pytest

from slmflow.verification.capillary import marangoni_layer

#: Issue 3 §3: the profile within 2 % of the lubrication solution.
PROFILE_TOL = 0.02


@pytest.mark.slow
def test_thin_layer_marangoni_return_flow_matches_lubrication():
    r = marangoni_layer()
    u, ue, us = r["u_m_per_s"], r["u_exact_m_per_s"], r["surface_speed_exact_m_per_s"]
    print(f"profile error {r['profile_error']:.2e} of the surface speed {us:.3e} m/s after {r['steps']} steps "
          f"({r['wall_s']:.0f} s); surface tilt {r['surface_tilt_cells']:.3f} cells; volume error "
          f"{r['volume_rel_error']:.1e}")
    print("u/u_s numeric:", np.round(u / us, 4))
    print("u/u_s lubrication:", np.round(ue / us, 4))
    assert r["profile_error"] <= PROFILE_TOL
    assert np.sign(u[-1]) == np.sign(ue[-1]) and np.sign(u[2]) == np.sign(ue[2])   # surface flow and return flow
    assert r["volume_rel_error"] <= 1e-10
