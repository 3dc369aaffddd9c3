"""Quasi-steady conduction pool of a moving Gaussian surface source against the Eagar–Tsai quadrature
(VALIDATION.md): length, width and depth within 2 % at Δx = R0/8 (the case: verification/conduction.py)."""

import pytest

from slmflow.verification.conduction import R0_UM, eagar_tsai_case, eagar_tsai_reference


@pytest.mark.slow
def test_eagar_tsai_pool_within_2_percent():
    ref = eagar_tsai_reference()
    got = eagar_tsai_case(R0_UM / 8)
    errors = [g / r - 1 for g, r in zip(got, ref)]
    print("Eagar-Tsai L, W, D [um]:", [round(g * 1e6, 2) for g in got], "ref", [round(r * 1e6, 2) for r in ref],
          "rel. errors", [f"{e:+.2%}" for e in errors])
    for name, e in zip(("length", "width", "depth"), errors):
        assert abs(e) <= 0.02, f"{name} off by {e:+.2%}"
