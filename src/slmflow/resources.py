"""What a run needs before it starts: memory, particles, checkpoints. A run that cannot fit or finish is
refused with one line giving the estimate and the limit (InputError, exit 2), before anything is allocated,
instead of filling the memory and ending in a traceback.

Memory of the melt stage, measured (peak RSS growth over the model's build and its first steps, 4.1 M
cells of 5 µm, 2026-12-22): 58 B a cell for the thermal model, and 656 B more per cell of the flow's active
box, which may grow to the whole grid. The estimate takes 150 and 700 B a cell (room for the checkpoint
writes, the property tables and the laser's columns) and the whole grid for the box. The limit is the
machine's available memory (MemAvailable), or SLMFLOW_MEMORY_GB.
"""

from __future__ import annotations

import math
import os

from .config import Scene
from .errors import InputError

#: Bytes a cell of the melt grid takes with the thermal model, and more with the flow (module docstring).
THERMAL_BYTES_PER_CELL = 150
FLOW_BYTES_PER_CELL = 700
#: Most checkpoints and diagnostics samples one melt run may ask for (each is a stop of the time loop and a
#: row held in memory; 1e-6 µs checkpoints asked for 6e8 stops).
MAX_CHECKPOINTS = 10_000
MAX_DIAGNOSTICS = 1_000_000
#: Most particles a pack or layer stage may rain (the DEM's neighbour lists and histories grow with them),
#: unless SLMFLOW_MAX_PARTICLES says otherwise.
MAX_PARTICLES = 200_000


def available_bytes() -> float:
    """The memory a run may take [B]: SLMFLOW_MEMORY_GB, else MemAvailable of /proc/meminfo (inf where
    neither is known)."""
    env = os.environ.get("SLMFLOW_MEMORY_GB")
    if env:
        try:
            gb = float(env)
        except ValueError:
            raise InputError(f"SLMFLOW_MEMORY_GB = {env!r}: a number of GB") from None
        if not gb > 0:
            raise InputError(f"SLMFLOW_MEMORY_GB = {env!r}: must be > 0")
        return gb * 1e9
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024
    except OSError:
        pass
    return math.inf


def melt_memory_bytes(scene: Scene) -> float:
    """Estimated peak memory of the melt stage of `scene` [B] (module docstring)."""
    per_cell = THERMAL_BYTES_PER_CELL + (FLOW_BYTES_PER_CELL if scene.physics.flow else 0)
    return math.prod(scene.domain.shape) * per_cell


def check_melt(scene: Scene, source: str = "scene") -> None:
    """Refuse a melt that cannot fit in memory or asks for too many stops (InputError, one line)."""
    need, have = melt_memory_bytes(scene), available_bytes()
    if need > have:
        nz, ny, nx = scene.domain.shape
        raise InputError(f"{source}: the melt needs about {need / 1e9:.3g} GB ({nx} × {ny} × {nz} cells"
                         f"{' with flow' if scene.physics.flow else ''}) and {have / 1e9:.3g} GB are available "
                         f"(set SLMFLOW_MEMORY_GB to change the limit; or coarsen domain.cell_um, shrink domain.size_um)")
    num = scene.numerics
    n_ck = num.t_end_us / num.checkpoint_every_us
    if n_ck > MAX_CHECKPOINTS:
        raise InputError(f"{source}: numerics.checkpoint_every_us = {num.checkpoint_every_us:g}: {n_ck:.3g} checkpoints "
                         f"over t_end_us = {num.t_end_us:g}; at most {MAX_CHECKPOINTS}")
    if num.diagnostics_every_us is not None and num.t_end_us / num.diagnostics_every_us > MAX_DIAGNOSTICS:
        raise InputError(f"{source}: numerics.diagnostics_every_us = {num.diagnostics_every_us:g}: "
                         f"{num.t_end_us / num.diagnostics_every_us:.3g} samples; at most {MAX_DIAGNOSTICS}")


def max_particles() -> int:
    env = os.environ.get("SLMFLOW_MAX_PARTICLES")
    if not env:
        return MAX_PARTICLES
    try:
        return int(env)
    except ValueError:
        raise InputError(f"SLMFLOW_MAX_PARTICLES = {env!r}: a whole number") from None


def check_particles(volume_m3: float, mean_diameter_m: float, what: str) -> None:
    """Refuse raining powder of this total volume when it makes more particles (at the mean diameter) than the
    limit: a box of a metre would otherwise rain ~1e12 particles in silence."""
    n = volume_m3 / (math.pi / 6 * mean_diameter_m ** 3)
    limit = max_particles()
    if n > limit:
        raise InputError(f"{what}: about {n:.3g} particles to rain; at most {limit} (SLMFLOW_MAX_PARTICLES; or "
                         f"shrink domain.size_um)")
