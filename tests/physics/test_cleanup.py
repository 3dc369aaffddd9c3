"""The cleanup stage (issue 31 §2): suspended metal removed, booked, and the run's metal budget closed."""

import numpy as np
import pytest
import xarray as xr

from slmflow.config import validate_scene
from slmflow.io.checkpoint import read_checkpoint, write_checkpoint
from slmflow.stages.cleanup import run_cleanup
from slmflow.stages.melt import run_melt

from ..conftest import run_cli


@pytest.fixture
def melted(tmp_path, small_scene_dict):
    small_scene_dict["numerics"] = {"t_end_us": 50, "checkpoint_every_us": 50}
    out = tmp_path / "melt.nc"
    run_melt(validate_scene(small_scene_dict), out, progress=False)
    return out


def test_nothing_to_remove_budget_closes(melted, tmp_path):
    ds = run_cleanup(melted, tmp_path / "cleanup.nc")
    assert ds.attrs["removed_pieces"] == 0 and ds.attrs["removed_volume_m3"] == 0.0
    assert abs(ds.attrs["metal_budget_error"]) < 1e-14
    with xr.open_dataset(melted) as m:
        assert np.array_equal(ds["alpha1"].values, m["alpha1"].values)


def test_floating_droplets_removed_and_booked(melted, tmp_path):
    """Two blobs in the gas (one partly filled) are removed at their own temperature; the part is untouched;
    the volume and the enthalpy removed are the blobs'; the budget closes to round-off."""
    ds = read_checkpoint(melted, "melt").copy(deep=True)
    a, h, T = ds["alpha1"].values, ds["state_h"].values, ds["state_T"].values
    part = a.copy()
    nz = a.shape[0]
    a[nz - 3, 2:4, 2:4] = 1.0
    a[nz - 2, 10, 20] = 0.3
    blob = (a != part)
    dV = float((a - part).sum()) * (10e-6) ** 3
    h0 = h.copy()
    h[blob] += 1e9 * a[blob]            # the blobs carry metal enthalpy
    T[blob] = 2000.0
    ds.attrs["initial_metal_volume_m3"] = float(ds.attrs["initial_metal_volume_m3"]) + dV
    bad = tmp_path / "spatter.nc"
    write_checkpoint(ds, bad)
    out = run_cleanup(bad, tmp_path / "cleanup.nc")
    assert out.attrs["removed_pieces"] == 2
    assert out.attrs["removed_volume_m3"] == pytest.approx(dV, rel=1e-12)
    assert np.array_equal(out["alpha1"].values, part)
    assert abs(out.attrs["metal_budget_error"]) < 1e-12
    assert out.attrs["removed_peak_T_K"] == 2000.0 and out.attrs["removed_mass_kg"] > 0
    assert np.allclose(out["state_h"].values[~blob], h0[~blob])


def test_cleanup_refuses_an_incomplete_run(melted, tmp_path):
    ds = read_checkpoint(melted, "melt").copy()
    ds.attrs["complete"] = 0
    cut = tmp_path / "cut.nc"
    write_checkpoint(ds, cut)
    r = run_cli("cleanup", cut, "--out", tmp_path / "c.nc")
    assert r.returncode == 2 and "not complete" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "c.nc").exists()


def test_replace_puts_fixed_particles_on_the_exposed_surface_only(melted, tmp_path):
    """A bead of 3 × 3 cells along x on the plate: its exposed cells (top, sides and ends; not the middle
    row of its two lower layers, which the plate and the bead enclose; nothing below the plate's top) become
    fixed spheres of diameter Δx; the layer stage can read it."""
    from slmflow.io.particles import read_particles
    from slmflow.stages.replace import run_replace
    ds = read_checkpoint(melted, "melt").copy(deep=True)
    a = ds["alpha1"].values
    k0 = 8                                   # the plate's top is 80 µm: cells 8, 9, 10 above it
    a[k0:k0 + 3, 6:9, 5:25] = 1.0            # the bead: 3 high, 3 wide, 20 long
    ds.attrs["initial_metal_volume_m3"] = float(a.sum()) * 1e-15
    bead = tmp_path / "bead.nc"
    write_checkpoint(ds, bead)
    run_cleanup(bead, tmp_path / "cleanup.nc")
    counts = run_replace(tmp_path / "cleanup.nc", tmp_path / "replace.nc")
    inner = 2 * 18                           # the middle row of the lower two layers, less its two end cells
    assert counts["replaced_particles"] == 3 * 3 * 20 - inner and counts["carried_particles"] == 0
    p, rds = read_particles(tmp_path / "replace.nc")
    assert p.fixed.all() and np.allclose(p.rad, 5e-6)
    assert p.pos[:, 2].min() > 80e-6 and float(rds.attrs["layer_top_m"]) == pytest.approx(80e-6)


def test_replace_carries_the_unmelted_powder_in_the_bed_frame(tmp_path):
    """After a powder melt, the particles that did not melt come back at their positions in the bed's frame."""
    from slmflow.dem.engine import Particles
    from slmflow.io.particles import read_particles, write_particles
    from slmflow.stages.replace import run_replace

    from .test_powder_melting import one_particle_scene
    r = 18e-6
    bed = Particles.create([[60e-6, 60e-6, 158.01e-6], [110e-6, 60e-6, 158.01e-6], [20e-6, 100e-6, 158.01e-6]],
                           [r, r, r], 4420.0)
    write_particles(bed, tmp_path / "bed.nc", "pack", "{}", 140e-6, layer_top_m=200e-6)   # its plate 100 µm higher
    run_melt(validate_scene(one_particle_scene()), tmp_path / "melt.nc", powder=tmp_path / "bed.nc", progress=False)
    run_cleanup(tmp_path / "melt.nc", tmp_path / "cleanup.nc")
    counts = run_replace(tmp_path / "cleanup.nc", tmp_path / "replace.nc")
    p, rds = read_particles(tmp_path / "replace.nc")
    powder = ~p.fixed
    assert counts["carried_particles"] == 2 and powder.sum() == 2
    assert np.allclose(p.pos[powder], bed.pos[1:], atol=1e-12) and list(p.pid[powder]) == [1, 2]
    assert float(rds.attrs["substrate_top_m"]) == pytest.approx(140e-6)
    assert float(rds.attrs["layer_top_m"]) == pytest.approx(200e-6)


def test_replace_of_a_bare_plate_track_is_an_empty_bed(melted, tmp_path):
    """A conduction track leaves nothing above the plate: the replace checkpoint holds no particles and the
    layer stage can still read it."""
    from slmflow.io.particles import read_particles
    from slmflow.stages.replace import run_replace
    run_cleanup(melted, tmp_path / "cleanup.nc")
    assert run_replace(tmp_path / "cleanup.nc", tmp_path / "replace.nc")["replaced_particles"] == 0
    p, _ = read_particles(tmp_path / "replace.nc")
    assert p.n == 0
