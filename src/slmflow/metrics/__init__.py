"""Per-case metrics from a melt checkpoint: the quasi-steady melt-pool size, the energy balance and, with
flow, the surface of the solidified track.

Quasi-steady window: the diagnostics samples of the last track from half its duration to its end (the
pool has then travelled ≥ 1.5 beam diameters at the paper's settings). The reported size is the mean
over the window; ``*_spread`` is (max − min)/mean over it, a check that the window was steady.

Steady state: ``*_drift`` is the change between the means of the window's two halves over the mean
(surface.half_drift); ``pool_steady`` is true when length, width and depth each drift by at most
surface.steady_tolerance. A track too short to settle says so there.

Surface (metrics/surface.py): the top surface of the solidified part relative to the substrate top, with
sub-cell accuracy, measured along sections at surface.section_offsets_um (or _DL) from every track's centre
line over the steady window (surface_sections): d_m, Ra, ripple spacing and amplitude, continuity, and
for powder tracks the solidified width. The table's columns are those of the first track's centre section;
every section is in ``sections``. For several tracks, ``step_height_um`` is the mean |difference| of the
centre sections' d_m between neighbouring tracks, and the seams (the lines midway between neighbouring
centre lines, seam_metrics) say whether the tracks joined: the paper's discontinuity between tracks
(§3.3, Fig. 10).

Process regime (regime.py): lack of fusion, conduction, keyhole or balling by stated criteria, or
domain_bound.

Pores and powder (powder.py): enclosed gas regions (count, volume, porosity) for every case; with powder,
the particles melted, partially melted and sticking to the track.

Domain-bound flag: ``domain_bound`` is true when the pool's quasi-steady width or length comes within
DOMAIN_MARGIN_CELLS of the domain's, or metal sits in the top layer of cells at the end
(diagnostics.metal_at_lid: spatter on the closed lid): the size is then the domain's, not the physics',
and the row should not be read as a result. With flow.lid = absorbing that metal leaves the domain instead
(flow/lid.py) and ``ejected_volume_um3`` says how much did.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from ..config import UM, Scene, validate_scene
from ..diagnostics import metal_at_lid
from ..io.checkpoint import read_checkpoint
from ..laser import ScanPath
from . import powder, regime, surface

#: Fraction of the last track after which the pool is taken as quasi-steady.
QUASI_STEADY_FROM = 0.5
#: A pool this many cells or less from the domain's width or length counts as bounded by the domain.
DOMAIN_MARGIN_CELLS = 1


def scene_of(ds: xr.Dataset) -> Scene:
    """The scene a checkpoint was computed from (its own config_json attribute)."""
    return validate_scene(json.loads(ds.attrs["config_json"]), "config_json attribute")


def melt_metrics(ds: xr.Dataset, field: tuple[np.ndarray, np.ndarray] | None = None) -> dict:
    scene = scene_of(ds)
    path = ScanPath.from_scene(scene)
    t = ds["diag_time"].values
    t_last = path.track_start(path.tracks - 1)
    win = (t >= t_last + QUASI_STEADY_FROM * path.track_time) & (t <= min(path.duration, scene.t_end_s))
    out: dict = {"stage": "melt", "quasi_steady_samples": int(win.sum())}
    for name, key in (("length", "pool_length"), ("width", "pool_width"), ("depth", "pool_depth")):
        v = ds[key].values[win] * 1e6
        mean = float(v.mean()) if v.size else float("nan")
        out[f"{name}_um"] = mean
        out[f"{name}_spread"] = float((v.max() - v.min()) / mean) if v.size and mean > 0 else float("nan")
        out[f"{name}_drift"] = surface.half_drift(v) if v.size else float("nan")
    tol = scene.surface.steady_tolerance
    out["pool_steady"] = bool(all(abs(out[f"{n}_drift"]) <= tol for n in ("length", "width", "depth")))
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
    out.update(surface_metrics(ds, scene, field))
    out["domain_bound"] = domain_bound(ds, scene, out["width_um"], out["length_um"])
    out["hatch_um"] = scene.scan.hatch(scene.laser.radius_um)
    out["tracks"] = scene.scan.tracks
    out["speed_m_per_s"] = scene.laser.speed_m_per_s
    st = scene.surface
    layer = st.regime_layer_um or (scene.domain.cell_um if scene.physics.powder else regime.REFERENCE_LAYER_UM)
    out["regime"] = regime.classify(out["depth_um"], out["width_um"], out["continuity"], layer,
                                    st.keyhole_depth_to_width, st.min_continuity, out["domain_bound"])
    Tl = float(ds.attrs["liquidus_K"])
    out["powder"] = scene.physics.powder
    out.update(powder.pore_metrics(ds, scene, Tl))
    if "particle_state" in ds:
        out.update(powder.particle_metrics(ds, scene, Tl))
        out.update(denudation(ds, scene, out["track_width_um"]))
    return out


def denudation(ds: xr.Dataset, scene: Scene, track_width_um: float) -> dict:
    """The powder-free half-width beside the tracks and the denuded width (metrics/powder.py), µm; NaN for
    a scan not along a grid axis or no evaluation window."""
    tl = track_lines(scene)
    nan = {"powder_free_half_width_um": float("nan"), "denuded_width_um": float("nan")}
    if tl is None or tl.lo >= tl.hi:
        return nan
    keep = ds["particle_state"].values == powder.POWDER
    pos = np.stack([ds[k].values for k in ("px", "py", "pz")], axis=1)[keep]
    r = ds["radius"].values[keep]
    k = 0 if tl.axis == "x" else 1
    half = [powder.powder_free_half_width(pos, r, line, tl.lo, tl.hi, scene.cell_m, k) for line in tl.lines]
    free = float(np.nanmean(half)) / UM if np.isfinite(half).any() else float("nan")
    return {"powder_free_half_width_um": free, "denuded_width_um": free - 0.5 * track_width_um}


def domain_bound(ds: xr.Dataset, scene: Scene, width_um: float, length_um: float) -> bool:
    """True when the pool reaches the domain's sides or its metal the lid (module docstring)."""
    Lx, Ly, _ = scene.domain.size_um
    margin = DOMAIN_MARGIN_CELLS * scene.domain.cell_um
    lid = metal_at_lid(ds["alpha1"].values) > 0
    return bool(width_um >= Ly - margin or length_um >= Lx - margin or lid)


def surface_field(ds: xr.Dataset, scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    """(height, solid): the top surface of the solidified part relative to the substrate top [m] per column
    (y, x) (surface.top_surface), and whether the column's top metal cell is below the solidus at the end."""
    from ..materials import load_material
    alpha = ds["alpha1"].values
    k, _ = surface.top_index(alpha)
    h = surface.top_surface(alpha, scene.cell_m) - scene.domain.substrate_um * UM
    T_top = np.take_along_axis(ds["state_T"].values, k[None], axis=0)[0] if "state_T" in ds else None
    solid = np.isfinite(h) if T_top is None else np.isfinite(h) & (T_top < load_material(scene.material).spec.solidus_K)
    return h, solid


def section_offsets_m(scene: Scene) -> list[float]:
    st = scene.surface
    if st.section_offsets_DL is not None:
        return [f * 2 * scene.laser.radius_um * UM for f in st.section_offsets_DL]
    return [o * UM for o in st.section_offsets_um]


def has_powder_track(scene: Scene) -> bool:
    """A track that stands above the substrate (powder melted onto it); on a bare plate there is none, and
    continuity and width are not defined."""
    return scene.physics.powder or scene.domain.powder_layer_um > 0


@dataclass(frozen=True)
class TrackLines:
    """Where the tracks of a scan lie on the grid for the surface measures: ``axis`` is the grid axis they run
    along ("x", or "y" for a pattern turned by 90°), ``lines`` the coordinate of each track's centre line
    across it [m], and [lo, hi] the evaluation window along it [m] (module surface_sections)."""

    axis: str
    lines: list[float]
    lo: float
    hi: float

    def frame(self, h: np.ndarray) -> np.ndarray:
        """A (y, x) field as (across, along) the tracks."""
        return h if self.axis == "x" else h.T

    def window(self, ds: xr.Dataset) -> tuple[np.ndarray, np.ndarray]:
        """The cell centres along the tracks [m] and which of them lie in the evaluation window."""
        along = ds[self.axis].values
        return along, (along >= self.lo) & (along <= self.hi)


#: How far from a grid axis a scan direction may be and still count as along it [rad].
AXIS_TOLERANCE_RAD = 1e-9


def track_lines(scene: Scene) -> TrackLines | None:
    """The tracks' centre lines and evaluation window (TrackLines); None for a scan direction not along a
    grid axis (a rotated layer at an angle other than a multiple of 90°: its surface sections are not
    measured). The window is the track's extent less surface.trim_start_DL beam diameters after the
    pattern's start and trim_end_DL before its end."""
    sc, st, D_L = scene.scan, scene.surface, 2 * scene.laser.radius_um * UM
    a = math.radians(sc.angle_deg)
    d = (math.cos(a), math.sin(a))
    if abs(abs(d[0]) - 1) < AXIS_TOLERANCE_RAD:
        k = 0
    elif abs(abs(d[1]) - 1) < AXIS_TOLERANCE_RAD:
        k = 1
    else:
        return None
    sgn = 1.0 if d[k] > 0 else -1.0
    ends = sc.track_ends_um(scene.laser.radius_um)
    lines = [e[0][1 - k] * UM for e in ends]
    a0 = sc.start_um[k] * UM
    L = sc.length_um * UM
    first, last = a0 + sgn * st.trim_start_DL * D_L, a0 + sgn * (L - st.trim_end_DL * D_L)
    lo, hi = (first, last) if sgn > 0 else (last, first)        # lo > hi: trims longer than the track, no window
    return TrackLines("xy"[k], lines, lo, hi)


def surface_sections(ds: xr.Dataset, scene: Scene, field: tuple[np.ndarray, np.ndarray]) -> list[dict]:
    """The measures of metrics/surface.py on every section (track × offset) of the final surface [µm].

    Evaluation window of a section: the track's extent less trim_start_DL · D_L after its start and
    trim_end_DL · D_L before its end (track_lines), and less the columns still above the solidus at the end.
    A section is steady when the means of its window's two halves differ by at most
    steady_tolerance · |d_m| + Ra. Tracks along y (a layer turned by 90°) are measured the same way on the
    transposed surface; a scan at another angle gives rows of NaN."""
    st, dx = scene.surface, scene.cell_m
    tl = track_lines(scene)
    nan_keys = ("d_m_um", "ra_um", "ripple_spacing_um", "ripple_amplitude_um", "continuity", "d_m_drift_um")
    if tl is None:
        return [{"track": t, "offset_um": o / UM, **{k: float("nan") for k in nan_keys}, "steady": False}
                for t in range(scene.scan.tracks) for o in section_offsets_m(scene)]
    h, solid = (tl.frame(f) for f in field)
    along, window = tl.window(ds)
    across = ds["y" if tl.axis == "x" else "x"].values
    powder = has_powder_track(scene)
    thr = st.track_threshold_um * UM
    rows = []
    for track, yc in enumerate(tl.lines):
        for off in section_offsets_m(scene):
            j = int(np.clip(np.floor((yc + off) / dx), 0, h.shape[0] - 1))
            sel = window & solid[j]
            xs, z = along[sel], h[j, sel]
            row = {"track": track, "offset_um": off / UM, "y_um": float(across[j] / UM),
                   "evaluation_length_um": float(sel.sum() * dx / UM), "solidified_fraction": float(sel.sum() / max(1, window.sum()))}
            if xs.size < 2:
                rows.append(row | {k: float("nan") for k in nan_keys} | {"steady": False})
                continue
            d_m, ra = float(np.mean(z)), surface.roughness_ra(xs, z)
            spacing, amp = surface.ripple(xs, z)
            half = z.size // 2
            drift = float(np.mean(z[z.size - half:]) - np.mean(z[:half]))
            row.update(d_m_um=d_m / UM, ra_um=ra / UM, ripple_spacing_um=spacing / UM, ripple_amplitude_um=amp / UM,
                       continuity=surface.continuity(h[j, window], 0.0, thr) if powder else float("nan"),
                       d_m_drift_um=drift / UM, steady=bool(abs(drift) <= st.steady_tolerance * abs(d_m) + ra))
            rows.append(row)
    return rows


def chevron_of(ds: xr.Dataset, scene: Scene, field: tuple[np.ndarray, np.ndarray], tl) -> float:
    """The first track's chevron angle [deg] (surface.chevron_angle) over its evaluation window, within a
    beam radius of its centre line; NaN when part of that patch has not solidified or holds no metal."""
    if tl is None:
        return float("nan")
    h, solid = (tl.frame(f) for f in field)
    along, cols = tl.window(ds)
    across = ds["y" if tl.axis == "x" else "x"].values
    R = scene.laser.radius_um * UM
    rows = np.abs(across - tl.lines[0]) <= R
    if cols.sum() < 8 or not solid[np.ix_(rows, cols)].all():
        return float("nan")
    return surface.chevron_angle(along[cols], across, h[:, cols], float(tl.lines[0]), R)


def seam_metrics(ds: xr.Dataset, scene: Scene, field: tuple[np.ndarray, np.ndarray], tl, centre_d_m_um: list[float]) -> dict:
    """Whether neighbouring powder tracks joined, along the seams midway between their centre lines over the
    evaluation window: ``seam_continuity``, the least over the seams of the fraction of the seam where the
    surface stands surface.track_threshold_um above the substrate top (surface.continuity: 1 = joined all
    along, below it a discontinuity between the tracks, the paper's Fig. 10a–b), and ``seam_depth_um``, the
    mean over the seams of the neighbours' centre d_m less the seam's mean height where solidified (a groove
    between the tracks). NaN on a bare plate, for one track or a scan not along a grid axis."""
    nan = {"seam_continuity": float("nan"), "seam_depth_um": float("nan")}
    if tl is None or len(tl.lines) < 2 or not has_powder_track(scene):
        return nan
    h, solid = (tl.frame(f) for f in field)
    _, window = tl.window(ds)
    if not window.any():
        return nan
    thr = scene.surface.track_threshold_um * UM
    cont, depth = [], []
    for t, (a, b) in enumerate(zip(tl.lines, tl.lines[1:])):
        j = int(np.clip(np.floor(0.5 * (a + b) / scene.cell_m), 0, h.shape[0] - 1))
        cont.append(surface.continuity(h[j, window], 0.0, thr))
        sel = window & solid[j]
        if sel.any():
            depth.append(0.5 * (centre_d_m_um[t] + centre_d_m_um[t + 1]) - float(np.mean(h[j, sel])) / UM)
    return {"seam_continuity": float(min(cont)),
            "seam_depth_um": float(np.mean(depth)) if depth and np.isfinite(depth).all() else float("nan")}


def surface_metrics(ds: xr.Dataset, scene: Scene, field: tuple[np.ndarray, np.ndarray] | None = None) -> dict:
    """The measures of the centre section of the first track (the table's columns) and every section;
    field: surface_field(ds, scene) when the caller has it already."""
    field = surface_field(ds, scene) if field is None else field
    rows = surface_sections(ds, scene, field)
    centre = min((r for r in rows if r["track"] == 0), key=lambda r: abs(r["offset_um"]))
    out = {"height_change_um": centre["d_m_um"], "ra_um": centre["ra_um"],
           "ripple_spacing_um": centre["ripple_spacing_um"], "ripple_amplitude_um": centre["ripple_amplitude_um"],
           "continuity": centre["continuity"], "surface_steady": centre["steady"], "sections": rows}
    centres = [min((r for r in rows if r["track"] == t), key=lambda r: abs(r["offset_um"])) for t in range(scene.scan.tracks)]
    steps = [b["d_m_um"] - a["d_m_um"] for a, b in zip(centres, centres[1:])]
    out["step_height_um"] = float(np.mean(np.abs(steps))) if steps else float("nan")   # multi-track: between neighbours
    out["track_width_um"] = float("nan")
    tl = track_lines(scene)
    out["chevron_angle_deg"] = chevron_of(ds, scene, field, tl)
    out.update(seam_metrics(ds, scene, field, tl, [c["d_m_um"] for c in centres]))
    if tl is not None and has_powder_track(scene):
        _, cols = tl.window(ds)
        if cols.any():
            across = ds["y" if tl.axis == "x" else "x"].values
            out["track_width_um"] = surface.track_width(across, np.nanmean(tl.frame(field[0])[:, cols], axis=1), 0.0,
                                                        scene.surface.track_threshold_um * UM) / UM
    return out


def surface_dataset(ds: xr.Dataset, field: tuple[np.ndarray, np.ndarray]) -> xr.Dataset:
    """h(x, y) of the final surface relative to the substrate top (field = surface_field), and its solidified
    mask, as a small netCDF."""
    scene = scene_of(ds)
    h, solid = field
    from ..io.checkpoint import global_attrs
    attrs = global_attrs("surface", ds.attrs["config_json"], float(ds.attrs["simulated_time_s"]), int(ds.attrs["steps"]),
                         0.0, source_stage="melt", substrate_top_m=scene.domain.substrate_um * UM,
                         section_offsets_m=np.array(section_offsets_m(scene)))
    return xr.Dataset({"surface_height": (("y", "x"), h, {"units": "m", "long_name": "top surface of the solidified part "
                                                          "above the substrate top (sub-cell, metrics/surface.py)"}),
                       "solidified": (("y", "x"), solid.astype(np.int8), {"units": "1", "long_name": "1 = the column's "
                                                                          "top metal is below the solidus at the end"})},
                      coords={a: ds[a] for a in ("x", "y")}, attrs=attrs)


def write_metrics(melt_nc: str | Path, out: str | Path, surface_nc: str | Path | None = None) -> dict:
    """metrics.json of a melt checkpoint (and, when asked, its surface h(x, y) as surface.nc), atomically."""
    from ..io.checkpoint import write_checkpoint
    ds = read_checkpoint(melt_nc, "melt", require=("pool_width", "diag_time"))
    field = surface_field(ds, scene_of(ds))          # labelled once, for the metrics and the surface file
    m = melt_metrics(ds, field)
    if surface_nc is not None:
        write_checkpoint(surface_dataset(ds, field), surface_nc)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(out.suffix + ".tmp")
    tmp.write_text(json.dumps(m, indent=2, sort_keys=True) + "\n")
    tmp.replace(out)
    return m
