"""Typed, documented configuration of one scene (pydantic v2).

User YAML uses unit-suffixed keys (``power_W``, ``cell_um``); :meth:`Scene.si` and the helpers below give
SI values to the physics. A scene is validated once, here: everything downstream may assume it is sane.
Invalid input raises :class:`~slmflow.errors.InputError` with one line naming the key, the value and what
is allowed (:func:`load_scene`, :func:`validate_scene`).
"""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from .constants import STANDARD_GRAVITY
from .errors import InputError

UM = 1e-6
US = 1e-6

#: Round-off allowed when a track's end is checked against the domain's side [µm] (a rotated pattern's
#: corners land on a side to within cos/sin round-off).
TRACK_SLACK_UM = 1e-6

#: The finest resolution the laser model accepts: the cell must resolve the beam radius R0 by this many cells.
MIN_CELLS_PER_RADIUS = 4


class _Section(BaseModel):
    # inf and NaN are refused at validation (a 1e308 W laser fails later as a numerical error otherwise)
    model_config = ConfigDict(extra="forbid", validate_assignment=True, allow_inf_nan=False)


class Domain(_Section):
    """The box of a build, for every stage: metal substrate (or the DEM's substrate wall) at the bottom, gas
    above it. The melt stage needs cell_um (its grid); the powder stages (DEM) use size and substrate alone."""

    size_um: tuple[float, float, float] = Field(..., description="box size Lx, Ly, Lz [µm]; x is the scan and spreading direction")
    cell_um: float | None = Field(None, gt=0, description="uniform cell size Δx of the melt grid [µm]; must divide each side "
                                  "and the substrate and be ≤ R0/4; required by the melt stage, unused by pack and layer")
    substrate_um: float = Field(..., gt=0, description="thickness of the metal plate at the bottom (the substrate top) [µm]")
    powder_layer_um: float = Field(0.0, ge=0, description="powder layer thickness above the plate [µm] (needs physics.powder)")

    @model_validator(mode="after")
    def _sizes(self) -> "Domain":
        for axis, L in zip("xyz", self.size_um):
            if L <= 0:
                raise ValueError(f"size_um[{axis}] = {L}: must be > 0")
        if self.substrate_um + self.powder_layer_um >= self.size_um[2]:
            raise ValueError(f"substrate_um + powder_layer_um = {self.substrate_um + self.powder_layer_um}: "
                             f"must be < Lz = {self.size_um[2]} (leave gas above the bed)")
        if self.cell_um is None:
            return self
        for axis, L in zip("xyz", self.size_um):
            n = L / self.cell_um
            if abs(n - round(n)) > 1e-6 * max(1.0, n) or round(n) < 1:
                raise ValueError(f"size_um[{axis}] = {L} is not a whole number of cells of {self.cell_um} µm")
        nsub = self.substrate_um / self.cell_um
        if abs(nsub - round(nsub)) > 1e-6 * max(1.0, nsub):
            raise ValueError(f"substrate_um = {self.substrate_um} is not a whole number of cells of {self.cell_um} µm")
        return self

    @property
    def shape(self) -> tuple[int, int, int]:
        """Cells (nz, ny, nx): arrays are stored z, y, x (x fastest), as in the checkpoints."""
        nx, ny, nz = (int(round(L / self.cell_um)) for L in self.size_um)
        return nz, ny, nx


class Laser(_Section):
    """The beam (paper Eq. 12–13)."""

    power_W: float = Field(..., gt=0, description="laser power P [W]")
    radius_um: float = Field(..., gt=0, description="beam radius R0 = D_L/2 at the focus [µm] (1/e² radius of the Gaussian)")
    distribution: Literal["gaussian", "uniform"] = Field("gaussian", description="energy distribution: gaussian (Eq. 12) or uniform (top hat of radius R0, same total power)")
    speed_m_per_s: float = Field(..., gt=0, description="scan speed v_L [m/s]")
    absorptivity: float = Field(1.0, gt=0, le=1, description="fraction of P entering the material [-]; 1.0 reproduces the paper's model")
    wavelength_nm: float = Field(1070.0, gt=0, description="laser wavelength λ [nm] (Eq. 12 divergence term)")
    focus_z_um: float | None = Field(None, description="height z_f of the focus above the domain bottom [µm]; null = top of the bed")
    absorption_model: Literal["by_state", "beer_lambert", "surface", "raytrace"] = Field(
        "by_state", description="by_state: Eq. 12 down each metal column with γ by the metal's state, γ2 (the "
        "four-cell rule) for bulk metal and melt, γ1 for powder particles; beer_lambert: Eq. 12–13 as the paper "
        "writes them, γ(T) from γ1 to γ2 by temperature in every metal cell (a cold plate absorbs with the "
        "powder's γ1); surface: all of a column's power in its top metal cell (a surface flux, as in the "
        "Eagar–Tsai solution); raytrace: rays from the beam's profile reflect specularly off the VOF's PLIC "
        "surface, each hit absorbing its Fresnel share (the material's optical_constants), so the absorptivity "
        "follows from the surface's shape (a keyhole traps the beam) instead of a fitted number")
    rays: int = Field(2048, ge=16, le=1_000_000, description="raytrace: rays a step, of equal power, on a Vogel "
                      "spiral over the beam's profile")
    ray_power_cutoff: float = Field(1e-3, gt=0, lt=1, description="raytrace: a ray whose power has fallen "
                                    "below this fraction of its start is absorbed where it is [-]")

    @model_validator(mode="after")
    def _raytrace_absorptivity(self) -> "Laser":
        if self.absorption_model == "raytrace" and self.absorptivity != 1.0:
            raise ValueError("laser.absorptivity must be 1 with absorption_model raytrace (the Fresnel "
                             f"reflections give the absorptivity), got {self.absorptivity:g}")
        return self


class Scan(_Section):
    """Scan path: parallel tracks, the first from start_um along the direction angle_deg, the next ones
    offset by the hatch to the left of the scan direction (+y for angle 0); the laser is off while it jumps
    from one track's end to the next one's start, and for dwell_us after it."""

    tracks: int = Field(1, ge=1, description="number of tracks")
    hatch_um: float = Field(0.0, ge=0, description="hatch distance between track centre lines [µm]")
    hatch_DL: float | None = Field(None, gt=0, description="the hatch distance as a fraction of the beam diameter "
                                   "D_L = 2 R0 (replaces hatch_um when given; the paper's Table 4: 1.25, 1.0, 0.75) [-]")
    pattern: Literal["unidirectional", "bidirectional"] = Field("unidirectional", description="unidirectional: every "
                                                                "track along the scan direction; bidirectional: alternate")
    start_um: tuple[float, float] = Field(..., description="(x, y) of the first track's start [µm]")
    length_um: float = Field(..., gt=0, description="length of each track [µm]")
    dwell_us: float = Field(0.0, ge=0, description="time the laser stays off between the end of a track and the start "
                            "of the next (the jump itself is instantaneous) [µs]")
    angle_deg: float = Field(0.0, description="scan direction in the x-y plane, from +x towards +y [deg]; a study's "
                             "later layers add layer_rotation_deg to it per layer")
    layer_rotation_deg: float = Field(0.0, description="rotation of the scan pattern from one layer to the next, about "
                                      "the centre of the pattern (the build cycle: layer n scans at angle_deg + n × this; "
                                      "a rotation that puts a track outside the domain is refused) [deg]")

    def hatch(self, radius_um: float) -> float:
        """The hatch distance [µm] (hatch_DL × 2 R0 when hatch_DL is given)."""
        return self.hatch_um if self.hatch_DL is None else self.hatch_DL * 2 * radius_um

    def track_ends_um(self, radius_um: float) -> list[tuple[tuple[float, float], tuple[float, float]]]:
        """((x, y) start, (x, y) end) of every track's centre line [µm], in scan order (bidirectional tracks
        run back from the end)."""
        a = math.radians(self.angle_deg)
        d, n = (math.cos(a), math.sin(a)), (-math.sin(a), math.cos(a))
        x0, y0 = self.start_um
        hatch, L = self.hatch(radius_um), self.length_um
        out = []
        for i in range(self.tracks):
            s = (x0 + i * hatch * n[0], y0 + i * hatch * n[1])
            e = (s[0] + L * d[0], s[1] + L * d[1])
            out.append((e, s) if self.pattern == "bidirectional" and i % 2 == 1 else (s, e))
        return out


class Physics(_Section):
    """Which terms of the model are built (off means absent: a term switched off is never run)."""

    flow: bool = Field(False, description="melt-pool flow: two-phase VOF Navier–Stokes (Eq. 6, 8, 10) with the advection of Eq. 11, "
                       "solved only in the active region round the melt (see the flow section)")
    surface_tension: bool = Field(True, description="surface tension (Eq. 8, balanced-force CSF with height-function curvature); used only with flow")
    marangoni: bool = Field(True, description="Marangoni stress dσ/dT (Eq. 8); used only with flow")
    recoil: bool = Field(True, description="recoil pressure 0.54 p_sat (Eq. 8); used only with flow")
    darcy: bool = Field(True, description="Darcy mushy-zone damping (Eq. 8, K_c and C_k in the flow section); used only with flow")
    evaporation: bool = Field(True, description="evaporative heat loss at the metal surface (Eq. 11, last term)")
    evaporation_law: Literal["clausius_clapeyron", "as_printed"] = Field(
        "clausius_clapeyron", description="the exponent of Eq. 11's evaporation loss: 'clausius_clapeyron' = "
        "L_v M (T − T_LV)/(R T T_LV), as Eq. 8 writes it for the recoil; 'as_printed' = L_v M (T − T_LV)/(R T_LV), "
        "Eq. 11 as the paper prints it (dimensionally a temperature: e^8 per kelvin for Ti-6Al-4V, so the loss pins "
        "the surface within a kelvin of T_LV; solved implicitly per cell, surface_losses.py)")
    radiation: bool = Field(True, description="radiative heat loss at the metal surface (Eq. 11)")
    convection: bool = Field(True, description="convective heat loss at the metal surface (Eq. 11)")
    powder: bool = Field(False, description="powder particles in the melt: the bed of a pack/layer checkpoint (slmflow melt "
                         "--powder, or the study's bed) as the fictitious domain of the resolved CFD–DEM (paper §2.2–2.3): "
                         "heated through, melted into the melt (powder.melting); with flow, obstacles to the melt")
    particle_motion: bool = Field(False, description="powder particles moved by the melt: the fluid force of Eq. 5 on each "
                                  "particle drives the DEM (contacts, gravity), sub-cycled in each flow step; moved particles "
                                  "are re-voxelised and carry their heat (coupling/motion.py). Cold particles at rest sleep. "
                                  "Off: the particles rest where the bed put them. Used only with powder and flow")


class Flow(_Section):
    """Numerics and constants of the melt-pool flow (used only with physics.flow)."""

    darcy_Kc_kg_per_m3_s: float = Field(1e13, gt=0, description="Darcy permeability coefficient K_c (Eq. 8) [kg m⁻³ s⁻¹]; the paper "
                                        "gives none. A solid seeps at ≈ ∇p C_k/K_c under the melt's pressure: measured beside a "
                                        "Marangoni-driven melt, 1.6e-6 m/s at 1e10, 1.6e-8 at 1e12, 1.8e-9 at 1e13 (tests/physics: a solid must stay below 1e-8 m/s)")
    darcy_Ck: float = Field(1e-3, gt=0, description="C_k of Eq. 8, which keeps the Darcy term finite in solid metal [-]")
    active_band_cells: int = Field(4, ge=1, description="cells added on every side of the bounding box of the melt to form the active region")
    active_margin_K: float = Field(50.0, ge=0, description="metal within this of the solidus counts as melt for the active region [K]")
    pressure_tol: float = Field(1e-8, gt=0, lt=1, description="relative residual of the pressure solve [-]")
    viscous_tol: float = Field(1e-10, gt=0, lt=1, description="relative residual of the implicit viscous solve, in its preconditioner's norm √(rᵀM⁻¹r / bᵀM⁻¹b) (flow/viscosity.py) [-]")
    gravity_m_per_s2: float = Field(STANDARD_GRAVITY, ge=0, description="gravity along −z [m/s²]")
    lid: Literal["wall", "absorbing"] = Field("wall", description="the domain's top: 'wall' = closed (metal thrown up collects "
                                              "under it and marks the pool domain_bound); 'absorbing' = metal reaching the top "
                                              "layer of cells leaves the domain as spatter, its volume and enthalpy booked "
                                              "(ejected_volume_m3, ejected_J) so the balances close")
    vaporize_above_K: float | None = Field(1.0e4, gt=0, description="metal hotter than this is vapour and leaves the domain, "
                                           "booked with the spatter (flow/vapour.py: sub-cell fragments in the beam have no "
                                           "temperature where Eq. 11's evaporation balances the laser) [K]; null = never")
    recoil_onset: Literal["all", "boiling"] = Field("all", description="where the recoil pressure of Eq. 8 acts: 'all' = at every "
                                                  "temperature, as Eq. 8 is written (0.54·p_sat is already 1.8e4 Pa at 2750 K for "
                                                  "Ti-6Al-4V); 'boiling' = only where T ≥ T_LV, as the paper's §2.2 text puts it "
                                                  "('when the temperature of the metal surface reaches the boiling temperature')")


class Environment(_Section):
    """Ambient conditions (paper Table 3)."""

    initial_K: float = Field(300.0, gt=0, description="initial temperature T0 of metal and gas [K]")
    ambient_K: float = Field(300.0, gt=0, description="reference temperature T_ref of convection and radiation losses [K]")
    pressure_Pa: float = Field(101000.0, gt=0, description="ambient pressure p0 [Pa] (recoil and evaporation, Eq. 8, 11)")


class Numerics(_Section):
    """Run control."""

    t_end_us: float = Field(..., gt=0, description="simulated end time [µs]")
    cfl: float = Field(0.9, gt=0, le=1, description="safety factor on every term's stable time step (1 = at the limit) [-]")
    checkpoint_every_us: float = Field(..., gt=0, description="interval between stored snapshots and restart points [µs]")
    diagnostics_every_us: float | None = Field(None, gt=0, description="interval of the diagnostics time series [µs]; null = checkpoint_every_us/10")
    threads: int = Field(0, ge=0, description="Numba threads; 0 = all cores")
    restart_every_min: float | None = Field(5.0, gt=0, description="wall-clock minutes between restart points "
                                            "besides those at the checkpoints, so that a run killed by a "
                                            "scheduler's time limit loses at most this; null = at the checkpoints only")
    dt_max_us: float | None = Field(None, gt=0, description="largest time step requested [µs]; the controller cuts it to the "
                                    "smallest stable limit of the active terms × cfl; null = the limits alone")


class SurfaceSettings(_Section):
    """Where and how the solidified surface is measured (metrics/surface.py; paper §3.3, Fig. 6–7)."""

    section_offsets_um: list[float] = Field([0.0], description="longitudinal sections: offsets of the profiles from each "
                                            "track's centre line along y [µm] (the paper's Fig. 6a: −50, 0, 50 for its "
                                            "400 µm wide domain)")
    section_offsets_DL: list[float] | None = Field(None, description="the same as fractions of the beam diameter D_L "
                                                   "(replaces section_offsets_um when given) [-]")
    trim_start_DL: float = Field(0.5, ge=0, description="the start transient cut off each section: this many beam "
                                 "diameters after the track's start [-]")
    trim_end_DL: float = Field(0.5, ge=0, description="the end transient cut off: this many beam diameters before the "
                               "track's end; columns whose surface is still above the solidus at the end are left out "
                               "too (not yet solidified) [-]")
    steady_tolerance: float = Field(0.05, gt=0, description="a measure is steady over its window when the means of the "
                                    "window's two halves differ by at most this fraction of its mean [-]")
    track_threshold_um: float = Field(5.0, gt=0, description="powder tracks: the track is present where its surface stands "
                                      "at least this far above the substrate top (continuity, width) [µm]")
    regime_layer_um: float | None = Field(None, gt=0, description="process regime: the layer a track must melt through "
                                          "(lack of fusion below it), as a pool depth below the substrate top [µm]; null = 50 "
                                          "on a bare plate, one cell with physics.powder (the pool melted through "
                                          "the powder into the plate) (metrics/regime.py)")
    keyhole_depth_to_width: float = Field(0.5, gt=0, description="process regime: a pool deeper than this × its width "
                                          "is keyhole mode [-]")
    min_continuity: float = Field(0.9, gt=0, le=1, description="process regime: a powder track present over less than "
                                  "this fraction of its section is balling / discontinuous [-]")


class CycleSettings(_Section):
    """The build cycle (melt → cleanup → replace → layer → melt): which layer a scene melts and how the
    next melt takes the part below (stages/melt.py --part; a study's ``layers``)."""

    layers: int = Field(1, ge=1, description="layers the build melts, one after another on the part of the one "
                        "below (needs physics.powder: each later layer is spread powder); a study's top-level "
                        "`layers:` sets it for every powder case that does not set its own")
    layer: int = Field(0, ge=0, description="the layer this scene melts, from 0 (set by the study for its later "
                       "layers: the domain grows by powder.roller.layer_um a layer, the scan turns by "
                       "scan.layer_rotation_deg)")
    part_temperature: Literal["ambient", "carried"] = Field(
        "ambient", description="temperature of the part below when the next layer's melt starts: 'ambient' = "
        "cooled to environment.initial_K (the time between layers is long against the track's), 'carried' = the "
        "previous melt's final temperature field")


class Scene(_Section):
    """One simulation: material + domain + laser + scan + physics + numerics."""

    material: str = Field("Ti6Al4V", description="material name in config/materials/ or a path to a material .yaml")
    domain: Domain
    laser: Laser
    scan: Scan
    physics: Physics = Physics()
    environment: Environment = Environment()
    flow: Flow = Flow()
    numerics: Numerics
    surface: SurfaceSettings = Field(default_factory=SurfaceSettings, description="where and how the solidified "
                                     "surface is measured (metrics)")
    cycle: CycleSettings = Field(default_factory=CycleSettings, description="the build cycle: the layer and how "
                                 "the part below enters the next melt")
    powder: "PowderSettings | None" = Field(None, description="the build's powder settings, shared with the pack and "
                                           "layer stages (a study copies its powder section here); used by the melt "
                                           "stage with physics.powder")

    @model_validator(mode="after")
    def _geometry(self) -> "Scene":
        d, las, sc = self.domain, self.laser, self.scan
        if d.cell_um is None:
            raise ValueError("domain.cell_um: required key is missing (the melt grid's cell size)")
        if d.cell_um > las.radius_um / MIN_CELLS_PER_RADIUS * (1 + 1e-9):
            raise ValueError(f"domain.cell_um = {d.cell_um}: must be ≤ laser.radius_um/{MIN_CELLS_PER_RADIUS} = "
                             f"{las.radius_um / MIN_CELLS_PER_RADIUS:g} µm")
        Lx, Ly, _ = d.size_um
        if sc.tracks > 1 and sc.hatch(las.radius_um) <= 0:
            raise ValueError(f"scan.hatch_um = {sc.hatch_um}: must be > 0 when scan.tracks > 1")
        for i, ends in enumerate(sc.track_ends_um(las.radius_um)):
            for x, y in ends:
                if not (-TRACK_SLACK_UM <= x <= Lx + TRACK_SLACK_UM and -TRACK_SLACK_UM <= y <= Ly + TRACK_SLACK_UM):
                    raise ValueError(f"scan: track {i + 1} of {sc.tracks} leaves the domain [0, {Lx:g}] × [0, {Ly:g}] µm "
                                     f"at (x, y) = ({x:.6g}, {y:.6g}) µm (check start_um, length_um, hatch, "
                                     f"angle_deg)")
        if self.cycle.layers > 1 and not self.physics.powder:
            raise ValueError(f"cycle.layers = {self.cycle.layers}: needs physics.powder = true (a later layer is spread "
                             f"powder); allowed on a bare plate: 1")
        if self.cycle.layer >= self.cycle.layers:
            raise ValueError(f"cycle.layer = {self.cycle.layer}: must be < cycle.layers = {self.cycle.layers}")
        if d.powder_layer_um > 0 and not self.physics.powder:
            raise ValueError(f"domain.powder_layer_um = {d.powder_layer_um}: needs physics.powder = true; allowed: 0")
        return self

    # --- derived, SI ------------------------------------------------------------------------------
    @property
    def cell_m(self) -> float:
        return self.domain.cell_um * UM

    @property
    def t_end_s(self) -> float:
        return self.numerics.t_end_us * US

    def config_json(self) -> str:
        """Canonical JSON of the full config (every default filled in): stored in each checkpoint."""
        return json.dumps(self.model_dump(mode="json"), sort_keys=True, separators=(",", ":"))

    def config_hash(self) -> str:
        return hashlib.sha1(self.config_json().encode()).hexdigest()[:16]


def format_validation_error(exc: ValidationError, prefix: str = "") -> str:
    """One line: ``key = value: what is allowed`` from the first pydantic error."""
    err = exc.errors()[0]
    loc = ".".join(str(p) for p in err["loc"] if p != "__root__")
    msg = err["msg"].removeprefix("Value error, ")
    val = err.get("input")
    if err["type"] == "extra_forbidden":
        return f"{prefix}{loc}: unknown key (check spelling and units suffix; see config/README.md)"
    if err["type"] == "missing":
        return f"{prefix}{loc}: required key is missing"
    if isinstance(val, dict) or loc == "":
        return f"{prefix}{loc + ': ' if loc else ''}{msg}"
    return f"{prefix}{loc} = {val!r}: {msg}"


def _validate(model: type[BaseModel], data: Any, source: str, sections: str):
    """model.model_validate(data), or InputError with one line naming the key, value and what is allowed."""
    if not isinstance(data, dict):
        raise InputError(f"{source}: expected a mapping of sections ({sections}, …), got {type(data).__name__}")
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise InputError(format_validation_error(exc, f"{source}: ")) from None


def validate_scene(data: dict[str, Any], source: str = "config") -> Scene:
    """Validate a scene mapping; InputError with one line when bad."""
    return _validate(Scene, data, source, "domain, laser, scan")


class _UniqueKeyLoader(yaml.SafeLoader):
    """YAML's safe loader that refuses a key given twice in one mapping (plain YAML keeps the last)."""

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                raise yaml.constructor.ConstructorError(None, None, f"duplicate key {key!r}", key_node.start_mark)
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


def read_yaml(path: str | Path) -> Any:
    """A YAML file's content; InputError with one line when it is missing, not UTF-8, not YAML, or gives a key
    twice."""
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{p}: no such file")
    try:
        return yaml.load(p.read_text(encoding="utf-8"), Loader=_UniqueKeyLoader)  # noqa: S506 (a SafeLoader)
    except UnicodeDecodeError as exc:
        raise InputError(f"{p}: not UTF-8 text (byte {exc.start})") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark else ""
        problem = getattr(exc, "problem", None)
        what = f": {problem}" if problem and "duplicate key" in problem else ""
        raise InputError(f"{p}: not valid YAML{where}{what}") from None


def load_scene(path: str | Path) -> Scene:
    """Read and validate a scene YAML file."""
    return validate_scene(read_yaml(path), str(path))


def scene_json_schema() -> dict:
    """JSON schema of a scene, exported to workflow/schemas/scene.schema.json (kept in sync by a test)."""
    return Scene.model_json_schema()


# ================================================================================================
# Powder scenes (stages pack and layer): DEM + optional unresolved CFD–DEM gas coupling (paper §2.1)
# ================================================================================================

class SizeDistribution(_Section):
    """Particle diameters (dem/psd.py). Default: Ti-6Al-4V of the paper's Fig. 1a read as radii 9–28 µm."""

    kind: Literal["lognormal", "tabulated", "monodisperse"] = Field("lognormal", description="distribution family")
    mean_diameter_um: float = Field(36.0, gt=0, description="mean diameter (lognormal: of the truncated distribution) or the diameter (monodisperse) [µm]")
    sigma_ln: float = Field(0.25, ge=0, description="standard deviation of ln d (lognormal) [-]")
    min_diameter_um: float = Field(18.0, gt=0, description="truncation: smallest diameter [µm]")
    max_diameter_um: float = Field(56.0, gt=0, description="truncation: largest diameter [µm]")
    table_edges_um: list[float] | None = Field(None, description="tabulated: diameter bin edges [µm], increasing")
    table_fractions: list[float] | None = Field(None, description="tabulated: number fraction per bin (len = edges − 1)")

    @model_validator(mode="after")
    def _check(self) -> "SizeDistribution":
        if self.min_diameter_um > self.max_diameter_um:
            raise ValueError(f"min_diameter_um = {self.min_diameter_um} > max_diameter_um = {self.max_diameter_um}")
        if self.kind == "tabulated":
            e, f = self.table_edges_um, self.table_fractions
            if not e or not f or len(e) != len(f) + 1 or any(b <= a for a, b in zip(e, e[1:])) or min(f) < 0 or sum(f) <= 0:
                raise ValueError("tabulated: table_edges_um must increase and have one more entry than table_fractions (≥ 0, sum > 0)")
        elif self.kind == "lognormal" and not (self.min_diameter_um < self.mean_diameter_um < self.max_diameter_um):
            raise ValueError(f"mean_diameter_um = {self.mean_diameter_um}: must lie inside [min_diameter_um, max_diameter_um]")
        return self

    @property
    def max_d_um(self) -> float:
        if self.kind == "monodisperse":
            return self.mean_diameter_um
        if self.kind == "tabulated":
            return self.table_edges_um[-1]
        return self.max_diameter_um

    @property
    def min_d_um(self) -> float:
        if self.kind == "monodisperse":
            return self.mean_diameter_um
        if self.kind == "tabulated":
            return self.table_edges_um[0]
        return self.min_diameter_um


class ContactSection(_Section):
    """Hertz–Mindlin contact constants (dem/contact.py). The paper does not list them; the defaults are
    common powder-spreading values for Ti-6Al-4V (e.g. Meier et al. 2019, Parteli & Pöschel 2016)."""

    young_modulus_Pa: float | None = Field(1.0e8, gt=0, description="Young's modulus used by the contacts [Pa]; null = the material's "
                                           "(110 GPa for Ti-6Al-4V). Default softened to 1e8 Pa, common for spreading: the time step grows "
                                           "~33x; overlaps grow ~(E0/E)^(2/5) but stay < 1 % of the radius at these speeds")
    restitution: float = Field(0.5, gt=0, le=1, description="normal restitution coefficient e [-]")
    friction: float = Field(0.5, ge=0, description="sliding friction coefficient μ (particle–particle and particle–wall) [-]")
    rolling_friction: float = Field(0.05, ge=0, description="rolling-resistance coefficient μr of the CDT model [-]")
    time_step_fraction: float = Field(0.15, gt=0, le=0.2, description="time step as a fraction of the smallest particle's Rayleigh time [-]")


class PackSection(_Section):
    """Stage pack: rain powder on the substrate, settle, strike off at the layer thickness, settle again."""

    layer_um: float = Field(100.0, gt=0, description="powder layer thickness above the substrate [µm] (paper: 100)")
    fill_factor: float = Field(1.6, ge=1, description="powder rained in, as a multiple of the layer volume at packing 0.55 [-]")
    seed: int = Field(1, ge=0, description="random seed of sizes and insertion positions (same seed → same bed)")


class RollerSection(_Section):
    """Stage layer: the roller (paper §3.1: radius 1000 µm, length 500 µm across the bed)."""

    radius_um: float = Field(1000.0, gt=0, description="roller radius [µm]")
    length_um: float = Field(500.0, gt=0, description="roller length along y [µm]; must cover the bed width")
    layer_um: float = Field(100.0, gt=0, description="new layer: gap between the roller's lowest point and the top of the layer below [µm]")
    speed_m_per_s: float = Field(0.1, gt=0, description="traverse speed of the roller along +x [m/s]")
    angular_velocity_rad_per_s: float | None = Field(None, description="spin about +y [rad/s]; null = speed/radius (rolling without slip "
                                                      "on the new layer: it compresses the powder, paper §3.1), 0 = a sliding cylinder, "
                                                      "negative = counter-rotation")
    standby_length_um: float = Field(200.0, gt=0, description="x extent of the standby powder heap in front of the roller [µm]")
    dose_factor: float = Field(1.5, ge=1, description="standby powder volume as a multiple of the new layer's (Lx × Ly × layer_um at packing 0.55) [-]")
    seed: int = Field(2, ge=0, description="random seed of the standby powder")


class GasSection(_Section):
    """Unresolved CFD–DEM gas (paper Eq. 2–4): off means the powder moves in vacuum (no drag, no buoyancy)."""

    enabled: bool = Field(False, description="couple the gas (Hill–Koch drag, buoyancy, locally averaged Navier–Stokes)")
    cell_um: float = Field(120.0, gt=0, description="gas cell size [µm]; must be ≥ 3 largest particle diameters (paper §2.1)")


class SettleSection(_Section):
    """When a settling run counts as static equilibrium."""

    ke_fraction: float = Field(1e-4, gt=0, lt=1, description="stop when kinetic energy < this fraction of its peak [-] ...")
    max_speed_m_per_s: float = Field(5e-3, gt=0, description="... and the fastest particle is slower than this [m/s]")
    max_time_us: float = Field(60000.0, gt=0, description="give up (error) if not at rest after this simulated time [µs]")
    check_every_us: float = Field(50.0, gt=0, description="how often the criteria are evaluated and progress shown [µs]")
    restart_every_min: float | None = Field(5.0, gt=0, description="wall-clock minutes between restart points of the pack "
                                            "and layer stages (<out>.restart.nc, taken at a check or a roller chunk; the "
                                            "same command resumes from it), so that a killed run loses at most this; "
                                            "null = none")


class MeltingSection(_Section):
    """When a powder particle in the melt becomes melt (coupling/resolved.py; paper §2.2–2.3, steps 2–3)."""

    criterion: Literal["any_cell_liquidus", "solidus_volume_fraction"] = Field(
        "any_cell_liquidus", description="any_cell_liquidus: as soon as one of its cells is above the liquidus (the paper, "
        "§2.2); solidus_volume_fraction: once solidus_volume_fraction of its volume is above the solidus")
    solidus_volume_fraction: float = Field(0.5, gt=0, le=1, description="share of the particle's volume above the solidus that "
                                           "melts it (criterion solidus_volume_fraction only) [-]")


class PowderSettings(_Section):
    """The powder of a build, shared by the pack and layer stages and (with physics.powder) the melt."""

    psd: SizeDistribution = Field(default_factory=SizeDistribution)
    contact: ContactSection = Field(default_factory=ContactSection)
    pack: PackSection = Field(default_factory=PackSection)
    roller: RollerSection = Field(default_factory=RollerSection)
    gas: GasSection = Field(default_factory=GasSection)
    settle: SettleSection = Field(default_factory=SettleSection)
    melting: MeltingSection = Field(default_factory=MeltingSection)


class PowderScene(PowderSettings):
    """A powder scene for the pack and layer stages: the build's material and domain (the one Domain type of
    every stage; cell_um unused) and its powder settings."""

    material: str = Field("Ti6Al4V", description="material name (MATERIALS_DIR/<name>.yaml) or path")
    domain: Domain

    @model_validator(mode="after")
    def _check(self) -> "PowderScene":
        Lx, Ly, Lz = self.domain.size_um
        if self.domain.substrate_um + self.pack.layer_um >= Lz:
            raise ValueError(f"pack.layer_um = {self.pack.layer_um}: substrate + layer must be < Lz = {Lz}")
        if self.psd.max_d_um >= min(Ly, self.pack.layer_um * 4):
            raise ValueError(f"psd: largest diameter {self.psd.max_d_um} µm does not fit the box width / layer")
        if self.domain.size_um[2] < self.domain.substrate_um + self.pack.layer_um + self.roller.layer_um + 2 * self.psd.max_d_um:
            raise ValueError(f"domain.size_um[z] = {Lz}: leave room for the new layer and the standby heap above the bed "
                             f"(≥ substrate + pack.layer_um + roller.layer_um + 2 largest diameters)")
        if self.roller.length_um < Ly:
            raise ValueError(f"roller.length_um = {self.roller.length_um}: must cover the bed width Ly = {Ly}")
        if self.gas.enabled and self.gas.cell_um < 3 * self.psd.max_d_um:
            raise ValueError(f"gas.cell_um = {self.gas.cell_um}: must be ≥ 3 largest particle diameters "
                             f"({3 * self.psd.max_d_um:g} µm, paper §2.1)")
        return self

    @property
    def settings(self) -> PowderSettings:
        """The powder settings alone (what a melt scene of the same build carries)."""
        return PowderSettings(**{k: getattr(self, k) for k in PowderSettings.model_fields})

    def config_json(self) -> str:
        return json.dumps(self.model_dump(mode="json"), sort_keys=True, separators=(",", ":"))


Scene.model_rebuild()


def validate_powder_scene(data: dict[str, Any], source: str = "config") -> PowderScene:
    """Validate a powder-scene mapping; InputError with one line when bad."""
    return _validate(PowderScene, data, source, "domain, psd, contact")


def load_powder_scene(path: str | Path) -> PowderScene:
    return validate_powder_scene(read_yaml(path), str(path))
