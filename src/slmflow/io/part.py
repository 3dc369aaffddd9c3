"""The part below a later layer's melt (the build cycle, cycle.py): the cleaned state of the previous layer
(a cleanup checkpoint) placed in the next melt's grid.

The grids share their origin, cell size and x-y extent; the next grid is taller by the layers added on top,
so the part keeps its cells and the cells above it start as gas. The temperature is the scene's initial
one (cycle.part_temperature = ambient) or the previous melt's final field, the new cells at the initial
temperature (carried).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from ..config import Scene
from ..errors import InputError
from ..grid import Grid
from .checkpoint import read_checkpoint

#: Relative round-off allowed between the part's cell size (from its coordinates) and the scene's.
CELL_RTOL = 1e-9


def read_part(path: str | Path, scene: Scene, grid: Grid) -> tuple[np.ndarray, np.ndarray | None, dict]:
    """(α1, T or None, attributes to record) of the part in `path` placed in `grid` (module docstring);
    InputError with one line when the file is not a cleanup checkpoint of the same build."""
    ds = read_checkpoint(path, "cleanup", require=("alpha1", "state_T"))
    prev = json.loads(ds.attrs["config_json"])
    nz, ny, nx = ds["alpha1"].shape
    dx = float(ds["x"].values[1] - ds["x"].values[0]) if nx > 1 else grid.dx
    if not math.isclose(dx, grid.dx, rel_tol=CELL_RTOL) or (ny, nx) != (grid.ny, grid.nx) or nz > grid.nz:
        raise InputError(f"{path}: part grid (z, y, x) = {(nz, ny, nx)} of {dx:g} m cells; the scene's grid is "
                         f"{grid.shape} of {grid.dx:g} m (same x-y cells, at most as many z cells)")
    for key, here in (("material", scene.material), ("domain.substrate_um", scene.domain.substrate_um)):
        there = prev
        for p in key.split("."):
            there = there[p]
        if there != here:
            raise InputError(f"{path}: {key} = {there!r}; the scene has {here!r} (a part of another build)")
    alpha = np.zeros(grid.shape)
    alpha[:nz] = ds["alpha1"].values
    T = None
    if scene.cycle.part_temperature == "carried":
        T = np.full(grid.shape, scene.environment.initial_K)
        T[:nz] = ds["state_T"].values
    attrs = {"part_file": str(path), "part_layer": int(prev.get("cycle", {}).get("layer", 0)),
             "part_volume_in_m3": float(alpha.sum()) * grid.cell_volume}
    return alpha, T, attrs
