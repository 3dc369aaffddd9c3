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
