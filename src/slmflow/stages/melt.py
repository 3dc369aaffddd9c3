"""The melt stage: read a scene (and optionally a start state), run the melting model, write one netCDF
file of snapshots, the final state and a diagnostics time series.

While it runs, the latest complete state sits in ``<out>.restart.nc`` and the snapshots are appended to
``<out>.snapshots.nc`` (io/melt_checkpoint.py). A run that is interrupted (Ctrl-C, a killed job, a
numerical blow-up) keeps them; running the same command again resumes from them when the config matches,
and ends with the same result as an uninterrupted run. The final file appears atomically at the end.
"""

from __future__ import annotations

import logging
import sys
import time as wallclock
from pathlib import Path

import numba

from .. import simulation
from ..config import UM, US, Scene
from ..cycle import part_stand_ins, part_top
from ..diagnostics import metal_at_lid
from ..errors import InputError
from ..grid import Grid
from ..io.checkpoint import check_grid, read_checkpoint
from ..io.melt_checkpoint import MeltRecord, restart_path, snapshots_path
from ..io.part import read_part
from ..resources import check_melt
from ..io.particles import bed_in_grid
from ..melt_model import MeltModel

log = logging.getLogger("slmflow.melt")

#: Diagnostics samples per checkpoint interval when numerics.diagnostics_every_us is not given.
DEFAULT_DIAG_PER_CHECKPOINT = 10

__all__ = ["run_melt", "restart_path", "snapshots_path"]


def _say_if_compiling(model: MeltModel) -> None:
    """A first run on a machine compiles the kernels before its first step (~1 min for the thermal model,
    ~3 min with the flow, in silence otherwise); say so."""
    from ..jit import cached
    from ..thermal import conduct_update
    kernels = [conduct_update]
    if model.flow is not None:
        from ..flow.multigrid import dot_product
        kernels.append(dot_product)
    if not cached(*kernels):
        log.info("compiling the numerical kernels (first run with this code on this machine: about %s; cached "
                 "for later runs)", "3 minutes" if model.flow is not None else "a minute")


def run_melt(scene: Scene, out: str | Path, start: str | Path | None = None, *, powder: str | Path | None = None,
             part: str | Path | None = None, progress: bool | None = None, halt_after: int | None = None) -> Path:
    """Run the melt stage of `scene` into `out` (see the module docstring). Returns `out`.

    powder: the pack or layer checkpoint whose particles are the powder in the melt (physics.powder).

    part: the cleanup checkpoint of the layer below (the build cycle, io/part.py): its part replaces the bare
    plate, and the bed's fixed particles (the replace stage's stand-ins for that part) are left out.

    halt_after: stop (as if interrupted) after writing this many restart points in this call; for tests.
    """
    out = Path(out)
    check_melt(scene, f"melt {out}")            # before anything is allocated
    t_wall = wallclock.perf_counter()
    if scene.numerics.threads:
        numba.set_num_threads(min(scene.numerics.threads, numba.config.NUMBA_NUM_THREADS))
    # read
    particles, extra = None, {}
    if scene.physics.powder != (powder is not None):
        raise InputError("physics.powder = true needs the powder bed (slmflow melt SCENE --powder pack.nc)"
                         if powder is None else f"--powder {powder}: the scene has physics.powder = false; set it true")
    if part is not None and start is not None:
        raise InputError("--part and --in: give one start state (the part below, or a temperature field)")
    if scene.cycle.layer > 0 and part is None:
        raise InputError(f"cycle.layer = {scene.cycle.layer}: a later layer melts on the part below (slmflow melt "
                         f"SCENE --part layer{scene.cycle.layer - 1:02d}/cleanup.nc)")
    grid = Grid(*scene.domain.shape, scene.cell_m)
    alpha = T = None
    start_label = ""
    if part is not None:
        alpha, T, part_attrs = read_part(part, scene, grid)
        extra.update(part_attrs)
        start_label = f"part={part}"
    if powder is not None:
        particles, shift, layer_top = bed_in_grid(powder, scene.domain.substrate_um * UM)
        extra.update({"powder_file": str(powder), "powder_z_shift_m": shift, "powder_layer_top_m": layer_top,
                      "powder_density_kg_per_m3": particles.density})
        if alpha is not None:
            stand_in = part_stand_ins(particles, alpha, grid.dx)
            extra["part_stand_in_particles"] = int(stand_in.sum())
            particles = particles.subset(~stand_in)
            if particles.n == 0:
                raise InputError(f"--powder {powder}: the bed holds only the part's fixed particles, no powder")
    if alpha is not None:
        top = part_top(alpha, grid.dx, scene)
        extra["part_top_m"] = top
        model = MeltModel(scene, grid=grid, alpha=alpha, T=T, particles=particles, bed_top=top)
    else:
        model = MeltModel(scene, grid=grid, particles=particles)
    if start is not None:
        ds0 = read_checkpoint(start, require=("state_T",))
        check_grid(ds0, model.grid, start)
        model = MeltModel(scene, material=model.material, tables=model.tables, T=ds0["state_T"].values,
                          particles=particles)
        start_label = str(start)
    if powder is not None:
        start_label += f" powder={powder}"
    _say_if_compiling(model)
    rec = MeltRecord(model, out, start_label, extra)
    if rec.resume():
        log.info("resuming from %s at t = %.3f µs (step %d)", rec.restart, model.time / US, model.steps)
    else:
        log.info("starting %s: %d cells of %.3g µm, %.0f µs, terms %s", out, model.grid.ncells, scene.domain.cell_um,
                 scene.numerics.t_end_us, " ".join(model.active_terms))
        rec.begin()

    # run
    num = scene.numerics
    t_end = scene.t_end_s
    dt_ck = num.checkpoint_every_us * US
    dt_dg = (num.diagnostics_every_us * US) if num.diagnostics_every_us else dt_ck / DEFAULT_DIAG_PER_CHECKPOINT
    show = sys.stderr.isatty() if progress is None else progress

    def checkpoint(final: bool) -> None:
        rec.snapshot()
        if not final:
            rec.write_restart(rec.wall_before + wallclock.perf_counter() - t_wall)
        d = rec.diag
        (log.debug if show else log.info)(
            f"t = {model.time / US:.1f}/{t_end / US:.1f} µs, step {model.steps}, peak T {d['peak_T'][-1]:.0f} K, "
            f"pool L×W×D = {d['pool_length'][-1] * 1e6:.0f}×{d['pool_width'][-1] * 1e6:.0f}×{d['pool_depth'][-1] * 1e6:.0f} µm, "
            f"energy balance {d['balance_error'][-1]:.1e}")

    def restart() -> None:
        rec.write_restart(rec.wall_before + wallclock.perf_counter() - t_wall)
        log.debug("restart point at t = %.3f µs (wall clock)", model.time / US)

    every = None if num.restart_every_min is None else num.restart_every_min * 60.0
    simulation.run(model, t_end, dt_dg, dt_ck, simulation.Callbacks(rec.sample, checkpoint, restart, every),
                   label=f"melt {out.parent.name}/{out.name}", show=show, halt_after=halt_after)

    # write
    wall = rec.wall_before + wallclock.perf_counter() - t_wall
    rec.finish(wall)
    log.info("wrote %s (%d steps, %.1f s wall)", out, model.steps, wall)
    if model.powder is not None:
        c = model.powder.counts()
        log.info("powder: %d particles in the melt grid, %d melted, %d outside it (carried through)",
                 c["powder"] + c["melted"], c["melted"], c["outside"])
    lid = metal_at_lid(model.alpha)
    if lid:
        log.warning("metal reached the domain's lid in %d cells of its top layer: the box is too low for this "
                    "track (raise domain.size_um[2], or set flow.lid: absorbing); its pool size is marked domain_bound", lid)
    return out
