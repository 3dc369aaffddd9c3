"""Surface metrics of a solidified track (metrics.surface_metrics) on a synthetic checkpoint, and the
domain-bound flag."""

import numpy as np
import pytest
import xarray as xr

from slmflow.config import validate_scene


def test_sections_of_a_synthetic_checkpoint(small_scene_dict):
    """A plate raised by 6 µm and rippled (3 µm, 40 µm wavelength) along x, as VOF fractions: every section
    (centre line and ±20 µm) reads d_m, the ripple's spacing and amplitude within 1 %; the window is the
    track less half a beam diameter at each end."""
    from slmflow.metrics import surface_metrics
    small_scene_dict["domain"].update(size_um=[600, 160, 120], cell_um=2)
    small_scene_dict["laser"]["radius_um"] = 20
    small_scene_dict["scan"].update(start_um=[60, 80], length_um=480)
    small_scene_dict["surface"] = {"section_offsets_um": [-20, 0, 20]}
    sc = validate_scene(small_scene_dict)
    nz, ny, nx = sc.domain.shape
    dx = sc.cell_m
    x, y = (np.arange(nx) + 0.5) * dx, (np.arange(ny) + 0.5) * dx
    rise, amp, spacing = 6e-6, 3e-6, 40e-6
    height = np.full((ny, nx), sc.domain.substrate_um * 1e-6)
    height[:, :] += rise + amp * np.sin(2 * np.pi * x / spacing)
    z_top = (np.arange(nz) + 1) * dx
    alpha = np.clip((height[None] - (z_top[:, None, None] - dx)) / dx, 0, 1)   # column metal = height
    ds = xr.Dataset({"alpha1": (("z", "y", "x"), alpha)}, coords={"x": x, "y": y})
    m = surface_metrics(ds, sc)
    assert len(m["sections"]) == 3 and [r["offset_um"] for r in m["sections"]] == [-20, 0, 20]
    for r in m["sections"]:
        assert r["evaluation_length_um"] == pytest.approx(480 - 40, abs=2 * dx * 1e6)
        assert r["d_m_um"] == pytest.approx(rise * 1e6, rel=0.01)
        assert r["ripple_spacing_um"] == pytest.approx(spacing * 1e6, rel=0.01)
        assert r["ripple_amplitude_um"] == pytest.approx(amp * 1e6, rel=0.01)
        assert r["ra_um"] == pytest.approx(2 * amp / np.pi * 1e6, rel=0.03)     # 11 periods: the ends matter little
        assert r["steady"] and np.isnan(r["continuity"])                      # a bare plate has no track to break
    assert m["height_change_um"] == m["sections"][1]["d_m_um"]


def _two_tracks(d, hatch_um=60, cell_um=2, powder=False):
    """A two-track scene (beam radius 20 µm, centre lines at y = 60 and 60 + hatch µm) over a 300 × 200 µm plate,
    and a maker of a synthetic checkpoint whose surface stands `height` [m, (y, x)] as VOF fractions; also
    (x, y) of the cell centres."""
    d["domain"].update(size_um=[300, 200, 120], cell_um=cell_um, **({"powder_layer_um": 20} if powder else {}))
    d["physics"]["powder"] = powder
    d["laser"]["radius_um"] = 20
    d["scan"].update(start_um=[40, 60], length_um=220, tracks=2, hatch_um=hatch_um)
    sc = validate_scene(d)
    nz, ny, nx = sc.domain.shape
    dx = sc.cell_m
    x, y = (np.arange(nx) + 0.5) * dx, (np.arange(ny) + 0.5) * dx
    z_top = (np.arange(nz) + 1) * dx

    def checkpoint(height, **attrs):
        alpha = np.clip((height[None] - (z_top[:, None, None] - dx)) / dx, 0, 1)
        return xr.Dataset({"alpha1": (("z", "y", "x"), alpha)}, coords={"x": x, "y": y}, attrs=attrs)
    return sc, x, y, checkpoint


def test_step_height_between_two_tracks(small_scene_dict):
    """Two tracks 60 µm apart whose surfaces stand 4 and 10 µm above the plate: a 6 µm step."""
    from slmflow.metrics import surface_metrics
    sc, x, y, checkpoint = _two_tracks(small_scene_dict)
    height = np.full((y.size, x.size), sc.domain.substrate_um * 1e-6)
    height[(y > 40e-6) & (y < 80e-6)] += 4e-6
    height[(y > 100e-6) & (y < 140e-6)] += 10e-6
    m = surface_metrics(checkpoint(height), sc)
    assert [round(r["d_m_um"], 6) for r in m["sections"]] == [4.0, 10.0]
    assert m["step_height_um"] == pytest.approx(6.0, rel=1e-9)
    assert np.isnan(m["seam_continuity"]) and np.isnan(m["seam_depth_um"])   # a bare plate: no tracks to join


def test_seam_between_two_powder_tracks(small_scene_dict):
    """Two 10 µm powder tracks 60 µm apart joined by a 10 µm bridge over the first 60 % of the evaluation
    window and by nothing after it: the seam is present over 0.6 of it and 4 µm below the tracks on average;
    joined all along, 1 and 0."""
    from slmflow.metrics import surface_metrics, track_lines
    sc, x, y, checkpoint = _two_tracks(small_scene_dict, powder=True)
    tl = track_lines(sc)

    def measured(bridge_to):
        height = np.full((y.size, x.size), sc.domain.substrate_um * 1e-6)
        height[(y > 40e-6) & (y < 140e-6)] += 10e-6
        height[np.ix_((y > 80e-6) & (y < 100e-6), x >= bridge_to)] -= 10e-6
        return surface_metrics(checkpoint(height), sc)
    m = measured(tl.lo + 0.6 * (tl.hi - tl.lo))
    assert m["seam_continuity"] == pytest.approx(0.6, rel=0.01)
    assert m["seam_depth_um"] == pytest.approx(4.0, rel=0.01)
    m = measured(np.inf)
    assert m["seam_continuity"] == 1.0 and m["seam_depth_um"] == pytest.approx(0.0, abs=1e-9)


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


def test_surfaces_side_by_side_figure(small_scene_dict, tmp_path):
    """`slmflow plot surfaces` draws the surface.nc of two two-track cases (hatch 60 and 40 µm) in one figure;
    another plot kind given two inputs exits 2 with one line and writes nothing."""
    import copy
    import json

    from slmflow.io.checkpoint import write_checkpoint
    from slmflow.metrics import surface_dataset, surface_field
    from ..conftest import run_cli
    files = []
    for hatch in (60, 40):
        d = copy.deepcopy(small_scene_dict)
        sc, x, y, checkpoint = _two_tracks(d, hatch_um=hatch, cell_um=4, powder=True)
        height = np.full((y.size, x.size), sc.domain.substrate_um * 1e-6)
        height[(y > 40e-6) & (y < 80e-6 + hatch * 1e-6)] += 8e-6
        ds = checkpoint(height, config_json=json.dumps(d), simulated_time_s=3e-4, steps=10)
        files.append(tmp_path / f"surface{hatch}.nc")
        write_checkpoint(surface_dataset(ds, surface_field(ds, sc)), files[-1])
    fig = tmp_path / "surfaces.png"
    r = run_cli("plot", "surfaces", *files, "--out", fig)
    assert r.returncode == 0, r.stderr
    assert fig.stat().st_size > 1000
    other = tmp_path / "surface.png"
    r = run_cli("plot", "surface", *files, "--out", other)
    assert r.returncode == 2 and "give one input file" in r.stderr and "Traceback" not in r.stderr
    assert not other.exists()
