"""Melt-pool size from the liquidus isosurface, on cell-centred fields.

Along every grid line of an axis, the melt region is where the metal (α' ≥ ½) is at or above T_l; its two
ends are located between cell centres by linear interpolation of T − T_l (at the face where the metal
ends, when it ends before T falls below T_l). The pool's length (x), width (y) are the largest such
extents; its depth is the distance from the bed top to the deepest crossing along z.

With melt-pool flow the molten metal is not one tidy region, and two parts of it are left out of the size,
because neither converges with the grid (they made the flow ladder's width grow with each refinement,
94/114/143 µm at 8/5/4 µm cells):
- molten metal off the pool: the pool is the largest face-connected region of molten metal
  (scipy.ndimage.label); spatter in flight, droplets landed beside the track and metal stuck under the
  lid are not part of it;
- metal above the bed top (the rim the flow piles up beside the pool, splash sheets): length and width
  are those of the pool at the bed top, from the layers at or below it. Without flow the surface is the
  flat bed top and nothing changes.

Cell centres of the top metal layer lie Δx/2 below the surface, where a conduction pool is already
shorter and narrower than at the surface (2 % in length at Δx = R0/8 for the Eagar–Tsai case). The
surface length and width are therefore extrapolated linearly from the top two metal layers to the bed
top (second order for a smooth pool boundary).
"""

from __future__ import annotations

import warnings

import numpy as np
from scipy import ndimage

METAL_THRESHOLD = 0.5


def _ends(F: np.ndarray, axis: int, coord: np.ndarray, dx: float):
    """Lower and upper crossing positions of F = 0 along `axis`, per line (NaN where F ≤ 0 on the line)."""
    pos = F > 0
    n = F.shape[axis]
    any_ = pos.any(axis=axis)
    first = np.argmax(pos, axis=axis)
    last = n - 1 - np.argmax(np.flip(pos, axis=axis), axis=axis)

    def take(idx):
        return np.take_along_axis(F, np.expand_dims(np.clip(idx, 0, n - 1), axis), axis).squeeze(axis)

    f_in, f_out = take(first), take(first - 1)
    frac = np.where((first > 0) & np.isfinite(f_out), f_in / np.where(f_in - f_out != 0, f_in - f_out, 1.0), 0.5)
    lo = coord[first] - np.clip(frac, 0.0, 1.0) * dx
    lo = np.where(first == 0, coord[0] - 0.5 * dx, lo)
    g_in, g_out = take(last), take(last + 1)
    frac = np.where((last < n - 1) & np.isfinite(g_out), g_in / np.where(g_in - g_out != 0, g_in - g_out, 1.0), 0.5)
    hi = coord[last] + np.clip(frac, 0.0, 1.0) * dx
    hi = np.where(last == n - 1, coord[-1] + 0.5 * dx, hi)
    return np.where(any_, lo, np.nan), np.where(any_, hi, np.nan)


def melt_pool_size(T: np.ndarray, alpha: np.ndarray, dx: float, T_liquidus: float, bed_top: float) -> tuple[float, float, float]:
    """(length, width, depth) [m] of the region at or above T_liquidus; zeros when nothing is molten."""
    metal = alpha >= METAL_THRESHOLD
    molten = metal & (T >= T_liquidus)
    if not np.any(molten):
        return 0.0, 0.0, 0.0
    # outside the metal F = -inf: the melt ends at the metal's face, not by interpolation into the gas;
    # molten metal off the pool is left out the same way (it is never face-adjacent to the pool)
    F = np.where(metal & (_pool(molten) | ~molten), T - T_liquidus, -np.inf)
    nz, ny, nx = T.shape
    xc, yc, zc = ((np.arange(n) + 0.5) * dx for n in (nx, ny, nz))
    kt = int(np.floor(bed_top / dx - 0.5))  # top metal layer: centre just below the bed top
    with np.errstate(invalid="ignore", divide="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN layers
        lo, hi = _ends(F, 2, xc, dx)
        length = _surface_max(np.nanmax(hi - lo, axis=1), kt, (bed_top - zc[kt]) / dx if 0 <= kt < nz else 0.0)
        lo, hi = _ends(F, 1, yc, dx)
        width = _surface_max(np.nanmax(hi - lo, axis=1), kt, (bed_top - zc[kt]) / dx if 0 <= kt < nz else 0.0)
        lo, _ = _ends(F, 0, zc, dx)
        depth = bed_top - np.nanmin(lo)
    return float(length), float(width), float(max(depth, 0.0))


def metal_at_lid(alpha: np.ndarray) -> int:
    """Number of cells of the domain's top layer that hold metal (α' ≥ ½): metal thrown onto the closed
    lid, a sign the box is too low for the track (arrays are (z, y, x))."""
    return int(np.count_nonzero(alpha[-1] >= METAL_THRESHOLD))


def _pool(molten: np.ndarray) -> np.ndarray:
    """The largest face-connected molten region."""
    labels, n = ndimage.label(molten)
    if n <= 1:
        return molten
    return labels == 1 + int(np.argmax(np.bincount(labels.ravel())[1:]))


def _surface_max(per_layer: np.ndarray, kt: int, frac: float) -> float:
    """Largest extent over the layers at or below the bed top (kt and under), or the top two layers' value
    extrapolated to the bed top."""
    below = per_layer[:kt + 1] if kt >= 0 else per_layer[:0]
    best = float(np.nanmax(below)) if np.isfinite(below).any() else 0.0
    if 1 <= kt < per_layer.size and np.isfinite(per_layer[kt]) and np.isfinite(per_layer[kt - 1]):
        best = max(best, float(per_layer[kt] + frac * (per_layer[kt] - per_layer[kt - 1])))
    return best


#: The melt stage's diagnostics time series: name → (units, long name).
MELT_DIAGNOSTICS = {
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


def melt_diagnostics(model, initial_energy: float) -> dict[str, float]:
    """One sample of MELT_DIAGNOSTICS (and its time) from a MeltModel; initial_energy [J] is Σ h·V at the start."""
    T, a = model.T, model.metal
    metal = a >= 0.5
    L, W, D = melt_pool_size(T, a, model.grid.dx, model.material.spec.liquidus_K, model.bed_top)
    X, Y, _ = model.laser.path.position(model.time)
    stored = model.stored_energy() - initial_energy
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
    return {k: float(v) for k, v in row.items()}
