"""Checkpoints: exact round trip, CF attributes, atomic write, clear errors on foreign/cut files."""

import os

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


def test_wall_clock_restart_point_resumes_to_the_bit(tmp_path, small_scene_dict, caplog):
    """A run with one checkpoint at its end still leaves restart points by wall-clock time: killed (SIGKILL)
    once one exists, it resumes from it and ends equal to an uninterrupted run."""
    import signal
    import subprocess
    import time

    import yaml

    from ..conftest import BIN
    small_scene_dict["numerics"].update({"t_end_us": 200, "checkpoint_every_us": 200, "restart_every_min": 1e-4})
    scene = tmp_path / "s.yaml"
    scene.write_text(yaml.safe_dump(small_scene_dict))
    out = tmp_path / "melt.nc"
    proc = subprocess.Popen([str(BIN / "slmflow"), "melt", scene, "--out", out, "--no-progress"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    restart = tmp_path / "melt.restart.nc"
    t0 = time.monotonic()
    while not restart.exists() and proc.poll() is None and time.monotonic() - t0 < 300:
        time.sleep(0.01)
    time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert restart.exists() and not out.exists(), "killed between two wall-clock restart points"
    ds = read_checkpoint(restart, "melt")
    t_restart = float(ds.attrs["simulated_time_s"])
    assert 0 < t_restart < 200e-6
    sc = validate_scene(small_scene_dict)
    with caplog.at_level("INFO", logger="slmflow.melt"):
        run_melt(sc, out, progress=False)
    assert f"at t = {t_restart * 1e6:.3f} µs" in caplog.text, "it resumed from the wall-clock restart point"
    ref = run_melt(sc, tmp_path / "ref.nc", progress=False)
    with xr.open_dataset(out) as a, xr.open_dataset(ref) as b:
        for name in ("state_T", "state_h", "alpha1", "T", "pool_width", "absorbed_energy"):
            assert np.array_equal(a[name].values, b[name].values), name
        assert a.attrs["steps"] == b.attrs["steps"]


@pytest.mark.parametrize("flow", [False, True])
def test_state_table_resumes_at_any_step(small_scene_dict, flow):
    """Restored from its state table after any step (not only at a checkpoint time: the wall-clock restart
    points fall between them), a model takes the same next step to the bit as the one it was saved from.
    The bed's top cells hold fractional metal (0 < α' < 1), where the conduction kernel's k and k(T)
    recomputed from T differ in the last bits: the state keeps k."""
    from slmflow.io.melt_checkpoint import restore_state, state_arrays, state_attrs
    from slmflow.melt_model import MeltModel

    small_scene_dict["laser"]["power_W"] = 150
    small_scene_dict["physics"]["flow"] = flow
    sc = validate_scene(small_scene_dict)
    m = MeltModel(sc)
    alpha = m.alpha.copy()
    top = int(sc.domain.substrate_um / sc.domain.cell_um)
    alpha[top - 1] = np.random.default_rng(3).uniform(0.2, 0.9, alpha[top - 1].shape)
    m = MeltModel(sc, alpha=alpha)
    steps, resumed = 0, 0
    while m.time < 120e-6:
        arrays = {k: (dims, np.array(v, copy=True)) for k, (dims, v, _) in state_arrays(m).items()}
        ds = xr.Dataset(arrays, attrs=dict(state_attrs(m), simulated_time_s=m.time, steps=m.steps))
        twin = MeltModel(sc, material=m.material, tables=m.tables, alpha=alpha)
        restore_state(twin, ds)
        dt = m.stable_dt()
        assert twin.stable_dt() == dt
        m.step(dt)
        twin.step(dt)
        steps += 1
        assert np.array_equal(m.T, twin.T) and np.array_equal(m.enthalpy, twin.enthalpy), f"step {steps}"
        if flow and m.flow.flow_steps:
            resumed += 1
            assert np.array_equal(m.alpha, twin.alpha) and np.array_equal(m.flow.state.U[2], twin.flow.state.U[2])
    assert steps > 100 and (resumed > 20 or not flow)


def test_moving_powder_resumes_from_its_state_table():
    """With moving particles the state table holds their motion (positions, velocities, where each was last
    voxelised, the last fluid force and stiffness): restored after any step of a 300 W track over a touching
    bed, once the melt flows and pushes them, the next step is the same to the bit."""
    from slmflow.io.melt_checkpoint import restore_state, state_arrays, state_attrs
    from slmflow.melt_model import MeltModel
    from slmflow.verification.powder import lattice_bed, powder_track_scene

    d = powder_track_scene(t_end_us=40.0)
    d["physics"]["particle_motion"] = True
    sc = validate_scene(d)
    bed = lattice_bed((160, 160), 80, 30)
    m = MeltModel(sc, particles=bed)
    checked = 0
    while m.time < 30e-6:
        if m.motion.awake.any() and m.flow.box is not None and m.motion.force.any():
            arrays = {k: (dims, np.array(v, copy=True)) for k, (dims, v, _) in state_arrays(m).items()}
            ds = xr.Dataset(arrays, attrs=dict(state_attrs(m), simulated_time_s=m.time, steps=m.steps))
            twin = MeltModel(sc, material=m.material, tables=m.tables, particles=lattice_bed((160, 160), 80, 30))
            restore_state(twin, ds)
            dt = m.stable_dt()
            m.step(dt)
            twin.step(dt)
            assert np.array_equal(m.T, twin.T) and np.array_equal(m.powder.p.pos, twin.powder.p.pos)
            checked += 1
            if checked == 3:
                break
        else:
            m.step(m.stable_dt())
    assert checked == 3
