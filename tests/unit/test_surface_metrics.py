"""Surface metrics of a solidified track (metrics.surface_metrics): a synthetic plate whose centre line
carries a ripple of known spacing and amplitude on a raised track."""

import numpy as np
import pytest
import xarray as xr

from slmflow.config import validate_scene
from slmflow.laser import ScanPath


def test_ripple_spacing_amplitude_and_height_change(small_scene_dict):
    from slmflow.metrics import surface_metrics
    small_scene_dict["domain"].update(size_um=[600, 160, 120], cell_um=2)
    small_scene_dict["laser"]["radius_um"] = 20
    small_scene_dict["scan"].update(start_um=[60, 80], length_um=480)
    sc = validate_scene(small_scene_dict)
    nz, ny, nx = sc.domain.shape
    dx = sc.cell_m
    x = (np.arange(nx) + 0.5) * dx
    rise, amp, spacing = 6e-6, 3e-6, 40e-6
    height = np.full((ny, nx), sc.domain.substrate_um * 1e-6)
    height[:, :] += rise + amp * np.sin(2 * np.pi * x / spacing)
    z_top = (np.arange(nz) + 1) * dx
    alpha = np.clip((height[None] - (z_top[:, None, None] - dx)) / dx, 0, 1)   # column metal = height
    ds = xr.Dataset({"alpha1": (("z", "y", "x"), alpha)}, coords={"x": x})
    m = surface_metrics(ds, sc, ScanPath.from_scene(sc))
    print(m)
    assert m["height_change_um"] == pytest.approx(rise * 1e6, abs=0.3)
    assert m["ripple_spacing_um"] == pytest.approx(spacing * 1e6, rel=0.1)
    assert m["ripple_amplitude_um"] == pytest.approx(amp / np.sqrt(2) * 1e6, rel=0.1)


def test_domain_bound_flags_a_pool_at_the_sides_or_metal_at_the_lid(small_scene_dict):
    """A pool as wide as the domain, or spatter left in the top cell layer, makes the row the domain's."""
    from slmflow.metrics import domain_bound
    sc = validate_scene(small_scene_dict)
    Lx, Ly, _ = sc.domain.size_um
    nz, ny, nx = sc.domain.shape
    alpha = np.zeros((nz, ny, nx))
    alpha[: int(sc.domain.substrate_um / sc.domain.cell_um)] = 1.0
    ds = xr.Dataset({"alpha1": (("z", "y", "x"), alpha)})
    assert not domain_bound(ds, sc, 0.5 * Ly, 0.5 * Lx)
    assert domain_bound(ds, sc, Ly, 0.5 * Lx)
    assert domain_bound(ds, sc, 0.5 * Ly, Lx - 0.5 * sc.domain.cell_um)
    alpha[-1, 3, 4] = 0.7                                   # a splash on the lid
    assert domain_bound(ds, sc, 0.5 * Ly, 0.5 * Lx)
