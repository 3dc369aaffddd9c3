"""The melt stage: run the melting model of a scene, writing snapshots, a restart point and a diagnostics
time series to one netCDF file.

While it runs, the latest complete state sits in ``<out>.restart.nc`` (rewritten atomically at every
checkpoint). A run that is interrupted (Ctrl-C, a killed job, a numerical blow-up) keeps it; running the
same command again resumes from it when its config matches, and ends with the same result as an
uninterrupted run. The final file is written atomically at the end and the restart file removed.
"""

from __future__ import annotations

import logging
import math
import sys
import time as wallclock
from dataclasses import dataclass, field
from pathlib import Path

import numba
import numpy as np
import xarray as xr
from tqdm import tqdm

from ..config import US, Scene
from ..diagnostics import melt_pool_size, metal_at_lid
from ..errors import InputError
from ..io.checkpoint import check_grid, global_attrs, grid_coords, read_checkpoint, write_checkpoint
from ..melt_model import MeltModel, Tally

log = logging.getLogger("slmflow.melt")

STAGE = "melt"
#: Diagnostics samples per checkpoint interval when numerics.diagnostics_every_us is not given.
DEFAULT_DIAG_PER_CHECKPOINT = 10

DIAG_VARS = {
    "peak_T": ("K", "peak temperature of the metal"),
    "pool_length": ("m", "melt-pool length along x (liquidus isosurface)"),
    "pool_width": ("m", "melt-pool width along y (liquidus isosurface)"),
    "pool_depth": ("m", "melt-pool depth below the bed top (liquidus isosurface)"),
    "beam_x": ("m", "beam centre x"),
    "beam_y": ("m", "beam centre y"),
    "absorbed_power": ("W", "laser power absorbed by the grid in the last step"),
    "absorbed_energy": ("J", "laser energy absorbed since the start"),
    "stored_energy": ("J", "change of the stored enthalpy (sensible + latent) since the start"),
    "lost_energy": ("J", "energy lost through the surface (convection + radiation + evaporation) since the start"),
    "boundary_energy": ("J", "heat taken by Dirichlet cells since the start"),
    "dissipated_energy": ("J", "viscous dissipation added to the enthalpy since the start (flow only)"),
    "ejected_energy": ("J", "enthalpy of the metal that left since the start: through an absorbing lid (flow.lid) or as vapour (flow.vaporize_above_K)"),
    "balance_error": ("1", "(stored − absorbed + lost + boundary − dissipated + ejected) / absorbed"),
    "max_speed": ("m s-1", "largest face velocity (flow only; 0 without flow)"),
}

#: Flow state variables: (name, component index in MeltFlow.state.U, dims, long name).
FLOW_VARS = (("state_w", 0, ("z_face", "y", "x"), "vertical velocity w on the z faces"),
             ("state_v", 1, ("z", "y_face", "x"), "velocity v on the y faces"),
             ("state_u", 2, ("z", "y", "x_face"), "velocity u (scan direction) on the x faces"))


def restart_path(out: Path) -> Path:
    return out.with_name(out.stem + ".restart.nc")


@dataclass
class Record:
    """What the run accumulates besides the model state."""

    snap_t: list[float] = field(default_factory=list)
    snap_T: list[np.ndarray] = field(default_factory=list)
    snap_alpha: list[np.ndarray] = field(default_factory=list)
    diag: dict[str, list[float]] = field(default_factory=lambda: {k: [] for k in ["time", *DIAG_VARS]})
    T_peak: np.ndarray | None = None
    E0: float = 0.0
    wall_before: float = 0.0


def _sample(model: MeltModel, rec: Record) -> None:
    T, a = model.T, model.alpha
    metal = a >= 0.5
    L, W, D = melt_pool_size(T, a, model.grid.dx, model.material.spec.liquidus_K, model.bed_top)
    X, Y, _ = model.laser.path.position(model.time)
    stored = model.stored_energy() - rec.E0
    tl = model.tally
    absorbed = tl.absorbed
    row = {"time": model.time, "peak_T": float(T[metal].max()) if metal.any() else float(T.max()),
           "pool_length": L, "pool_width": W, "pool_depth": D, "beam_x": X, "beam_y": Y,
           "absorbed_power": model.last_power, "absorbed_energy": absorbed, "stored_energy": stored,
           "lost_energy": tl.lost_total, "boundary_energy": tl.boundary,
           "dissipated_energy": tl.dissipated, "ejected_energy": tl.ejected,
           "balance_error": (stored - absorbed + tl.lost_total + tl.boundary - tl.dissipated + tl.ejected) / absorbed
           if absorbed > 0 else 0.0,
           "max_speed": model.flow.solver.umax if model.flow is not None and model.flow.box is not None else 0.0}
    for k, v in row.items():
        rec.diag[k].append(float(v))
    np.maximum(rec.T_peak, T, out=rec.T_peak)


def build_dataset(model: MeltModel, rec: Record, wall: float, complete: bool, start: str) -> xr.Dataset:
    """The melt checkpoint as an xarray Dataset (snapshots, final state, diagnostics, attributes)."""
    dims3 = ("z", "y", "x")
    coords = grid_coords(model.grid)
    coords["time"] = xr.DataArray(np.array(rec.snap_t), dims=("time",),
                                  attrs={"units": "s", "standard_name": "time", "long_name": "simulated time", "axis": "T"})
    coords["diag_time"] = xr.DataArray(np.array(rec.diag["time"]), dims=("diag_time",),
                                       attrs={"units": "s", "long_name": "simulated time of the diagnostics samples"})
    data = {
        "T": (("time", *dims3), np.stack(rec.snap_T).astype(np.float32),
              {"units": "K", "long_name": "temperature (snapshot)"}),
        "T_peak": (dims3, rec.T_peak.astype(np.float32),
                   {"units": "K", "long_name": "highest temperature at the diagnostics samples so far"}),
        "alpha1": (dims3, model.alpha, {"units": "1", "long_name": "metal volume fraction α1"}),
        "eps_p": (dims3, model.eps_p, {"units": "1", "long_name": "particle void fraction ε_p (paper: 1 outside DEM particles)"}),
        "state_T": (dims3, model.T, {"units": "K", "long_name": "temperature at simulated_time_s (restart state)"}),
        "state_h": (dims3, model.h, {"units": "J m-3", "long_name": "volumetric enthalpy at simulated_time_s (restart state)"}),
    }
    for k, (u, ln) in DIAG_VARS.items():
        data[k] = (("diag_time",), np.array(rec.diag[k]), {"units": u, "long_name": ln})
    flow = {}
    if model.flow is not None:
        for axis in "xyz":
            coords[f"{axis}_face"] = xr.DataArray(model.grid.faces(axis), dims=(f"{axis}_face",),
                                                  attrs={"units": "m", "long_name": f"{axis} of cell face"})
        for name, a, dims, ln in FLOW_VARS:
            data[name] = (dims, model.flow.state.U[a], {"units": "m s-1", "long_name": ln + " (restart state)"})
        data["state_p"] = (dims3, model.flow.state.p, {"units": "Pa", "long_name": "pressure (restart state, zero mean over the active region, extended past it by its nearest cell)"})
        data["alpha1_snap"] = (("time", *dims3), np.stack(rec.snap_alpha).astype(np.float32),
                               {"units": "1", "long_name": "metal volume fraction α1 (snapshot)"})
        fs = model.flow
        flow = {"flow_steps": fs.flow_steps, "flow_active_cells": fs.active_cells, "flow_sweeps": fs.solver.sweeps,
                "flow_pressure_iterations": fs.pressure_iterations, "flow_viscous_iterations": fs.viscous_iterations,
                "flow_force_accel": fs.solver.force_accel, "flow_umax": fs.solver.umax}
    sc = model.scene
    tl = model.tally
    attrs = global_attrs(STAGE, sc.config_json(), model.time, model.steps, wall,
                         config_hash=sc.config_hash(), complete=int(complete), start_file=start,
                         active_terms=" ".join(model.active_terms), dt_rate_per_s=model.conduction.rate,
                         initial_energy_J=rec.E0, absorbed_J=tl.absorbed, boundary_J=tl.boundary,
                         bed_top_m=model.bed_top, liquidus_K=model.material.spec.liquidus_K,
                         cells=model.grid.ncells, t_end_s=sc.t_end_s, dissipated_J=tl.dissipated, ejected_J=tl.ejected,
                         ejected_volume_m3=tl.ejected_volume, vaporized_volume_m3=tl.vaporized_volume, **flow,
                         **{f"lost_{k}_J": v for k, v in tl.lost.items()})
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _resume(model: MeltModel, rec: Record, ds: xr.Dataset) -> None:
    model.T = ds["state_T"].values.copy()
    model.h = ds["state_h"].values.copy()
    model.conduction.prepare(model.T, float(ds.attrs["dt_rate_per_s"]))
    model.time = float(ds.attrs["simulated_time_s"])
    model.steps = int(ds.attrs["steps"])
    model.tally = Tally(absorbed=float(ds.attrs["absorbed_J"]), boundary=float(ds.attrs["boundary_J"]),
                        lost={k: float(ds.attrs[f"lost_{k}_J"]) for k in model.losses.names},
                        dissipated=float(ds.attrs.get("dissipated_J", 0.0)), ejected=float(ds.attrs.get("ejected_J", 0.0)),
                        ejected_volume=float(ds.attrs.get("ejected_volume_m3", 0.0)),
                        vaporized_volume=float(ds.attrs.get("vaporized_volume_m3", 0.0)))
    if model.flow is not None:
        model.alpha[:] = ds["alpha1"].values
        model.losses.update(model.alpha)
        model.conduction.prepare(model.T, float(ds.attrs["dt_rate_per_s"]))
        for name, a, _, _ in FLOW_VARS:
            model.flow.state.U[a][:] = ds[name].values
        model.flow.state.p[:] = ds["state_p"].values
        model.flow.flow_steps = int(ds.attrs["flow_steps"])
        model.flow.active_cells = int(ds.attrs["flow_active_cells"])
        model.flow.pressure_iterations = int(ds.attrs.get("flow_pressure_iterations", 0))   # older checkpoints: 0
        model.flow.viscous_iterations = int(ds.attrs.get("flow_viscous_iterations", 0))
        model.flow.solver.sweeps = int(ds.attrs["flow_sweeps"])
        model.flow.solver.force_accel = float(ds.attrs["flow_force_accel"])
        model.flow.solver.umax = float(ds.attrs["flow_umax"])
        model.flow.find_box(model.alpha, model.T)
        rec.snap_alpha = [ds["alpha1_snap"].values[i] for i in range(ds.sizes["time"])]
    rec.snap_t = [float(t) for t in ds["time"].values]
    rec.snap_T = [ds["T"].values[i] for i in range(ds.sizes["time"])]
    rec.diag = {"time": [float(t) for t in ds["diag_time"].values]}
    for k in DIAG_VARS:
        rec.diag[k] = [float(v) for v in ds[k].values]
    model.last_power = rec.diag["absorbed_power"][-1]
    rec.T_peak = ds["T_peak"].values.astype(np.float64)
    rec.E0 = float(ds.attrs["initial_energy_J"])
    rec.wall_before = float(ds.attrs["wall_time_s"])


def run_melt(scene: Scene, out: str | Path, start: str | Path | None = None, *, progress: bool | None = None,
             halt_after: int | None = None) -> Path:
    """Run the melt stage of `scene` into `out` (see the module docstring). Returns `out`.

    halt_after: stop (as if interrupted) after writing this many restart points in this call; for tests.
    """
    out = Path(out)
    t_wall = wallclock.perf_counter()
    if scene.numerics.threads:
        numba.set_num_threads(min(scene.numerics.threads, numba.config.NUMBA_NUM_THREADS))
    model = MeltModel(scene)
    start_label = ""
    if start is not None:
        ds0 = read_checkpoint(start, require=("state_T",))
        check_grid(ds0, model.grid, start)
        model = MeltModel(scene, material=model.material, tables=model.tables, T=ds0["state_T"].values)
        start_label = str(start)
    rec = Record()
    rst = restart_path(out)
    if rst.exists():
        try:
            ds = read_checkpoint(rst, STAGE)
            same = ds.attrs["config_hash"] == scene.config_hash() and ds.attrs["start_file"] == start_label
        except InputError as exc:
            log.warning("ignoring unreadable restart file (%s)", exc)
            same = False
        if same:
            _resume(model, rec, ds)
            log.info("resuming from %s at t = %.3f µs (step %d)", rst, model.time / US, model.steps)
        else:
            log.info("restart file %s belongs to another config: starting afresh", rst)
    if not rec.snap_t:
        rec.E0 = model.stored_energy()
        rec.T_peak = model.T.copy()
        _sample(model, rec)
        rec.snap_t.append(model.time)
        rec.snap_T.append(model.T.astype(np.float32))
        rec.snap_alpha.append(model.alpha.astype(np.float32))

    num = scene.numerics
    t_end = scene.t_end_s
    dt_ck = num.checkpoint_every_us * US
    dt_dg = (num.diagnostics_every_us * US) if num.diagnostics_every_us else dt_ck / DEFAULT_DIAG_PER_CHECKPOINT
    n_ck = math.ceil(t_end / dt_ck - 1e-9)
    n_dg = math.ceil(t_end / dt_dg - 1e-9)
    ck_times = [min(i * dt_ck, t_end) for i in range(1, n_ck + 1)]
    dg_times = [min(i * dt_dg, t_end) for i in range(1, n_dg + 1)]
    stops = sorted(set(ck_times) | set(dg_times))
    ck_set = set(ck_times)
    dg_set = set(dg_times)

    show = sys.stderr.isatty() if progress is None else progress
    bar = tqdm(total=round(t_end / US, 3), initial=round(model.time / US, 3), unit="µs", disable=not show,
               desc=f"melt {out.parent.name}/{out.name}", bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} µs [{elapsed}<{remaining}]")
    written = 0
    for stop in stops:
        if stop <= model.time * (1 + 1e-12):
            continue
        while model.time < stop:
            dt = model.stable_dt()
            if model.time + dt >= stop * (1 - 1e-12):
                dt = stop - model.time
                model.step(dt)
                model.time = stop
            else:
                model.step(dt)
        bar.update(round(model.time / US, 3) - bar.n)
        if stop in dg_set:
            _sample(model, rec)
        if stop in ck_set:
            rec.snap_t.append(model.time)
            rec.snap_T.append(model.T.astype(np.float32))
            rec.snap_alpha.append(model.alpha.astype(np.float32))
            wall = rec.wall_before + wallclock.perf_counter() - t_wall
            if stop < t_end:
                write_checkpoint(build_dataset(model, rec, wall, False, start_label), rst)
                written += 1
            d = rec.diag
            msg = (f"t = {model.time / US:.1f}/{t_end / US:.1f} µs, step {model.steps}, peak T {d['peak_T'][-1]:.0f} K, "
                   f"pool L×W×D = {d['pool_length'][-1] * 1e6:.0f}×{d['pool_width'][-1] * 1e6:.0f}×{d['pool_depth'][-1] * 1e6:.0f} µm, "
                   f"energy balance {d['balance_error'][-1]:.1e}")
            (log.debug if show else log.info)(msg)
            if halt_after is not None and written >= halt_after and stop < t_end:
                bar.close()
                raise KeyboardInterrupt(f"halted after {written} restart points (test hook)")
    bar.close()
    wall = rec.wall_before + wallclock.perf_counter() - t_wall
    write_checkpoint(build_dataset(model, rec, wall, True, start_label), out)
    rst.unlink(missing_ok=True)
    log.info("wrote %s (%d steps, %.1f s wall)", out, model.steps, wall)
    lid = metal_at_lid(model.alpha)
    if lid:
        log.warning("metal reached the domain's lid in %d cells of its top layer: the box is too low for this "
                    "track (raise domain.size_um[2], or set flow.lid: absorbing); its pool size is marked domain_bound", lid)
    return out
