"""The melt stage with physics.flow: a coarse 100 W track on a bare plate (issue 3 §2, §4, §5) — metal
volume and energy closed, α1 bounded, no flow step before the plate melts, flow only in the active
region, the time-step controller cutting an oversized request, and a resumed run matching an
uninterrupted one."""

import numpy as np
import pytest
import xarray as xr

from slmflow.config import validate_scene
from slmflow.io.checkpoint import read_checkpoint
from slmflow.melt_model import MeltModel
from slmflow.stages.melt import restart_path, run_melt


@pytest.fixture
def flow_scene(small_scene_dict):
    small_scene_dict["physics"]["flow"] = True
    small_scene_dict["numerics"].update(t_end_us=100, checkpoint_every_us=25)
    return small_scene_dict


def test_flow_track_conserves_metal_and_energy(tmp_path, flow_scene):
    ds = read_checkpoint(run_melt(validate_scene(flow_scene), tmp_path / "m.nc", progress=False))
    a0 = ds["alpha1_snap"].values[0].astype(float)          # the initial plate: exactly 0 or 1
    a = ds["alpha1"].values
    drift = abs(a.sum() - a0.sum()) / a0.sum()
    err = np.abs(ds["balance_error"].values).max()
    steps, flow_steps = ds.attrs["steps"], ds.attrs["flow_steps"]
    active = ds.attrs["flow_active_cells"] / flow_steps / ds.attrs["cells"]
    print(f"metal volume drift {drift:.1e}; α1 in [{a.min():.1e}, {a.max() - 1:+.1e} + 1]; energy closure "
          f"{err:.1e}; {flow_steps} flow steps of {steps}; active region {active:.0%} of the grid; "
          f"max speed {ds['max_speed'].values.max():.2f} m/s")
    assert drift <= 1e-10
    assert a.min() >= -1e-12 and a.max() <= 1 + 1e-12
    assert err <= 1e-2
    assert 0 < flow_steps < steps, "no flow step may run before the plate melts"
    assert active < 1.0
    assert ds["max_speed"].values.max() > 0.01, "the melt must move"
    for v in ("state_u", "state_v", "state_w", "state_p"):
        assert np.isfinite(ds[v].values).all()


def test_controller_cuts_an_oversized_step_request(flow_scene):
    flow_scene["numerics"]["dt_max_us"] = 1000.0           # far above every limit
    model = MeltModel(validate_scene(flow_scene))
    while model.flow.flow_steps < 5:
        limits = model.limits()
        dt = model.stable_dt()
        assert dt == pytest.approx(model.scene.numerics.cfl * min(limits.values()), rel=1e-12)
        model.step(dt)
    assert {"capillary", "vof", "advection"} <= set(model.limits())
    assert np.isfinite(model.T).all()


def test_flow_resume_matches_uninterrupted(tmp_path, flow_scene):
    flow_scene["numerics"]["t_end_us"] = 60
    sc = validate_scene(flow_scene)
    ref = read_checkpoint(run_melt(sc, tmp_path / "ref.nc", progress=False))
    out = tmp_path / "run.nc"
    with pytest.raises(KeyboardInterrupt):
        run_melt(sc, out, progress=False, halt_after=2)
    assert restart_path(out).exists()
    res = read_checkpoint(run_melt(sc, out, progress=False))
    for v in ("state_T", "state_h", "alpha1", "state_u", "state_v", "state_w", "state_p", "balance_error"):
        xr.testing.assert_identical(ref[v], res[v])
    assert res.attrs["steps"] == ref.attrs["steps"] and res.attrs["flow_steps"] == ref.attrs["flow_steps"]
