"""The replace stage: read a cleanup checkpoint, turn the exposed surface of the solidified part into fixed
grid-size particles (replace.py), carry the unmelted powder over, and write a particle checkpoint (stage
``replace``) that the layer stage spreads the next layer on.

Coordinates: the bed's own frame (the melt grid's z minus its powder_z_shift_m), so the next layer stage
of the same build reads it like a pack or layer checkpoint; a bare-plate run (no bed) keeps the melt grid's
frame. The layer top is the bed's (the track was melted in that layer).
"""

from __future__ import annotations

import logging
import time as wallclock
from pathlib import Path

import numpy as np

from ..config import UM
from ..coupling.resolved import MELTED
from ..dem.bed import solid_density
from ..dem.engine import Particles
from ..io.checkpoint import read_checkpoint
from ..io.particles import write_particles
from ..materials import load_material
from ..metrics import scene_of
from ..replace import exposed_part_cells, fused_to_part, grid_particles

log = logging.getLogger("slmflow.replace")


def run_replace(cleanup_nc: str | Path, out: str | Path) -> dict:
    """Replace the part of `cleanup_nc` by fixed particles into `out` (module docstring); returns its counts."""
    t0 = wallclock.perf_counter()
    ds = read_checkpoint(cleanup_nc, "cleanup", require=("alpha1",))
    scene = scene_of(ds)
    dx = scene.cell_m
    sub = scene.domain.substrate_um * UM
    alpha = ds["alpha1"].values
    phi = ds["particle_fraction"].values if "particle_fraction" in ds else np.zeros_like(alpha)
    k_floor = int(round(sub / dx))
    mask = exposed_part_cells(alpha, phi, k_floor)
    pos, rad = grid_particles(mask, dx)
    a = ds.attrs
    shift = float(a.get("powder_z_shift_m", 0.0))
    density = float(a.get("powder_density_kg_per_m3", solid_density(load_material(scene.material))))
    if "particle_state" in ds:
        keep = ds["particle_state"].values != MELTED
        g = lambda k: ds[k].values[keep].astype(float)  # noqa: E731
        powder = Particles.create(np.stack([g("px"), g("py"), g("pz") - shift], axis=1), g("radius"),
                                  density, pid=ds["particle_id"].values[keep],
                                  fixed=ds["fixed"].values[keep].astype(bool),
                                  vel=np.stack([g("vx"), g("vy"), g("vz")], axis=1),
                                  omg=np.stack([g("wx"), g("wy"), g("wz")], axis=1))
        layer_top = float(a.get("powder_layer_top_m", sub - shift + scene.domain.powder_layer_um * UM))
    else:
        powder = Particles.create(np.zeros((0, 3)), np.zeros(0), density)
        layer_top = sub
    if pos.shape[0] == 0 and powder.n == 0:      # a conduction track on a bare plate: the next layer lands on the plate
        log.info("no part above the plate and no powder: the bed is empty")
    pos[:, 2] -= shift
    fused = fused_to_part(powder.pos, powder.rad, pos, 0.5 * dx) & ~powder.fixed
    powder.fixed[fused] = True
    start = int(powder.pid.max()) + 1 if powder.n else 0
    track = Particles.create(pos, rad, powder.density, pid=start + np.arange(rad.size), fixed=np.ones(rad.size, bool))
    p = Particles.concat(powder, track) if powder.n else track
    counts = {"replaced_particles": int(rad.size), "carried_particles": int(powder.n), "fused_particles": int(fused.sum()),
              "part_cells": int((alpha >= 0.5).sum()), "exposed_cells": int(mask.sum())}
    write_particles(p, out, "replace", a["config_json"], sub - shift, layer_top, cleanup_file=str(cleanup_nc),
                    replace_wall_s=wallclock.perf_counter() - t0, **counts)
    log.info("%d fixed particles of %.3g µm for %d exposed cells of %d in the part; %d powder particles "
             "carried (%d fused to the part, fixed) → %s", rad.size, dx / UM, mask.sum(), counts["part_cells"], powder.n,
             fused.sum(), out)
    return counts
