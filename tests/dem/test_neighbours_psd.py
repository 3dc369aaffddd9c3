"""Neighbour lists against brute force; size distributions; reproducibility."""

import numpy as np
import pytest

from slmflow.dem.bed import insertion_positions, packing_in_box, slab_profile
from slmflow.dem.neighbours import brute_force_pairs, verlet_pairs
from slmflow.dem.psd import sample_diameters


@pytest.mark.parametrize("n, box, seed", [(2000, 400e-6, 1), (1500, 3000e-6, 2), (1, 1e-4, 3), (50, 1e-4, 4)])
def test_verlet_pairs_equal_brute_force(n, box, seed):
    """Dense (overlapping, many pairs per particle) and sparse random configurations."""
    rng = np.random.default_rng(seed)
    pos = rng.uniform(0, box, size=(n, 3))
    rad = rng.uniform(9e-6, 28e-6, size=n)
    fixed = rng.random(n) < 0.2
    skin = 3e-6
    a = set(zip(*verlet_pairs(pos, rad, fixed, skin)))
    b = set(zip(*brute_force_pairs(pos, rad, fixed, skin)))
    assert a == b
    if n > 100:
        assert len(a) > 0
    assert all(not (fixed[i] and fixed[j]) for i, j in a)


def test_psd_lognormal_truncated_and_seeded():
    d1 = sample_diameters(np.random.default_rng(7), 20000, "lognormal", mean_d=36.0, sigma_ln=0.25, d_min=18.0, d_max=56.0)
    d2 = sample_diameters(np.random.default_rng(7), 20000, "lognormal", mean_d=36.0, sigma_ln=0.25, d_min=18.0, d_max=56.0)
    assert np.array_equal(d1, d2)                          # same seed, same sizes, bit for bit
    assert d1.min() >= 18.0 and d1.max() <= 56.0
    assert abs(d1.mean() / 36.0 - 1) < 0.01                 # the configured mean is the truncated mean (sampling error 0.2 %)


def test_psd_tabulated_follows_table():
    edges, frac = [20.0, 30.0, 40.0, 50.0], [0.2, 0.5, 0.3]
    d = sample_diameters(np.random.default_rng(1), 50000, "tabulated", table_d=edges, table_frac=frac)
    counts = np.histogram(d, bins=edges)[0] / d.size
    assert np.allclose(counts, frac, atol=0.01)


def test_insertion_has_no_overlaps_and_packing_measures_are_consistent():
    rng = np.random.default_rng(5)
    rad = rng.uniform(9e-6, 28e-6, size=300)
    pos = insertion_positions(rad, (0.0, 0.0), (400e-6, 300e-6), 0.0, rng)
    i, j = brute_force_pairs(pos, rad, np.zeros(rad.size, bool), 0.0)
    assert i.size == 0                                      # no two spheres overlap
    assert (pos[:, 0] - rad >= 0).all() and (pos[:, 2] - rad >= 0).all()
    # exact slab volumes sum to the total sphere volume; the voxel count agrees with them
    top = float((pos[:, 2] + rad).max())
    edges = np.linspace(0.0, top, 20)
    vol = slab_profile(pos[:, 2].copy(), rad, edges)
    assert vol.sum() == pytest.approx((4 / 3 * np.pi * rad ** 3).sum(), rel=1e-12)
    box_frac = packing_in_box(pos, rad, (0, 0, 0), (400e-6, 300e-6, top), 1.0e-6)
    assert box_frac == pytest.approx(vol.sum() / (400e-6 * 300e-6 * top), rel=0.01)
