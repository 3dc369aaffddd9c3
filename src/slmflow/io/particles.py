"""Particle checkpoints (stages pack, layer and, next, replace): particles on a ``particle`` dimension,
the bed's packing-fraction profile, and the run's provenance in the attributes. The only reader and writer
of particles: stages, reports and plots all go through here."""

from __future__ import annotations

import time as wallclock
from pathlib import Path

import numpy as np
import xarray as xr

from ..config import UM
from ..dem import bed
from ..dem.engine import Particles
from ..errors import InputError
from .checkpoint import global_attrs, read_checkpoint, write_checkpoint

#: Slab thickness of the packing-fraction profile, in mean particle diameters.
PROFILE_SLAB_DIAMETERS = 0.25
PARTICLE_VARS = ("px", "py", "pz", "vx", "vy", "vz", "wx", "wy", "wz", "radius", "particle_id", "fixed")
#: The stages whose checkpoints hold particles.
PARTICLE_STAGES = ("pack", "layer", "replace")


def particle_vars(p: Particles) -> dict[str, xr.DataArray]:
    """The PARTICLE_VARS of particles p on the ``particle`` dimension."""
    pv = lambda a, u, ln: xr.DataArray(a, dims=("particle",), attrs={"units": u, "long_name": ln})  # noqa: E731
    return {
        "px": pv(p.pos[:, 0], "m", "particle centre x"), "py": pv(p.pos[:, 1], "m", "particle centre y"),
        "pz": pv(p.pos[:, 2], "m", "particle centre z"),
        "vx": pv(p.vel[:, 0], "m s-1", "velocity x"), "vy": pv(p.vel[:, 1], "m s-1", "velocity y"),
        "vz": pv(p.vel[:, 2], "m s-1", "velocity z"),
        "wx": pv(p.omg[:, 0], "rad s-1", "angular velocity x"), "wy": pv(p.omg[:, 1], "rad s-1", "angular velocity y"),
        "wz": pv(p.omg[:, 2], "rad s-1", "angular velocity z"),
        "radius": pv(p.rad, "m", "particle radius"),
        "particle_id": pv(p.pid, "1", "particle id (stable across stages)"),
        "fixed": pv(p.fixed.astype(np.int8), "1", "1 = fixed (solidified track), 0 = free powder"),
    }


def write_particles(p: Particles, out: str | Path, stage: str, config_json: str, substrate_top_m: float,
                    layer_top_m: float | None = None, **attrs) -> None:
    """A particle checkpoint without the packing profile and the DEM's statistics: a bed made by hand (for
    verification cases and tests) or the replace stage's part and powder. layer_top_m: the bed's layer top
    (default: the substrate top)."""
    ds = xr.Dataset(particle_vars(p))
    ds.attrs.update(global_attrs(stage, config_json, 0.0, 0, 0.0, density_kg_per_m3=p.density,
                                 substrate_top_m=substrate_top_m,
                                 layer_top_m=substrate_top_m if layer_top_m is None else layer_top_m, **attrs))
    write_checkpoint(ds, out)


def bed_dataset(run, stage: str, layer_top_m: float, extra: dict) -> xr.Dataset:
    """The particle checkpoint of a DEM run (dem/process.Run): particles, profile, attributes."""
    d, sc = run.dem, run.scene
    p = d.p
    sub = sc.domain.substrate_um * UM
    dz = PROFILE_SLAB_DIAMETERS * sc.psd.mean_diameter_um * UM
    edges = np.arange(sub, max(layer_top_m, float((p.pos[:, 2] + p.rad).max()) if p.n else sub) + dz, dz)
    Lx, Ly = (L * UM for L in sc.domain.size_um[:2])
    prof = bed.slab_profile(p.pos[:, 2].copy(), p.rad, edges) / (Lx * Ly * dz)
    data = particle_vars(p)
    data.update({
        "packing_fraction": xr.DataArray(prof, dims=("z_bin",), attrs={"units": "1", "long_name": "solid fraction of the slab over the whole box"}),
    })
    coords = {"z_bin": xr.DataArray(0.5 * (edges[1:] + edges[:-1]), dims=("z_bin",), attrs={"units": "m", "long_name": "slab centre height", "axis": "Z", "positive": "up"})}
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update(global_attrs(stage, sc.config_json(), d.time, d.steps, wallclock.perf_counter() - run.t0,
                                 contacts=int(d.contacts), gas_model=run.gas_model, dt_s=d.dt,
                                 density_kg_per_m3=p.density, substrate_top_m=sub, layer_top_m=layer_top_m,
                                 young_modulus_used_Pa=run.law.young_Pa, neighbour_rebuilds=d.rebuilds,
                                 particle_steps=run.particle_steps, **run.gas_attrs(), **extra))
    return ds


def write_bed(run, stage: str, layer_top_m: float, extra: dict, out: str | Path) -> xr.Dataset:
    """Write the particle checkpoint of a DEM run atomically; returns it."""
    ds = bed_dataset(run, stage, layer_top_m, extra)
    write_checkpoint(ds, out)
    return ds


def read_particles(path: str | Path) -> tuple[Particles, xr.Dataset]:
    """Particles of a pack, layer or replace checkpoint (InputError when it is not one)."""
    ds = read_checkpoint(path, require=PARTICLE_VARS)
    if ds.attrs["stage"] not in PARTICLE_STAGES:
        raise InputError(f"{path}: stage = {ds.attrs['stage']!r}; expected {', '.join(PARTICLE_STAGES)}")
    g = lambda k: ds[k].values.astype(float)  # noqa: E731
    p = Particles.create(np.stack([g("px"), g("py"), g("pz")], axis=1), g("radius"), float(ds.attrs["density_kg_per_m3"]),
                         pid=ds["particle_id"].values.astype(np.int64), fixed=ds["fixed"].values.astype(bool),
                         vel=np.stack([g("vx"), g("vy"), g("vz")], axis=1), omg=np.stack([g("wx"), g("wy"), g("wz")], axis=1))
    return p, ds


def bed_in_grid(path: str | Path, substrate_top_m: float) -> tuple[Particles, float, float]:
    """The particles of a pack/layer checkpoint in a melt grid's coordinates, the z shift [m] applied, and the
    bed's layer top in its own frame [m]: x and y share the origin (the boxes' corner), z is shifted so that
    the bed's substrate top meets the grid's (`substrate_top_m`)."""
    p, ds = read_particles(path)
    if p.n == 0:
        raise InputError(f"{path}: the bed holds no particles")
    shift = substrate_top_m - float(ds.attrs["substrate_top_m"])
    pos = p.pos.copy()
    pos[:, 2] += shift
    layer_top = float(ds.attrs.get("layer_top_m", ds.attrs["substrate_top_m"]))
    return Particles(pos, p.vel, p.omg, p.rad, p.pid, p.fixed, p.density), shift, layer_top
