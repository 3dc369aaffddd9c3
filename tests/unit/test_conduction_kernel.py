"""The in-place conduction kernel (thermal.conduct_update) against a plain NumPy finite-volume step.

The kernel overwrites T and k while it walks, keeping the old values that later rows still need, and
copies each y-slab's edge rows before the parallel walk. A mistake there shows as a wrong flux on a slab
edge or on the row/plane after an overwritten one, so the check runs the same random heated state with
1, 3 and ny slabs (every row its own slab) and compares each with the reference.
"""

import numpy as np
import pytest

from slmflow.materials import build_tables, load_material
from slmflow.thermal import Conduction, conduct_update

#: Relative tolerance on h, T, k against the NumPy reference: the kernel's fast-math reassociation and
#: reciprocals change the last bits only.
RTOL = 1e-12


def _reference(h, T, k, a, dt, inv_dx2, tb):
    """Forward Euler with harmonic face conductivities and adiabatic walls, then T(h), k(T)."""
    q = np.zeros_like(T)
    for ax in range(3):
        lo = [slice(None)] * 3
        hi = [slice(None)] * 3
        lo[ax], hi[ax] = slice(None, -1), slice(1, None)
        lo, hi = tuple(lo), tuple(hi)
        kf = 2 * k[lo] * k[hi] / (k[lo] + k[hi])
        flux = kf * (T[hi] - T[lo])
        q[lo] += flux
        q[hi] -= flux
    h_new = h + dt * inv_dx2 * q
    T_grid = tb.T0 + tb.dT * np.arange(tb.h1.size)
    T_new = np.empty_like(T)
    for idx in np.ndindex(T.shape):  # h(T, α') is monotone piecewise linear: interpolate its inverse
        ak = a[idx]
        h_of_T = ak * tb.h1 + (1 - ak) * tb.rho_c2 * (T_grid - tb.T0)
        T_new[idx] = np.interp(h_new[idx], h_of_T, T_grid)
    k_new = a * np.interp(T_new, T_grid, tb.k1) + (1 - a) * tb.k2
    return h_new, T_new, k_new


def _state(kind, rng, tb, shape):
    """α' and T: 'mixed' cells across the latent range (some walk the table) with a plane of pure gas
    (table-free rows); 'one bracket': pure metal whose rows each lie in one table bracket (the kernel's
    scalar-bracket rows), one of them 20 K hotter, so that the rows beside it leave their bracket and
    the others stay in it."""
    if kind == "mixed":
        a = np.where(rng.random(shape) < 0.7, 1.0, rng.random(shape))
        a[-1] = 0.0
        return a, rng.uniform(1500.0, 2200.0, shape)
    bracket = np.full(shape, int((1500.0 - tb.T0) / tb.dT))  # solid, where k and C vary with T
    bracket[3, 3] += 40                  # one hot row: its neighbour rows leave their bracket, the rest stay
    return np.ones(shape), tb.T0 + tb.dT * (bracket + rng.uniform(0.3, 0.7, shape))


@pytest.mark.parametrize("kind", ["mixed", "one bracket"])
@pytest.mark.parametrize("blocks", [1, 3, 7])
def test_in_place_kernel_matches_reference(blocks, kind):
    rng = np.random.default_rng(4)
    tb = build_tables(load_material("Ti6Al4V"))
    shape = (6, 7, 9)  # nz, ny, nx: blocks = 7 gives every row its own slab
    a, T = _state(kind, rng, tb, shape)
    dx = 4e-6
    c = Conduction(tb, dx, a)
    c.prepare(T)
    h = c.enthalpy(T)
    dt = 0.4 * c.max_dt()
    h_ref, T_ref, k_ref = _reference(h, T, c.k, a, dt, c.inv_dx2, tb)
    h1, T1, k1 = h.copy(), T.copy(), c.k.copy()
    rate, bad = conduct_update(h1, T1, k1, a, dt, c.inv_dx2, tb.h1, tb.c1, tb.k1, tb.rho_c2, tb.k2, tb.T0, tb.dT,
                               blocks)
    assert bad == 0 and rate > 0
    np.testing.assert_allclose(h1, h_ref, rtol=RTOL)
    np.testing.assert_allclose(T1, T_ref, rtol=RTOL)
    np.testing.assert_allclose(k1, k_ref, rtol=RTOL)

