"""The cleanup stage: read a melt checkpoint's final state, remove the suspended melt (cleanup.py), write
``cleanup.nc`` with the cleaned state and the book of what was removed.

The metal budget of the run closes in the attributes: the metal at the start of the melt (substrate and
powder) equals the part, the powder left, the metal removed here, and what the melt itself let leave
(through an absorbing lid or as vapour, and the powder dropped where the flow had filled its cells);
``metal_budget_error`` is the relative difference.
"""

from __future__ import annotations

import logging
import time as wallclock
from pathlib import Path

import numpy as np
import xarray as xr

from ..cleanup import remove_suspended
from ..errors import InputError
from ..io.checkpoint import global_attrs, read_checkpoint, write_checkpoint
from ..materials import build_tables, load_material
from ..melt_model import table_step
from ..metrics import scene_of

log = logging.getLogger("slmflow.cleanup")

#: The melt checkpoint's variables the cleaned state carries over (those present).
CARRIED = ("alpha1", "state_T", "state_h", "T_peak", "particle_fraction", "particle_state", "particle_melt_time",
           "particle_solidus_fraction_peak", "px", "py", "pz", "vx", "vy", "vz", "wx", "wy", "wz", "radius",
           "particle_id", "fixed")


def run_cleanup(melt_nc: str | Path, out: str | Path) -> xr.Dataset:
    """Clean the final state of `melt_nc` into `out` (module docstring); returns the dataset written."""
    t0 = wallclock.perf_counter()
    ds = read_checkpoint(melt_nc, "melt", require=("alpha1", "state_T", "state_h"))
    if not int(ds.attrs.get("complete", 0)):
        raise InputError(f"{melt_nc}: the melt run is not complete (a restart file, not its final checkpoint)")
    scene = scene_of(ds)
    mat = load_material(scene.material)
    tb = build_tables(mat, dT=table_step(mat))
    alpha = ds["alpha1"].values.astype(np.float64).copy()
    T = ds["state_T"].values.astype(np.float64)
    hv = ds["state_h"].values.astype(np.float64).copy()
    V = scene.cell_m ** 3
    rem = remove_suspended(alpha, T, hv, tb.rho_c2, tb.T0, V, mat.density)
    part = float(alpha.sum()) * V
    powder = float(ds["particle_fraction"].values.sum()) * V if "particle_fraction" in ds else 0.0
    a = ds.attrs
    left_in_melt = float(a.get("ejected_volume_m3", 0.0)) + float(a.get("powder_overlap_volume_m3", 0.0))
    V0 = float(a.get("initial_metal_volume_m3", np.nan))
    budget = (part + powder + rem.volume + left_in_melt - V0) / V0
    solidus = mat.spec.solidus_K
    if rem.count and rem.peak_T > solidus:
        log.warning("removed metal up to %.0f K, above the solidus (%.0f K): the melt had not solidified when the "
                    "run ended (raise numerics.t_end_us)", rem.peak_T, solidus)
    data = {k: ds[k] for k in CARRIED if k in ds}
    data["alpha1"] = xr.DataArray(alpha, dims=ds["alpha1"].dims, attrs=ds["alpha1"].attrs)
    data["state_h"] = xr.DataArray(hv, dims=ds["state_h"].dims, attrs=ds["state_h"].attrs)
    out_ds = xr.Dataset(data, coords={c: ds[c] for c in ("x", "y", "z")})
    out_ds.attrs.update(global_attrs(
        "cleanup", a["config_json"], float(a["simulated_time_s"]), int(a["steps"]), wallclock.perf_counter() - t0,
        melt_file=str(melt_nc), removed_pieces=rem.count, removed_volume_m3=rem.volume, removed_mass_kg=rem.mass,
        removed_enthalpy_J=rem.enthalpy, removed_peak_T_K=rem.peak_T, part_volume_m3=part, powder_volume_m3=powder,
        melt_left_volume_m3=left_in_melt, initial_metal_volume_m3=V0, metal_budget_error=budget,
        bed_top_m=float(a["bed_top_m"]), liquidus_K=float(a["liquidus_K"]), solidus_K=solidus,
        **{k: v for k, v in a.items() if k.startswith("powder_")}))     # the bed's frame, for the replace stage
    write_checkpoint(out_ds, out)
    log.info("removed %d suspended pieces, %.3g µm³ (%.3g µg); metal budget closes to %.1e → %s",
             rem.count, rem.volume * 1e18, rem.mass * 1e9, budget, out)
    return out_ds
