"""Uniform Cartesian grid. Cell-centred fields are arrays of shape (nz, ny, nx) (x fastest), the order of
the netCDF checkpoints; cell i spans [i·Δx, (i+1)·Δx] along each axis, with the origin at the domain's
bottom-left corner."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Grid:
    nz: int
    ny: int
    nx: int
    dx: float  # cell size [m]

    @property
    def shape(self) -> tuple[int, int, int]:
        return self.nz, self.ny, self.nx

    @property
    def ncells(self) -> int:
        return self.nz * self.ny * self.nx

    @property
    def cell_volume(self) -> float:
        return self.dx ** 3

    def centres(self, axis: str) -> np.ndarray:
        n = {"x": self.nx, "y": self.ny, "z": self.nz}[axis]
        return (np.arange(n) + 0.5) * self.dx

    def faces(self, axis: str) -> np.ndarray:
        n = {"x": self.nx, "y": self.ny, "z": self.nz}[axis]
        return np.arange(n + 1) * self.dx

    @property
    def size(self) -> tuple[float, float, float]:
        return self.nx * self.dx, self.ny * self.dx, self.nz * self.dx


def metal_fraction_plate(grid: Grid, top_m: float) -> np.ndarray:
    """α1 of a flat plate filling z < top_m (partial cell where the top cuts a cell)."""
    zf = grid.faces("z")
    frac = np.clip((top_m - zf[:-1]) / grid.dx, 0.0, 1.0)
    return np.broadcast_to(frac[:, None, None], grid.shape).copy()
