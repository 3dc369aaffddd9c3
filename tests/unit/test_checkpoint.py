"""Checkpoints: exact round trip, CF attributes, atomic write, clear errors on foreign/cut files."""

import numpy as np
import pytest
import xarray as xr

from slmflow.config import validate_scene
from slmflow.errors import InputError
from slmflow.io.checkpoint import REQUIRED_ATTRS, read_checkpoint, write_checkpoint
from slmflow.stages.melt import run_melt


@pytest.fixture
def melt_file(tmp_path, small_scene_dict):
    small_scene_dict["numerics"]["t_end_us"] = 60
    return run_melt(validate_scene(small_scene_dict), tmp_path / "melt.nc", progress=False)


def test_round_trip_exact(tmp_path, melt_file):
    ds = read_checkpoint(melt_file, "melt")
    for a in REQUIRED_ATTRS:
        assert a in ds.attrs
    out = write_checkpoint(ds, tmp_path / "copy.nc")
    back = read_checkpoint(out, "melt")
    xr.testing.assert_identical(ds, back)
    assert back["state_T"].dtype == np.float64


def test_cf_coordinates(melt_file):
    ds = read_checkpoint(melt_file)
    for a in "xyz":
        assert ds[a].attrs["units"] == "m" and ds[a].attrs["axis"] == a.upper()
    assert ds["time"].attrs["units"] == "s" and ds["T"].dims == ("time", "z", "y", "x")
    assert ds.attrs["Conventions"].startswith("CF")


def test_truncated_and_foreign_files(tmp_path, melt_file):
    cut = tmp_path / "cut.nc"
    cut.write_bytes(melt_file.read_bytes()[:2000])
    with pytest.raises(InputError, match="truncated or foreign"):
        read_checkpoint(cut)
    foreign = tmp_path / "foreign.nc"
    xr.Dataset({"a": ("x", np.arange(3.0))}).to_netcdf(foreign)
    with pytest.raises(InputError, match="not an slmflow checkpoint"):
        read_checkpoint(foreign)
    with pytest.raises(InputError, match="stage = 'melt'; expected 'pack'"):
        read_checkpoint(melt_file, "pack")


def test_atomic_write_leaves_no_half_file(tmp_path):
    class Boom(xr.Dataset):
        __slots__ = ()

        def to_netcdf(self, *a, **k):
            raise RuntimeError("disk full")
    target = tmp_path / "x.nc"
    with pytest.raises(RuntimeError):
        write_checkpoint(Boom({"a": ("x", np.arange(3.0))}), target)
    assert not target.exists() and not list(tmp_path.iterdir())


@pytest.mark.parametrize("umask", [0o022, 0o077])
def test_outputs_take_the_users_umask(tmp_path, umask):
    """A checkpoint is readable as any file the user creates (mkstemp alone made every output 0600)."""
    import os
    old = os.umask(umask)
    try:
        out = write_checkpoint(xr.Dataset({"a": ("x", np.arange(3.0))}), tmp_path / "x.nc")
    finally:
        os.umask(old)
    assert out.stat().st_mode & 0o777 == 0o666 & ~umask
