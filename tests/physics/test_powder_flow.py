"""Powder in the melt-pool flow (issue 30): the hard case of a 300 W track over a bed whose particles touch each
other and the plate at the start, and the resting particles as obstacles to the melt."""

import numpy as np
import pytest

from slmflow.config import validate_scene
from slmflow.coupling.penalization import penalization_coefficient
from slmflow.melt_model import MeltModel
from slmflow.verification.powder import lattice_bed, powder_track_scene


def _inside_faces(phi, a):
    """Interior faces along axis a whose two cells are both inside particles (φ_p > 0.999)."""
    lo, hi = [slice(None)] * 3, [slice(None)] * 3
    lo[a], hi[a] = slice(0, -1), slice(1, None)
    return (phi[tuple(lo)] > 0.999) & (phi[tuple(hi)] > 0.999)


@pytest.mark.slow
def test_track_over_a_touching_bed_stays_bounded_and_closed():
    """No NaN, α1 bounded, metal volume (melt + powder + ejected) closed to 1e-10 and energy to 1 % (measured
    1e-11), particles melted; while the melt flows, faces inside the particles that are still powder stay
    still (≤ 1e-3 of the largest speed)."""
    sc = validate_scene(powder_track_scene(t_end_us=40.0))
    m = MeltModel(sc, particles=lattice_bed((160, 160), 80, 30))
    V0, E0 = m.metal_volume(), m.stored_energy()
    lo, hi, worst = 0.0, 1.0, 0.0
    while m.time < sc.t_end_s * (1 - 1e-12):
        m.step(min(m.stable_dt(), sc.t_end_s - m.time))
        lo, hi = min(lo, m.alpha.min()), max(hi, m.alpha.max())
        umax = m.flow.solver.umax
        if m.flow.box is not None and umax > 1.0:
            for a, u in enumerate(m.flow.state.U):
                inner = [slice(None)] * 3
                inner[a] = slice(1, -1)
                full = _inside_faces(m.particle_fraction, a)
                if full.any():
                    worst = max(worst, float(np.abs(u[tuple(inner)][full]).max()) / umax)
    tl = m.tally
    assert np.isfinite(m.T).all() and lo >= -1e-8 and hi <= 1 + 1e-8
    V = m.metal_volume() + tl.ejected_volume + tl.powder_overlap_volume
    assert abs(V / V0 - 1) <= 1e-10
    stored = m.stored_energy() - E0
    bal = (stored - tl.absorbed + tl.lost_total + tl.boundary - tl.dissipated + tl.ejected) / tl.absorbed
    assert abs(bal) <= 1e-2
    c = m.powder.counts()
    assert c["melted"] >= 5 and c["outside"] == 0
    assert 0 < worst <= 1e-3, f"velocity inside resting particles: {worst:.2e} of the largest"


def test_penalization_holds_a_particle_like_solid_metal():
    """Inside a particle the penalization equals the Darcy law's solid limit K_c/C_k; away from particles it
    is zero, and at a half-covered cell in between."""
    K, C = 1e13, 1e-3
    D = penalization_coefficient(np.array([0.0, 0.5, 1.0]), K, C)
    assert D[0] == 0.0 and D[2] == pytest.approx(K / C) and 0 < D[1] < D[2]
