"""Per-case metrics from a melt checkpoint: the quasi-steady melt-pool size, the energy balance and, with
flow, the surface of the solidified track.

Quasi-steady window: the diagnostics samples of the last track from half its duration to its end (the
pool has then travelled ≥ 1.5 beam diameters at the paper's settings). The reported size is the mean
over the window; ``*_spread`` is (max − min)/mean over it, a check that the window was steady.

Surface (flow cases; the conduction-only surface is the flat plate): the surface height of a column is
its metal Σ_z α1 Δz; along the track's centre line, over the middle of the track (from one beam radius after
the start to one before the end), the mean height change against the plate, and the ripple spacing and
amplitude from the centre-line profile: the wavelength of the largest peak of the profile's periodogram
(linear trend removed; the window-long mode k = 1 is not a ripple and is left out) and the rms of the
detrended profile.

Domain-bound flag: ``domain_bound`` is true when the pool's quasi-steady width or length comes within
DOMAIN_MARGIN_CELLS of the domain's, or metal sits in the top layer of cells at the end
(diagnostics.metal_at_lid: spatter on the closed lid): the size is then the domain's, not the physics',
and the row should not be read as a result. With flow.lid = absorbing that metal leaves the domain instead
(flow/lid.py) and ``ejected_volume_um3`` says how much did.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import xarray as xr

from .config import UM, Scene, validate_scene
from .diagnostics import metal_at_lid
from .io.checkpoint import read_checkpoint
from .laser import ScanPath

#: Fraction of the last track after which the pool is taken as quasi-steady.
QUASI_STEADY_FROM = 0.5
#: A pool this many cells or less from the domain's width or length counts as bounded by the domain.
DOMAIN_MARGIN_CELLS = 1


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
    out["ejected_volume_um3"] = float(ds.attrs.get("ejected_volume_m3", 0.0)) / UM ** 3   # out of an absorbing lid, or vapour
    out["vaporized_volume_um3"] = float(ds.attrs.get("vaporized_volume_m3", 0.0)) / UM ** 3   # the vapour part of it
    out["wall_s"] = float(ds.attrs["wall_time_s"])
    out["cells"] = int(ds.attrs["cells"])
    out["steps"] = int(ds.attrs["steps"])
    out["simulated_time_s"] = float(ds.attrs["simulated_time_s"])
    out["power_W"] = scene.laser.power_W
    out["distribution"] = scene.laser.distribution
    out["cell_um"] = scene.domain.cell_um
    out["flow"] = scene.physics.flow
    out["width_depth_ratio"] = out["width_um"] / out["depth_um"] if out["depth_um"] > 0 else float("nan")
    out.update(surface_metrics(ds, scene, path))
    out["domain_bound"] = domain_bound(ds, scene, out["width_um"], out["length_um"])
    out["hatch_um"] = scene.scan.hatch_um
    out["tracks"] = scene.scan.tracks
    return out


def domain_bound(ds: xr.Dataset, scene: Scene, width_um: float, length_um: float) -> bool:
    """True when the pool reaches the domain's sides or its metal the lid (module docstring)."""
    Lx, Ly, _ = scene.domain.size_um
    margin = DOMAIN_MARGIN_CELLS * scene.domain.cell_um
    lid = metal_at_lid(ds["alpha1"].values) > 0
    return bool(width_um >= Ly - margin or length_um >= Lx - margin or lid)


def surface_metrics(ds: xr.Dataset, scene: Scene, path: ScanPath) -> dict:
    """Mean height change and centre-line ripples of the final surface (see the module docstring) [µm]."""
    dx = scene.cell_m
    height = ds["alpha1"].values.sum(axis=0) * dx                  # (y, x)
    plate = scene.domain.substrate_um * 1e-6
    x = ds["x"].values
    y0 = scene.scan.start_um[1] * 1e-6
    x0, L, R = scene.scan.start_um[0] * 1e-6, scene.scan.length_um * 1e-6, scene.laser.radius_um * 1e-6
    j = int(np.clip(np.floor(y0 / dx), 0, height.shape[0] - 1))
    sel = (x >= x0 + R) & (x <= x0 + L - R)
    prof = height[j, sel]
    out = {"height_change_um": float((prof.mean() - plate) * 1e6) if prof.size else float("nan"),
           "ripple_spacing_um": float("nan"), "ripple_amplitude_um": float("nan")}
    if prof.size >= 8 and np.ptp(prof) > 0:
        xs = x[sel]
        detr = prof - np.polyval(np.polyfit(xs, prof, 1), xs)
        power = np.abs(np.fft.rfft(detr)) ** 2
        k = int(np.argmax(power[2:])) + 2
        out["ripple_spacing_um"] = float(prof.size * dx / k * 1e6)
        out["ripple_amplitude_um"] = float(detr.std() * 1e6)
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
