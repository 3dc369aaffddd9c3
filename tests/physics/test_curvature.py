"""Height-function curvature (flow/curvature.py) on circles and spheres against κ = (dim − 1)/R. The
Laplace-pressure check of the static droplet needs κ within 2 % on D = 10 cells (40 µm at 4 µm), and
its spurious currents a κ that is uniform along the interface."""

import numpy as np
import pytest

from slmflow.flow.curvature import curvature
from slmflow.flow.plic import volume_fraction_of

#: Largest |κ − mean κ| / κ of any cut cell on the D = 20-cell sphere (4.9e-2 without the slope limit,
#: 1.4e-2 with it).
WORST_DEVIATION = 2e-2


def kappa_errors(D: float, dim: int, metal_inside: bool = True):
    R, N = D / 2, int(D + 10)
    x = np.arange(N) + 0.5
    c = N / 2 + 0.13                                   # off the grid's symmetry
    if dim == 3:
        phi = lambda X, Y, Z: R - np.sqrt((X - c) ** 2 + (Y - c + 0.21) ** 2 + (Z - c + 0.07) ** 2)  # noqa: E731
        f = volume_fraction_of(phi, 16, x, x, x, 1.0, 1.0, 1.0)
    else:
        phi = lambda X, Y, Z: R - np.sqrt((X - c) ** 2 + (Y - c + 0.21) ** 2)  # noqa: E731
        f = volume_fraction_of(phi, 16, x, x, np.array([0.5]), 1.0, 1.0, 1.0)
    if not metal_inside:
        f = 1.0 - f
    k = np.empty_like(f)
    small = curvature(f, 1.0, k)
    rel = k[~np.isnan(k)] / ((dim - 1) / R * (1 if metal_inside else -1)) - 1
    return float(rel.mean()), float(np.sqrt(np.mean(rel ** 2))), small, float(np.abs(rel - rel.mean()).max())


@pytest.mark.parametrize("dim, D", [(3, 10), (2, 25.6)])
def test_height_function_curvature_of_circles_and_spheres(dim, D):
    for inside in (True, False):                       # a droplet and a bubble: the sign follows n
        mean, rms, small, _ = kappa_errors(D, dim, inside)
        print(f"{dim}-D, D = {D} cells, metal {'inside' if inside else 'outside'}: mean κ error {mean:+.2e}, rms {rms:.2e}")
        assert small == 0
        assert abs(mean) <= 0.02
        assert rms <= 0.05


def test_curvature_error_falls_with_resolution():
    coarse, fine = kappa_errors(10, 2)[1], kappa_errors(25.6, 2)[1]
    print(f"2-D rms κ error: {coarse:.2e} (D = 10) → {fine:.2e} (D = 25.6)")
    assert fine < 0.5 * coarse


def test_curvature_is_uniform_on_a_small_sphere():
    """What drives spurious currents is κ's spread over the interface, not its mean (a uniform error only
    shifts the pressure). On D = 10 cells columns truncated before a pure end gave a spread of 2.0 %
    (−12 % near the diagonals); with pure ends and the fill over the 5×5×5 block it is 0.15 %."""
    mean, rms, _, _ = kappa_errors(10, 3)
    spread = (rms ** 2 - mean ** 2) ** 0.5
    print(f"3-D, D = 10 cells: κ spread about its mean {spread:.2e}")
    assert spread <= 5e-3


def test_no_cell_is_far_off_on_a_finer_sphere():
    """Near a body diagonal the heights' slopes reach 1 in both directions, where the 3×3 formula is off by
    ~(3Δ/R)² (−9.8 % for exact heights at the diagonal of R = 10 cells): on D = 20 cells one cell read
    κ 4.9 % off the mean (1.4 % now), which made the droplet's spurious currents grow with refinement.
    Cells steeper than curvature.MAX_SLOPE2 take the fill instead."""
    mean, _, small, worst = kappa_errors(20, 3)
    print(f"3-D, D = 20 cells: mean κ error {mean:+.2e}, largest deviation from the mean {worst:.2e}")
    assert small == 0
    assert worst <= WORST_DEVIATION


#: Small spheres: |mean κ error| bound and the rms bound, from the measured 2.4 % / 20.7 % (D = 4 cells) and
#: 0.5 % / 14.3 % (D = 6): the smoothed-normal curvature these bodies take is unbiased but noisy.
SMALL_MEAN_BOUND = 0.05
SMALL_RMS_BOUND = 0.25


@pytest.mark.parametrize("D", [4, 6])
def test_a_body_too_small_for_heights_still_has_its_curvature(D):
    """Under ~8 cells across few cut cells have heights; the fill gave κ = 0 to a D = 4-cell sphere (no
    surface tension) and one uniform value to a D = 6-cell one. Those cells now take ∇·n of the smoothed
    normals (curvature.FILL_MIN_SHARE): κ in every cut cell, near 2/R on average, for a droplet and a bubble."""
    for inside in (True, False):
        mean, rms, small, _ = kappa_errors(D, 3, inside)
        print(f"D = {D} cells, metal {'inside' if inside else 'outside'}: {small} cells from the normals, "
              f"mean κ error {mean:+.2e}, rms {rms:.2e}")
        assert small > 0
        assert abs(mean) <= SMALL_MEAN_BOUND
        assert rms <= SMALL_RMS_BOUND


def test_the_fill_is_kept_from_ten_cells_up():
    """The smoothed normals are a last resort: on D = 10 and 20 cells every cut cell still has heights or a
    neighbour's (the droplet tests' numbers stand)."""
    for D in (10, 20):
        assert kappa_errors(D, 3)[2] == 0
