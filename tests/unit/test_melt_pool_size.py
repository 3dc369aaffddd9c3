"""Melt-pool size (diagnostics.melt_pool_size): the pool is the largest connected molten region, so molten
metal thrown off it (a droplet landed beside the track, metal under the lid) does not set its size, and its
length and width are those at the bed top, so a molten rim piled up on the plate does not either."""

import numpy as np
import pytest

from slmflow.diagnostics import melt_pool_size, metal_at_lid

DX = 5e-6
T_LIQ = 1900.0


def _plate_with_pool(R):
    """A 60×60×30-cell plate, its top at 20 cells, with a hemispherical pool of radius R under the top."""
    nz, ny, nx = 30, 60, 60
    z, y, x = ((np.arange(n) + 0.5) * DX for n in (nz, ny, nx))
    Z, Y, X = np.meshgrid(z, y, x, indexing="ij")
    top = 20 * DX
    alpha = (Z < top).astype(float)
    r = np.sqrt((X - 30 * DX) ** 2 + (Y - 30 * DX) ** 2 + (Z - top) ** 2)
    T = T_LIQ + 1e7 * (R - r)           # 1e7 K/m: the liquidus where r = R
    return T, alpha, top


def test_detached_molten_metal_is_not_part_of_the_pool():
    R = 60e-6
    T, alpha, top = _plate_with_pool(R)
    L, W, D = melt_pool_size(T, alpha, DX, T_LIQ, top)
    assert W == pytest.approx(2 * R, rel=0.02) and L == pytest.approx(2 * R, rel=0.02)
    assert D == pytest.approx(R, rel=0.02)
    # a molten droplet of 3×3×3 cells landed on the plate 40 µm beside the pool's edge, with its own molten
    # spot in the plate's top layer under it (solid metal between it and the pool), and molten metal stuck
    # under the lid above the pool
    T2, a2 = T.copy(), alpha.copy()
    j = int(round((30 * DX + R + 40e-6) / DX))
    a2[20:23, j:j + 3, 28:31] = 1.0
    T2[19:23, j:j + 3, 28:31] = T_LIQ + 500.0
    a2[-1, 25:35, 25:35] = 1.0
    T2[-1, 25:35, 25:35] = T_LIQ + 500.0
    assert melt_pool_size(T2, a2, DX, T_LIQ, top) == pytest.approx((L, W, D), rel=1e-12)
    # the same spot joined to the pool by a molten bridge is part of it and widens it
    T2[19, 30:j, 28:31] = T_LIQ + 500.0
    assert melt_pool_size(T2, a2, DX, T_LIQ, top)[1] > W + 40e-6


def test_a_molten_rim_above_the_bed_top_does_not_widen_the_pool():
    R = 60e-6
    T, alpha, top = _plate_with_pool(R)
    ref = melt_pool_size(T, alpha, DX, T_LIQ, top)
    # a molten rim two cells high on the plate, joined to the pool and reaching 30 µm past both its edges
    T2, a2 = T.copy(), alpha.copy()
    j0, j1 = int(round((30 * DX - R - 30e-6) / DX)), int(round((30 * DX + R + 30e-6) / DX))
    a2[20:22, j0:j1, 25:35] = 1.0
    T2[20:22, j0:j1, 25:35] = T_LIQ + 300.0
    got = melt_pool_size(T2, a2, DX, T_LIQ, top)
    assert got == pytest.approx(ref, rel=1e-12)


def test_metal_at_lid_counts_the_top_layer():
    _, alpha, _ = _plate_with_pool(60e-6)
    assert metal_at_lid(alpha) == 0
    alpha[-1, 3:5, 7:10] = 0.8
    alpha[-1, 10, 10] = 0.3            # less than half metal: not counted
    assert metal_at_lid(alpha) == 6
