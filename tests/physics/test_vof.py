"""Geometric VOF (flow/plic.py, flow/vof.py): PLIC volume relations, and the reversed single vortex of
VALIDATION.md (Basilisk's src/test/reversed.c setup) against its published E1, with volume conserved to
round-off and fractions bounded."""

import numpy as np
import pytest

from slmflow.flow.plic import _alpha_half, _volume_half, mycs_normal, plane_alpha, plane_volume, volume_fraction_of
from slmflow.verification import vof as vof_cases
from slmflow.flow.vof import MAX_SWEEP_COURANT, VOFAdvection


def test_plane_volume_matches_hand_worked_cases_and_inverts():
    # corner tetrahedron x + 2y + 4z ≤ a for a < 1: a³ / (6·1·2·4)
    assert plane_volume(1.0, 2.0, 4.0, 0.5) == pytest.approx(0.5 ** 3 / 48, rel=1e-14)
    # axis-aligned and 2-D (one zero component) planes
    assert plane_volume(0.0, 0.0, 1.0, 0.3) == pytest.approx(0.3, rel=1e-14)
    assert plane_volume(1.0, 1.0, 0.0, 0.5) == pytest.approx(0.125, rel=1e-14)
    assert plane_volume(-1.0, 0.0, 0.0, -0.25) == pytest.approx(0.75, rel=1e-14)  # x ≥ 0.25
    # symmetry V(m, α) + V(−m, −α) = 1, and the inverse
    rng = np.random.default_rng(1)
    for _ in range(200):
        m = rng.normal(size=3)
        f = rng.uniform(0.001, 0.999)
        a = plane_alpha(*m, f)
        assert plane_volume(*m, a) == pytest.approx(f, abs=1e-13)
        assert plane_volume(*m, a) + plane_volume(*(-m), -a) == pytest.approx(1.0, abs=1e-13)


#: Two ulps of 1: the round-off of a fraction 1 − f.
ROUNDOFF_OF_ONE = 4.5e-16


def test_the_volume_inverse_is_exact_on_every_piece():
    """_alpha_half inverts the volume formula to round-off on each of its pieces (corner, quadratic, cubic,
    linear), for 2-D (m1 = 0) and axis-aligned planes, equal components and fractions down to 1e-12; and
    plane_alpha keeps the volume of tiny fractions to 1e-8 of itself, and of 1 − f to the round-off of 1
    (the Newton from α = f alone, stopping at an absolute 1e-15, left 1e-3 of a 1e-12 fraction)."""
    rng = np.random.default_rng(3)
    for case in range(2000):
        m = np.sort(np.abs(rng.normal(size=3)))
        if case % 4 == 0:
            m[0] = 0.0
        elif case % 4 == 1:
            m[:2] = 0.0
        elif case % 4 == 2:
            m[1] = m[2]
        m /= m.sum()
        v = rng.uniform(0.0, 0.5) if case % 5 else 10.0 ** rng.uniform(-12, -1)
        assert abs(_volume_half(*m, _alpha_half(*m, v)) - v) <= 1e-13 * max(v, 1e-3)
        n = rng.normal(size=3) * np.where(rng.random(3) < 0.2, 0.0, 1.0) + np.array([0.0, 0.0, 1e-3])
        f = 10.0 ** rng.uniform(-12, -1)
        for ff in (f, 1.0 - f):
            assert abs(plane_volume(*n, plane_alpha(*n, ff)) - ff) <= 1e-8 * f + ROUNDOFF_OF_ONE


def test_mycs_normal_of_a_plane_is_exact():
    # fractions of the plane 0.3x + 0.2y + 0.5z = c, through a 3×3×3 block of unit cells
    n = np.array([0.3, 0.2, 0.5])
    f = np.zeros((3, 3, 3))
    for i in range(3):
        for j in range(3):
            for k in range(3):
                f[i, j, k] = plane_volume(*n, 1.5 - n @ (i, j, k))
    m = np.array(mycs_normal(f, 1, 1, 1))
    assert m == pytest.approx(n / np.abs(n).sum(), abs=1e-12)


@pytest.mark.parametrize("N, E1_max", [(64, 1.1e-2), (128, 1.6e-3)])
def test_reversed_vortex_error_volume_and_bounds(N, E1_max):
    # Basilisk's PLIC with directional splitting: E1 = 1.09e-2 (64²), 1.60e-3 (128²)
    r = vof_cases.reversed_vortex(N)
    E1, dvol, fmin, fmax, courant = r["E1"], r["volume_rel_error"], r["alpha_min"], r["alpha_max"], r["max_sweep_courant"]
    print(f"reversed vortex {N}²: E1 = {E1:.3e} (≤ {E1_max:g}), volume error {dvol:.1e}, "
          f"α in [{fmin:.1e}, 1 + {fmax - 1:.1e}], sweep Courant ≤ {courant:.3f}")
    assert courant <= MAX_SWEEP_COURANT + 1e-12
    assert E1 <= E1_max
    assert dvol <= 1e-10
    assert fmin >= -1e-12 and fmax <= 1 + 1e-12


def test_3d_sphere_translation_conserves_volume_and_keeps_shape():
    # a sphere carried diagonally by a uniform field, then back; the box's wall faces carry no flow
    N, h = 24, 1.0 / 24
    x = (np.arange(N) + 0.5) * h
    sphere = lambda X, Y, Z: 0.2 - np.sqrt((X - 0.35) ** 2 + (Y - 0.35) ** 2 + (Z - 0.35) ** 2)  # noqa: E731
    f = volume_fraction_of(sphere, 8, x, x, x, h, h, h)
    f0 = f.copy()
    adv = VOFAdvection((N, N, N), (h, h, h))
    U = 1.0
    u, v, w = (np.full(s, U) for s in ((N + 1, N, N), (N, N + 1, N), (N, N, N + 1)))
    u[0], u[-1] = 0.0, 0.0
    v[:, 0], v[:, -1] = 0.0, 0.0
    w[:, :, 0], w[:, :, -1] = 0.0, 0.0
    # uniform interior flow with zero wall faces is not divergence-free at the walls, but the sphere
    # never reaches them: its cells see a uniform field
    dt = 0.4 * h / U
    n = round(0.3 / (U * dt))
    for sign in (1.0, -1.0):
        for _ in range(n):
            adv.step(f, sign * u, sign * v, sign * w, dt)
    E1 = np.abs(f - f0).sum() * h ** 3
    print(f"3-D sphere out and back ({2 * n} steps, 24³): E1 = {E1:.2e} of volume {f0.sum() * h ** 3:.3e}")
    assert abs(f.sum() - f0.sum()) / f0.sum() <= 1e-10
    assert f.min() >= -1e-12 and f.max() <= 1 + 1e-12
    assert E1 <= 0.05 * f0.sum() * h ** 3
