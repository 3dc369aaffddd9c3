"""Energy closure of the melt stage, resume after an interruption, and the NaN guard."""

import numpy as np
import pytest
import xarray as xr

from slmflow.config import validate_scene
from slmflow.errors import NumericalError
from slmflow.io.checkpoint import read_checkpoint
from slmflow.stages.melt import restart_path, run_melt

from ..conftest import run_cli


def test_energy_closure_without_losses(tmp_path, small_scene_dict):
    ds = read_checkpoint(run_melt(validate_scene(small_scene_dict), tmp_path / "m.nc", progress=False))
    err = np.abs(ds["balance_error"].values).max()
    print(f"energy closure, no losses: max |error| = {err:.2e}")
    assert ds["pool_width"].values.max() > 0, "the case must melt"
    assert err <= 1e-6


def test_energy_closure_with_losses(tmp_path, small_scene_dict):
    small_scene_dict["physics"] = {"evaporation": True, "radiation": True, "convection": True}
    small_scene_dict["laser"]["power_W"] = 300
    ds = read_checkpoint(run_melt(validate_scene(small_scene_dict), tmp_path / "m.nc", progress=False))
    lost = ds["lost_energy"].values[-1]
    err = np.abs(ds["balance_error"].values).max()
    print(f"energy closure with losses: lost {lost:.3e} J of {ds['absorbed_energy'].values[-1]:.3e} J, max |error| = {err:.2e}")
    assert lost > 0 and ds["peak_T"].values.max() > 3133, "evaporation must be active"
    assert err <= 5e-3


def test_resume_matches_uninterrupted(tmp_path, small_scene_dict):
    sc = validate_scene(small_scene_dict)
    ref = read_checkpoint(run_melt(sc, tmp_path / "ref.nc", progress=False))
    out = tmp_path / "run.nc"
    with pytest.raises(KeyboardInterrupt):
        run_melt(sc, out, progress=False, halt_after=2)
    assert restart_path(out).exists() and not out.exists()
    mid = read_checkpoint(restart_path(out))
    assert 0 < mid.attrs["simulated_time_s"] < sc.t_end_s
    res = read_checkpoint(run_melt(sc, out, progress=False))
    assert not restart_path(out).exists()
    for v in ("state_T", "state_h", "T", "balance_error", "pool_width", "absorbed_energy"):
        xr.testing.assert_identical(ref[v], res[v])
    assert res.attrs["steps"] == ref.attrs["steps"]


def test_nan_guard_keeps_last_good_checkpoint(tmp_path, small_scene_dict):
    # restart points every 10 µs; no diagnostics in between (short sub-steps to meet them would damp the instability)
    small_scene_dict["numerics"].update(checkpoint_every_us=10, diagnostics_every_us=10)
    sc = validate_scene(small_scene_dict)
    unstable = sc.model_copy(update={"numerics": sc.numerics.model_copy(update={"cfl": 3.0})})  # bypasses validation
    out = tmp_path / "m.nc"
    with pytest.raises(NumericalError, match=r"step \d+ .*temperature field T"):
        run_melt(unstable, out, progress=False)
    assert not out.exists()
    good = read_checkpoint(restart_path(out), "melt")
    assert np.all(np.isfinite(good["state_T"].values)) and good.attrs["steps"] >= 1


def test_cli_melt_and_metrics(tmp_path, small_scene_dict):
    import json

    import yaml
    f = tmp_path / "scene.yaml"
    f.write_text(yaml.safe_dump(small_scene_dict))
    r = run_cli("melt", f, "--out", tmp_path / "m.nc")
    assert r.returncode == 0, r.stderr
    r = run_cli("metrics", tmp_path / "m.nc", "--out", tmp_path / "m.json")
    assert r.returncode == 0, r.stderr
    m = json.loads((tmp_path / "m.json").read_text())
    assert m["width_um"] > 0 and m["quasi_steady_samples"] > 0
    r = run_cli("melt", f, "--out", tmp_path / "m2.nc", "--in", tmp_path / "nonexistent.nc")
    assert r.returncode == 2 and "no such checkpoint" in r.stderr


def test_metal_at_the_lid_is_warned_about(tmp_path, small_scene_dict, caplog, monkeypatch):
    """The melt stage says when metal ends on the lid (the box is too low). A scene can't start with metal
    there (the config keeps a gas layer above the bed), so the count, unit-tested in
    tests/unit/test_melt_pool_size.py, is stubbed to 3 cells here."""
    import slmflow.stages.melt as stage
    small_scene_dict["numerics"]["t_end_us"] = 20
    monkeypatch.setattr(stage, "metal_at_lid", lambda alpha: 3)
    with caplog.at_level("WARNING", logger="slmflow"):
        run_melt(validate_scene(small_scene_dict), tmp_path / "m.nc", progress=False)
    assert any("lid in 3 cells" in r.getMessage() and "domain.size_um[2]" in r.getMessage() for r in caplog.records)
