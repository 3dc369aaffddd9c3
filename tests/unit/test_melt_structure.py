"""The shape of the melt model and its checkpoints (issue 29): operators built from the scene (off means
absent), limits() without side effects, the flow terms' interfaces, one state table for writing and
resuming, snapshots appended on disk."""

import numpy as np
import pytest
import xarray as xr

from slmflow.config import validate_scene
from slmflow.io.checkpoint import read_checkpoint
from slmflow.io.melt_checkpoint import SNAPSHOT_FIELDS, STATE_ATTRS, STATE_FIELDS, snapshots_path
from slmflow.melt_model import MeltModel
from slmflow.stages.melt import restart_path, run_melt


def test_operators_follow_the_scene(small_scene_dict):
    m = MeltModel(validate_scene(small_scene_dict))           # no losses, no flow
    assert [op.name for op in m.operators] == ["laser", "conduction"]
    small_scene_dict["physics"] = {"flow": True, "evaporation": True, "radiation": False, "convection": False}
    small_scene_dict["flow"] = {"lid": "absorbing"}
    m = MeltModel(validate_scene(small_scene_dict))
    assert [op.name for op in m.operators] == ["laser", "surface_losses", "conduction", "flow", "escaped_metal"]
    assert m.active_terms[:4] == ["laser", "evaporation", "conduction", "viscosity"]
    small_scene_dict["flow"] = {"vaporize_above_K": None}
    m = MeltModel(validate_scene(small_scene_dict))
    assert "escaped_metal" not in [op.name for op in m.operators], "nothing can escape: no operator"


def test_flow_terms_are_built_only_when_on(small_scene_dict):
    small_scene_dict["physics"] = {"flow": True, "marangoni": False, "recoil": False, "darcy": False}
    s = MeltModel(validate_scene(small_scene_dict)).flow.solver
    assert [t.name for t in s.face_forces] == ["surface_tension"] and s.dampings == []
    small_scene_dict["physics"] = {"flow": True}
    s = MeltModel(validate_scene(small_scene_dict)).flow.solver
    assert [(t.name, t.capillary) for t in s.face_forces] == [("surface_tension", True), ("marangoni", True),
                                                              ("recoil", False)]
    assert [t.name for t in s.dampings] == ["darcy"]


def test_limits_have_no_side_effects(small_scene_dict):
    """limits() reads what the last sync left; it no longer looks for the flow's box."""
    small_scene_dict["physics"]["flow"] = True
    m = MeltModel(validate_scene(small_scene_dict))
    nz, ny, nx = m.alpha.shape
    top = int(np.flatnonzero(m.alpha[:, 0, 0] > 0.5).max())
    m.T[top - 2:top + 1, ny // 2 - 2:ny // 2 + 2, nx // 2 - 2:nx // 2 + 2] = m.material.spec.liquidus_K + 100
    m.enthalpy[:] = m.conduction.enthalpy(m.T)
    before = m.limits()
    assert m.flow.box is None and m.limits() == before, "molten by hand: no box until the model is told"
    m.state_changed()
    assert m.flow.box is not None and set(m.limits()) > set(before)


def test_state_table_covers_the_restart_state(small_scene_dict):
    """Every array and scalar a resume restores is in the table, and the restart file holds exactly those
    (plus diagnostics), never the snapshots."""
    small_scene_dict["physics"]["flow"] = True
    m = MeltModel(validate_scene(small_scene_dict))
    names = {f.name for f in STATE_FIELDS if f.when(m)}
    assert names == {"alpha1", "state_T", "state_h", "state_k", "state_u", "state_v", "state_w", "state_p"}
    assert {"flow_steps", "flow_sweeps", "absorbed_J", "dt_rate_per_s"} <= {a.name for a in STATE_ATTRS}
    assert {f.name for f in SNAPSHOT_FIELDS} == {"T", "alpha1_snap", "particle_fraction_snap",
                                                  "particle_state_snap"}


def test_snapshots_are_appended_and_the_restart_file_stays_one_state(tmp_path, small_scene_dict):
    small_scene_dict["numerics"].update(t_end_us=100, checkpoint_every_us=10)
    sc = validate_scene(small_scene_dict)
    out = tmp_path / "m.nc"
    sizes = []
    for k in (1, 3, 6):
        with pytest.raises(KeyboardInterrupt):
            run_melt(sc, out, progress=False, halt_after=k if k == 1 else k - sizes[-1][0])
        rst = read_checkpoint(restart_path(out))
        assert "T" not in rst and "time" not in rst.dims
        with xr.open_dataset(snapshots_path(out)) as snap:
            n = snap.sizes["time"]
        assert n == int(rst.attrs["snapshots"])
        sizes.append((k, restart_path(out).stat().st_size, n))
    assert [s[2] for s in sizes] == [2, 4, 7]                   # the initial state, then one per checkpoint
    assert max(s[1] for s in sizes) < 1.2 * min(s[1] for s in sizes), "the restart file must not grow with snapshots"
    ds = read_checkpoint(run_melt(sc, out, progress=False))
    assert ds.sizes["time"] == 11 and not snapshots_path(out).exists() and not restart_path(out).exists()


def _reference_and_killed(sc, tmp_path):
    """An uninterrupted run of sc, and the output path of a second run killed after its first restart point."""
    ref = read_checkpoint(run_melt(sc, tmp_path / "ref.nc", progress=False))
    out = tmp_path / "run.nc"
    with pytest.raises(KeyboardInterrupt):
        run_melt(sc, out, progress=False, halt_after=1)
    return ref, out


def test_resume_over_a_snapshot_the_killed_run_appended(tmp_path, small_scene_dict):
    """Killed after appending a snapshot but before writing its restart point: the resumed run writes that
    snapshot again over the stray one and ends equal to an uninterrupted run."""
    small_scene_dict["numerics"].update(t_end_us=80, checkpoint_every_us=20)
    sc = validate_scene(small_scene_dict)
    ref, out = _reference_and_killed(sc, tmp_path)
    import netCDF4
    with netCDF4.Dataset(snapshots_path(out), "a") as nc:       # a stray record past the restart point
        i = nc.dimensions["time"].size
        nc["time"][i] = 1.0
        nc["T"][i] = np.full(nc["T"].shape[1:], -1.0, np.float32)
    res = read_checkpoint(run_melt(sc, out, progress=False))
    for v in ("T", "time", "state_T", "state_h", "balance_error", "T_peak"):
        xr.testing.assert_identical(ref[v], res[v])


def test_a_cut_snapshot_file_restarts_the_run_afresh(tmp_path, small_scene_dict):
    """A snapshot file cut short (a disk that filled up): the run says so, starts afresh and still ends equal
    to an uninterrupted run; nothing is lost but the time spent."""
    small_scene_dict["numerics"].update(t_end_us=60, checkpoint_every_us=20)
    sc = validate_scene(small_scene_dict)
    ref, out = _reference_and_killed(sc, tmp_path)
    snap = snapshots_path(out)
    snap.write_bytes(snap.read_bytes()[:1500])
    res = read_checkpoint(run_melt(sc, out, progress=False))
    for v in ("T", "state_T", "balance_error"):
        xr.testing.assert_identical(ref[v], res[v])
