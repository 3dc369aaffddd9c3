"""Pores of a melt checkpoint (metrics/powder.py): gas enclosed by metal, against synthetic fields."""

import math

import numpy as np
import pytest

from slmflow.metrics.powder import pores


def _block(n=40):
    a = np.zeros((n, n, n))
    a[: n // 2] = 1.0            # metal below, gas above
    return a


def _ball(a, c, r):
    z, y, x = np.indices(a.shape) + 0.5
    inside = (x - c[0]) ** 2 + (y - c[1]) ** 2 + (z - c[2]) ** 2 <= r * r
    a[inside] = 0.0
    return int(inside.sum())


def test_enclosed_void_is_one_pore_of_its_volume():
    a = _block()
    _ball(a, (20, 20, 10), 6)
    vols = pores(a, 1.0)
    assert len(vols) == 1
    assert vols[0] == pytest.approx(4 / 3 * math.pi * 6 ** 3, rel=0.03)   # the staircase ball of r = 6 cells


def test_open_voids_are_not_pores():
    a = _block()
    _ball(a, (20, 20, 19), 4)     # breaks the surface: open to the gas above
    _ball(a, (1, 20, 10), 4)      # cut by the domain side: open to what lies beyond the grid
    assert pores(a, 1.0) == []


def test_two_pores_largest_first_and_cell_volume():
    a = _block()
    small = _ball(a, (10, 10, 10), 3)
    large = _ball(a, (28, 28, 10), 5)
    assert pores(a, 8.0) == [8.0 * large, 8.0 * small]
