"""Per-case metrics from a melt checkpoint: the quasi-steady melt-pool size and the energy balance.

Quasi-steady window: the diagnostics samples of the last track from half its duration to its end (the
pool has then travelled ≥ 1.5 beam diameters at the paper's settings). The reported size is the mean
over the window; ``*_spread`` is (max − min)/mean over it, a check that the window was steady.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import xarray as xr

from .config import Scene, validate_scene
from .io.checkpoint import read_checkpoint
from .laser import ScanPath

#: Fraction of the last track after which the pool is taken as quasi-steady.
QUASI_STEADY_FROM = 0.5


def scene_of(ds: xr.Dataset) -> Scene:
    """The scene a checkpoint was computed from (its own config_json attribute)."""
    return validate_scene(json.loads(ds.attrs["config_json"]), "config_json attribute")


def melt_metrics(ds: xr.Dataset) -> dict:
    scene = scene_of(ds)
    path = ScanPath.from_scene(scene)
    t = ds["diag_time"].values
    t_last = (path.tracks - 1) * path.track_time
    win = (t >= t_last + QUASI_STEADY_FROM * path.track_time) & (t <= min(path.duration, scene.t_end_s))
    out: dict = {"stage": "melt", "quasi_steady_samples": int(win.sum())}
    for name, key in (("length", "pool_length"), ("width", "pool_width"), ("depth", "pool_depth")):
        v = ds[key].values[win] * 1e6
        mean = float(v.mean()) if v.size else float("nan")
        out[f"{name}_um"] = mean
        out[f"{name}_spread"] = float((v.max() - v.min()) / mean) if v.size and mean > 0 else float("nan")
    out["peak_T_K"] = float(ds["peak_T"].values.max())
    out["absorbed_J"] = float(ds["absorbed_energy"].values[-1])
    out["stored_J"] = float(ds["stored_energy"].values[-1])
    out["lost_J"] = float(ds["lost_energy"].values[-1])
    out["energy_balance_error"] = float(ds["balance_error"].values[-1])
    out["wall_s"] = float(ds.attrs["wall_time_s"])
    out["cells"] = int(ds.attrs["cells"])
    out["steps"] = int(ds.attrs["steps"])
    out["simulated_time_s"] = float(ds.attrs["simulated_time_s"])
    out["power_W"] = scene.laser.power_W
    out["distribution"] = scene.laser.distribution
    out["cell_um"] = scene.domain.cell_um
    out["flow"] = scene.physics.flow
    out["hatch_um"] = scene.scan.hatch_um
    out["tracks"] = scene.scan.tracks
    return out


def write_metrics(melt_nc: str | Path, out: str | Path) -> dict:
    ds = read_checkpoint(melt_nc, "melt", require=("pool_width", "diag_time"))
    m = melt_metrics(ds)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(out.suffix + ".tmp")
    tmp.write_text(json.dumps(m, indent=2, sort_keys=True) + "\n")
    tmp.replace(out)
    return m
