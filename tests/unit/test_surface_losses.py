"""The interface density |∇α'| that carries the surface losses of Eq. 11 (surface_losses.interface_density)."""

import numpy as np

from slmflow.surface_losses import interface_density

H = 1e-5


def _dense(alpha):
    idx, g = interface_density(alpha, H)
    out = np.zeros(alpha.size)
    out[idx] = g
    return out.reshape(alpha.shape)


def test_equals_the_central_difference_where_alpha_is_monotone():
    """A tilted plane's fractions (monotone along every axis): the interior matches |∇α'| by central
    differences to round-off."""
    z, y, x = np.meshgrid(*(np.arange(n) for n in (12, 10, 9)), indexing="ij")
    alpha = np.clip(0.5 - (0.8 * z + 0.5 * y + 0.3 * x - 7.0) / 2.0, 0.0, 1.0)
    ref = np.sqrt(sum(gi ** 2 for gi in np.gradient(alpha, H)))
    inner = (slice(1, -1),) * 3
    np.testing.assert_allclose(_dense(alpha)[inner], ref[inner], rtol=1e-12, atol=1e-12 / H)


def test_a_one_cell_fragment_is_interface():
    """An isolated cell of metal fraction a: the central difference is 0 there (the loss would go to the
    gas beside it); the face jumps give √3·a/Δx in the fragment and a/(2Δx) in each of its six neighbours."""
    a = 0.156
    alpha = np.zeros((5, 5, 5))
    alpha[2, 2, 2] = a
    g = _dense(alpha)
    assert np.isclose(g[2, 2, 2], np.sqrt(3) * a / H, rtol=1e-12)
    for d in ((1, 0, 0), (0, 1, 0), (0, 0, 1)):
        for s in (1, -1):
            assert np.isclose(g[2 + s * d[0], 2 + s * d[1], 2 + s * d[2]], a / (2 * H), rtol=1e-12)
    assert np.count_nonzero(g) == 7


def test_a_flat_plate_has_one_cell_face_of_density():
    """A sharp flat plate: |∇α'| = 1/(2Δx) in the top metal cell and in the gas cell above, 0 elsewhere."""
    alpha = np.zeros((8, 4, 4))
    alpha[:5] = 1.0
    g = _dense(alpha)
    assert np.allclose(g[4], 0.5 / H) and np.allclose(g[5], 0.5 / H)
    assert np.count_nonzero(g) == 2 * 16
