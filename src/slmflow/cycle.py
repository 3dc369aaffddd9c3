"""The build cycle (paper §3.3–3.4): the scene of a later layer, derived from the case's layer-0 scene.

The pipeline runs, per case, pack → melt → cleanup → replace → layer → melt … (workflow/rules/cycle.smk).
Layer n (from 0) melts on the part of layer n − 1 (stages/melt.py ``--part``: its cleaned α1, and its
temperature when cycle.part_temperature = carried) with the bed the layer stage spread over it.

The domain of layer n is the layer-0 domain plus n powder layers on top (powder.roller.layer_um each), the
plate and the grid's origin unchanged, so the part keeps its cells and the substrate its meaning for
every measure. The alternative, a window of fixed height moving up with the layers and the part below it
cut off as a cooled substrate, keeps the cost per layer constant but cuts through whatever lies at the
window's bottom: for the single and few-track cases of the paper that is loose powder beside the track
and the seams between tracks, not a solid plate. The domain's growth is one layer of cells a layer (the
flow's active box does not grow: it follows the melt), so for the paper's two-layer case the cost grows
by the height ratio of the two domains (benchmarks, part q).

The scan of layer n is turned by n × scan.layer_rotation_deg about the centre of the pattern; a turn that
puts a track outside the domain is refused (the scene's own validation).
"""

from __future__ import annotations

import math

import numpy as np

from .config import UM, Scene, validate_scene
from .errors import InputError


def layer_thickness_um(scene: Scene) -> float:
    """The layer thickness of the build [µm]: the roller's gap above the layer below (powder.roller.layer_um)."""
    if scene.powder is None or not scene.physics.powder:
        raise InputError("cycle: a later layer needs a powder build (physics.powder = true and the study's powder: "
                         "section): the layer stage spreads the next layer's powder")
    return scene.powder.roller.layer_um


def pattern_centre_um(scene: Scene) -> tuple[float, float]:
    """Centre of the scan pattern's bounding box [µm] (the point a layer rotation turns it about)."""
    pts = [p for ends in scene.scan.track_ends_um(scene.laser.radius_um) for p in ends]
    xs, ys = [p[0] for p in pts], [p[1] for p in pts]
    return 0.5 * (min(xs) + max(xs)), 0.5 * (min(ys) + max(ys))


def layer_scene(scene: Scene, n: int, source: str = "cycle") -> Scene:
    """The scene of layer n of the build whose layer 0 is `scene` (module docstring); InputError with one line
    when it does not fit (a track turned out of the domain)."""
    if n < 0:
        raise InputError(f"{source}: layer = {n}: must be ≥ 0")
    if scene.cycle.layer != 0:
        raise InputError(f"{source}: cycle.layer = {scene.cycle.layer}: derive later layers from the layer-0 scene")
    if n == 0:
        return scene
    L = layer_thickness_um(scene)
    tree = scene.model_dump(mode="json")
    d = tree["domain"]
    d["size_um"][2] = d["size_um"][2] + n * L
    d["powder_layer_um"] = d["powder_layer_um"] + n * L
    sc = tree["scan"]
    turn = n * scene.scan.layer_rotation_deg
    if turn % 360.0:
        cx, cy = pattern_centre_um(scene)
        a = math.radians(turn)
        x, y = sc["start_um"][0] - cx, sc["start_um"][1] - cy
        sc["start_um"] = [cx + x * math.cos(a) - y * math.sin(a), cy + x * math.sin(a) + y * math.cos(a)]
        sc["angle_deg"] = scene.scan.angle_deg + turn
    if scene.laser.focus_z_um is not None:          # the focus stays on the working plane as the platform lowers
        tree["laser"]["focus_z_um"] = scene.laser.focus_z_um + n * L
    tree["cycle"]["layer"] = n
    return validate_scene(tree, f"{source} [layer {n}]")


def part_top(alpha: np.ndarray, dx: float, scene: Scene) -> float:
    """Height [m] of the top of the part below a later layer: the mean metal height of the columns (Σ_z α1 Δx)
    over the scanned area, the bounding box of the scan's centre lines widened by the beam radius. The melt
    pool of a later layer is measured from it, as a first layer's is from the plate's top."""
    R = scene.laser.radius_um
    pts = [p for ends in scene.scan.track_ends_um(R) for p in ends]
    _, ny, nx = alpha.shape
    i0, i1 = (int(np.clip(round(v * UM / dx), 0, nx)) for v in (min(p[0] for p in pts) - R, max(p[0] for p in pts) + R))
    j0, j1 = (int(np.clip(round(v * UM / dx), 0, ny)) for v in (min(p[1] for p in pts) - R, max(p[1] for p in pts) + R))
    return float(alpha[:, j0:max(j1, j0 + 1), i0:max(i1, i0 + 1)].sum(axis=0).mean()) * dx


#: Relative round-off allowed when a particle's radius is compared with Δx/2 (radii go through netCDF as
#: float64 unchanged; this only absorbs the arithmetic of Δx/2 itself).
RADIUS_RTOL = 1e-9


def part_stand_ins(p, alpha: np.ndarray, dx: float) -> np.ndarray:
    """Mask of the particles of a bed that stand in for the part below (the replace stage's fixed spheres of
    diameter Δx at part cell centres): fixed, of radius Δx/2, their centre in a cell of the part (α1 ≥ ½).
    The part itself is metal in the next melt, so they are left out; powder fused to the part (fixed, of
    its own size) stays powder."""
    from .diagnostics import METAL_THRESHOLD
    nz, ny, nx = alpha.shape
    idx = np.floor(p.pos / dx).astype(np.int64)
    inside = np.all((idx >= 0) & (idx < np.array([nx, ny, nz])), axis=1)
    out = np.zeros(p.n, bool)
    k = np.where(inside & p.fixed & np.isclose(p.rad, 0.5 * dx, rtol=RADIUS_RTOL, atol=0.0))[0]
    out[k] = alpha[idx[k, 2], idx[k, 1], idx[k, 0]] >= METAL_THRESHOLD
    return out
