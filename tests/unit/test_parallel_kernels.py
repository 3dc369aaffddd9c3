"""The flow kernels that run in parallel above jit.PARALLEL_MIN_SIZE cells (jit.by_size) give the same
result as their serial twins to the bit: each loop writes only its own cell or face, so the threads
cannot change what any cell sees. Checked on a melt-pool-like field: a wavy plate surface with a
droplet above it, so that cut cells, pure cells and steep interface cells are all present, and a
random velocity field; every kernel runs on copies of the same inputs both ways."""

import numpy as np
import pytest

from slmflow.flow.curvature import curvature
from slmflow.flow.energy_advection import energy_sweep, temperature_of
from slmflow.flow.plic import volume_fraction_of
from slmflow.flow.projection import correct, divergence
from slmflow.flow.surface_tension import csf_face_forces
from slmflow.flow.vof import _sweep, reconstruct
from slmflow.jit import PARALLEL_MIN_SIZE

SHAPE = (18, 22, 26)          # (z, y, x): 10 296 cells, above the parallel threshold
LINE_TEST_H = 2e-6            # cell size of the line-preconditioner test [m] (its inv_h2 is 1/h²)
TEST_H = 4e-6                 # cell size of the other kernels' tests [m]
LOG10_MU = (-5.0, 7.5)        # the viscosities the tests draw [log10 Pa s]: gas to issue 3's solid-like μs
#: Scale of the line test's diagonal: above 2·10^LOG10_MU[1] / h² (1.6e19 at LINE_TEST_H), so the lines stay
#: diagonally dominant as the operator's are.
LINE_DIAG_SCALE = 1e20


def _scene():
    z, y, x = ((np.arange(n) + 0.5) for n in SHAPE)

    def phi(Z, Y, X):
        plate = 7.3 + 1.5 * np.sin(0.4 * X) * np.cos(0.3 * Y) - Z
        drop = 3.6 - np.sqrt((Z - 13.2) ** 2 + (Y - 11.1) ** 2 + (X - 12.7) ** 2)
        return np.maximum(plate / np.sqrt(1 + 0.6 ** 2 + 0.45 ** 2), drop)   # keep it 1-Lipschitz

    f = volume_fraction_of(phi, 8, z, y, x, 1.0, 1.0, 1.0)
    rng = np.random.default_rng(7)
    U = tuple(0.2 * rng.standard_normal(tuple(n + (a == d) for a, n in enumerate(SHAPE))) for d in range(3))
    return f, U, rng


def _both(kernel, args, written):
    """Run kernel.parallel and kernel.serial on copies of args; return both results and written arrays."""
    out = []
    for fn in (kernel.parallel, kernel.serial):
        a = [x.copy() if isinstance(x, np.ndarray) else x for x in args]
        r = fn(*a)
        out.append((r, [a[i] for i in written]))
    return out


def _assert_same(pair):
    (r1, w1), (r2, w2) = pair
    assert r1 == r2 or (r1 is None and r2 is None)
    for a, b in zip(w1, w2):
        assert np.array_equal(a, b, equal_nan=True)


def test_scene_is_large_enough_to_run_in_parallel():
    assert np.prod(SHAPE) >= PARALLEL_MIN_SIZE


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_vof_and_energy_sweeps_agree_with_their_serial_twins(axis):
    f, U, rng = _scene()
    m, alpha = np.zeros(SHAPE + (3,)), np.zeros(SHAPE)
    _assert_same(_both(reconstruct, (f, m, alpha), (1, 2)))
    reconstruct(f, m, alpha)
    c = (f > 0.5).astype(float)
    flux = np.zeros(U[axis].shape)
    _assert_same(_both(_sweep, (f, c, U[axis], axis, 0.3, m, alpha, flux), (0, 7)))
    _sweep(f.copy(), c, U[axis], axis, 0.3, m, alpha, flux)
    T = 1500 + 800 * rng.random(SHAPE)
    H1 = np.linspace(0.0, 2e10, 500)
    hv = f * np.interp(T, 300 + 10 * np.arange(500), H1) + (1 - f) * 1164.0 * (T - 300)
    _assert_same(_both(energy_sweep, (hv, T, T, c, U[axis], flux, axis, 0.3, H1, 1164.0, 300.0, 10.0), (0,)))
    _assert_same(_both(temperature_of, (hv, f, T, H1, 1164.0, 300.0, 10.0, np.empty(SHAPE)), (7,)))


def test_curvature_surface_force_and_projection_agree_with_their_serial_twins():
    f, U, rng = _scene()
    pair = _both(curvature, (f, 1.0, np.empty(SHAPE)), (2,))
    _assert_same(pair)
    kappa = pair[0][1][0]
    assert np.isfinite(kappa).sum() > 500                  # the scene has many cut cells
    Fs = [np.empty(u.shape) for u in U]
    _assert_same(_both(csf_face_forces, (f, kappa, 1.5, 1.0, *Fs), (4, 5, 6)))
    _assert_same(_both(divergence, (*U, 1.0, np.empty(SHAPE)), (4,)))
    beta = tuple(1.0 / (1 + 4419 * rng.random(u.shape)) for u in U)
    _assert_same(_both(correct, (*U, rng.standard_normal(SHAPE), *beta, 1e-7, TEST_H), (0, 1, 2)))


def test_dissipation_kernels_agree_with_their_serial_twins():
    from slmflow.flow.energy_advection import _normal_heat as normal, _shear_heat as shear
    from slmflow.flow.viscosity import _edge_harmonic as edge
    f, U, rng = _scene()
    mu = 10.0 ** rng.uniform(*LOG10_MU, SHAPE)
    for a, b in ((0, 1), (0, 2), (1, 2)):
        E = np.empty(tuple(n + (ax in (a, b)) for ax, n in enumerate(SHAPE)))
        pair = _both(edge, (mu, a, b, E), (3,))
        _assert_same(pair)
        E = pair[0][1][0]
        _assert_same(_both(shear, (U[a], U[b], E, a, b, TEST_H, np.empty_like(E), rng.random(SHAPE)), (6,)))
    _assert_same(_both(normal, (*U, mu, TEST_H, np.empty(SHAPE)), (5,)))


def test_viscous_operator_kernels_agree_with_their_serial_twins():
    from slmflow.flow.projection import FRAMES
    from slmflow.flow.viscosity import edge_viscosities, stress_apply
    f, U, rng = _scene()
    mu = 10.0 ** rng.uniform(*LOG10_MU, SHAPE)
    E = edge_viscosities(mu)
    for a in range(3):
        _, b, c = FRAMES[a]
        diag = rng.random(U[a].shape)
        args = (np.empty(U[a].shape), U[a], U[b], U[c], mu, E[tuple(sorted((a, b)))], E[tuple(sorted((a, c)))],
                diag, 1.0 / TEST_H)
        _assert_same(_both(stress_apply[a], args, (0,)))


def test_viscous_line_preconditioner_kernels_agree_with_their_serial_twins():
    from slmflow.flow.viscosity import LINE_ORDER, _line_factor, _line_solve
    f, U, rng = _scene()
    mu = 10.0 ** rng.uniform(*LOG10_MU, SHAPE)
    for a, order in enumerate(LINE_ORDER):
        dg = LINE_DIAG_SCALE * (1 + rng.random(U[a].shape))
        factors = [np.empty(U[a].shape) for _ in range(3)]
        args = (mu.transpose(order), dg.transpose(order), 1.0 / LINE_TEST_H ** 2,
                *(x.transpose(order) for x in factors))
        _assert_same(_both(_line_factor, args, (3, 4, 5)))
        _line_factor(*args)
        args = tuple(x.transpose(order) for x in (rng.random(U[a].shape), *factors, np.empty(U[a].shape)))
        _assert_same(_both(_line_solve, args, (4,)))


def test_surface_force_and_face_mean_kernels_agree_with_their_serial_twins():
    from slmflow.flow.marangoni import _marangoni
    from slmflow.flow.projection import _face_mean
    from slmflow.flow.recoil import _recoil
    f, U, rng = _scene()
    T = 1500 + 800 * rng.random(SHAPE)
    faces = [np.empty(u.shape) for u in U]
    cells = [np.empty(SHAPE) for _ in range(3)]
    _assert_same(_both(_marangoni, (f, T, rng.random(SHAPE), -2.6e-4, TEST_H, *cells), (5, 6, 7)))
    p_faces = [1e5 * rng.random(u.shape) for u in U]
    _assert_same(_both(_recoil, (f, *p_faces, TEST_H, *faces), (5, 6, 7)))
    for axis in range(3):
        _assert_same(_both(_face_mean, (T, axis, np.empty(U[axis].shape)), (2,)))


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_momentum_mass_fluxes_agree_with_their_serial_twins(axis):
    from slmflow.flow.momentum_advection import _mass_fluxes
    f, U, rng = _scene()
    c = (f > 0.5).astype(float)
    args = (U[axis], 0.01 * rng.random(U[axis].shape), c, axis, 0.3, 4420.0, 1.0, np.empty(U[axis].shape),
            np.empty(SHAPE))
    _assert_same(_both(_mass_fluxes, args, (7, 8)))
