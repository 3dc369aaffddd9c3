"""Study tables: one row per case, unit suffixes in the column names."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pandas as pd

from .errors import InputError
from .study import canonical, load_study

MELT_POOL_COLUMNS = ["case", "power_W", "distribution", "flow", "powder", "width_um", "depth_um", "length_um",
                     "width_depth_ratio", "pool_steady", "height_change_um", "ra_um", "ripple_spacing_um",
                     "ripple_amplitude_um", "peak_T_K", "energy_balance_error", "domain_bound", "wall_s", "cells", "steps"]
#: Pores (every case) and the powder's particles (powder cases), metrics/powder.py.
PORE_PARTICLE_COLUMNS = ["pore_count", "porosity", "largest_pore_um", "particles_in_grid", "particles_melted",
                  "particles_partially_melted", "particles_sticking", "particles_ejected", "sticking_per_mm",
                  "powder_free_half_width_um", "denuded_width_um"]
#: Per section (metrics.surface_sections), after the case's swept parameters.
SURFACE_COLUMNS = ["track", "offset_um", "y_um", "evaluation_length_um", "solidified_fraction", "d_m_um", "ra_um",
                   "ripple_spacing_um", "ripple_amplitude_um", "continuity", "d_m_drift_um", "steady"]
#: One row per case: the swept parameters, then these.
SUMMARY_COLUMNS = ["regime", "speed_m_per_s", "width_um", "depth_um", "length_um", "width_depth_ratio", "pool_steady", "height_change_um",
                   "ra_um", "ripple_spacing_um", "ripple_amplitude_um", "chevron_angle_deg", "continuity", "track_width_um",
                   "step_height_um", "seam_continuity", "seam_depth_um", "surface_steady", "pore_count", "porosity", "particles_melted", "particles_sticking",
                   "domain_bound", "energy_balance_error", "cell_um", "wall_s"]


def layer_of(f: Path) -> int:
    """The layer of a metrics file results/<study>/<case>/layerNN/metrics.json (0 for another path)."""
    name = f.parent.name
    return int(name[5:]) if name.startswith("layer") and name[5:].isdigit() else 0


def read_metrics(f: Path) -> dict:
    """A metrics.json file as a dict; InputError naming the file when it is missing or not a JSON object."""
    try:
        m = json.loads(f.read_text())
    except FileNotFoundError:
        raise InputError(f"{f}: no such metrics file") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"{f}: not a metrics JSON file ({exc.__class__.__name__}: {exc})") from None
    if not isinstance(m, dict):
        raise InputError(f"{f}: not a metrics JSON file (a {type(m).__name__}, not an object)")
    return m


def melt_pool_table(study_file: str | Path, metrics_files: list[str | Path]) -> pd.DataFrame:
    """Rows of metrics.json files (results/<study>/<case>/layer00/metrics.json), with the sweep axes."""
    study = load_study(study_file)
    rows = []
    for f in metrics_files:
        f = Path(f)
        case_id = f.parents[1].name
        m = read_metrics(f)
        row = {"case": case_id, **{k: m.get(k) for k in MELT_POOL_COLUMNS if k != "case"}, "layer": layer_of(f)}
        for axis, value in study.case(case_id).overrides.items():
            col = axis.split(".")[-1]
            if col not in row:
                row[col] = value
        for k in ("width_spread", "depth_spread", "length_spread", "width_drift", "depth_drift", "length_drift",
                  "cell_um", "hatch_um", "tracks", "ejected_volume_um3", "vaporized_volume_um3", *PORE_PARTICLE_COLUMNS):
            row[k] = m.get(k)
        rows.append(row)
    df = pd.DataFrame(rows)
    extra = [c for c in df.columns if c not in MELT_POOL_COLUMNS]
    return df[MELT_POOL_COLUMNS + extra].sort_values(["distribution", "power_W", "case", "layer"]).reset_index(drop=True)


def _case_rows(study_file: str | Path, metrics_files: list[str | Path]):
    """(case id, its swept parameters as columns and its layer, its metrics) for each metrics.json file."""
    study = load_study(study_file)
    for f in metrics_files:
        f = Path(f)
        case_id = f.parents[1].name
        params = {axis.split(".")[-1]: v for axis, v in study.case(case_id).overrides.items()}
        yield case_id, {**params, "layer": layer_of(f)}, read_metrics(f)


def _need_sections(f, m: dict) -> list[dict]:
    if "sections" not in m:
        raise InputError(f"{f}: no surface sections (a metrics file of an older slmflow: rerun `slmflow metrics`)")
    return m["sections"]


def surface_table(study_file: str | Path, metrics_files: list[str | Path]) -> pd.DataFrame:
    """One row per case × section (metrics.surface_sections): the case's swept parameters (power,
    distribution, hatch and any other axis) with the measures of that section."""
    rows = []
    for (case_id, params, m), f in zip(_case_rows(study_file, metrics_files), metrics_files):
        for sec in _need_sections(f, m):
            rows.append({"case": case_id, **params, "power_W": m.get("power_W"), "distribution": m.get("distribution"),
                         "hatch_um": m.get("hatch_um"), **{k: sec.get(k) for k in SURFACE_COLUMNS}})
    df = pd.DataFrame(rows)
    return (df.loc[:, ~df.columns.duplicated()].sort_values(["distribution", "power_W", "case", "layer", "track", "offset_um"])
            .reset_index(drop=True))


def summary_table(study_file: str | Path, metrics_files: list[str | Path]) -> pd.DataFrame:
    """One row per case: its swept parameters, the pool, the centre section's surface, the flags."""
    rows = []
    for case_id, params, m in _case_rows(study_file, metrics_files):
        rows.append({"case": case_id, **params, "power_W": m.get("power_W"), "distribution": m.get("distribution"),
                     "hatch_um": m.get("hatch_um"), **{k: m.get(k) for k in SUMMARY_COLUMNS}})
    df = pd.DataFrame(rows)
    return df.loc[:, ~df.columns.duplicated()].sort_values(["distribution", "power_W", "case", "layer"]).reset_index(drop=True)


def write_table(df: pd.DataFrame, out: str | Path) -> None:
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(out.suffix + ".tmp")
    df.to_csv(tmp, index=False, float_format="%.6g")
    tmp.replace(out)


POWDER_COLUMNS = ["stage", "file", "particles", "layer_packing_fraction", "gas_model", "contacts", "steps",
                  "simulated_time_us", "wall_s", "particle_steps_per_s", "young_modulus_used_Pa"]


def powder_table(beds: list[str | Path]) -> pd.DataFrame:
    """One row per pack/layer checkpoint (read through the stage's own reader, so bad files exit 2)."""
    from .io.particles import read_particles
    rows = []
    for f in beds:
        p, ds = read_particles(f)
        a = ds.attrs
        wall = float(a["wall_time_s"])
        f = Path(f)
        name = "/".join(f.parts[-3:]) if f.name == "bed.nc" else f.name     # a cycle's bed: <case>/layerNN/bed.nc
        rows.append({"stage": a["stage"], "file": name, "particles": p.n,
                     "layer_packing_fraction": float(a["layer_packing_fraction"]), "gas_model": a["gas_model"],
                     "contacts": int(a["contacts"]), "steps": int(a["steps"]),
                     "simulated_time_us": float(a["simulated_time_s"]) * 1e6, "wall_s": wall,
                     "particle_steps_per_s": float(a.get("particle_steps", 0)) / wall if wall > 0 else float("nan"),
                     "young_modulus_used_Pa": float(a["young_modulus_used_Pa"])})
    return pd.DataFrame(rows, columns=POWDER_COLUMNS)


#: The measures a ladder compares (summary columns) and what identifies a rung.
LADDER_MEASURES = ["width_um", "depth_um", "length_um", "height_change_um", "ra_um"]
#: Their titles in the figure.
LADDER_TITLES = {"width_um": "pool width", "depth_um": "pool depth", "length_um": "pool length",
                 "height_change_um": "d_m, centre section", "ra_um": "Ra, centre section"}


def ladder_table(study_file: str | Path, summary_csv: str | Path) -> pd.DataFrame:
    """Speed against error (StudySpec.ladder): one row per rung of each ladder case (layer 0), its wall time and
    the LADDER_MEASURES, each also relative to the reference rung's (the ladder's last value)."""
    study = load_study(study_file)
    if study.ladder_key is None:
        raise InputError(f"{study_file}: no ladder: (a study names one as ladder: {{domain.cell_um: [20, 10, 5]}})")
    try:
        df = pd.read_csv(summary_csv)
    except (OSError, ValueError) as exc:          # pandas' parser and empty-data errors, bad UTF-8
        raise InputError(f"{summary_csv}: not a summary table ({exc.__class__.__name__})") from None
    missing = [c for c in ["case", "layer", "wall_s", *LADDER_MEASURES] if c not in df.columns]
    if missing:
        raise InputError(f"{summary_csv}: not a summary table (no column {', '.join(missing)}): slmflow table --kind summary")
    df = df[df["layer"] == 0].set_index("case")
    ref_value = canonical(study.ladder_values[-1])
    cells = {c.id: math.prod(c.scene.domain.shape) for c in study.cases}
    rows = []
    for case_id, (group, value) in study.rungs.items():
        if case_id not in df.index:
            raise InputError(f"{summary_csv}: no row of ladder case {case_id}")
        r = df.loc[case_id]
        label = ", ".join(f"{k}={v}" for k, v in study.case(group).overrides.items()) or "base"
        rows.append({"group": group, "label": label, "case": case_id, "ladder_key": study.ladder_key, "ladder_value": value,
                     "reference": canonical(value) == ref_value, "cells": cells[case_id], "wall_s": r["wall_s"],
                     **{m: r[m] for m in LADDER_MEASURES}})
    out = pd.DataFrame(rows)
    for m in LADDER_MEASURES:
        ref = out[out["reference"]].set_index("group")[m]
        out[f"{m}_rel_error"] = out[m] / out["group"].map(ref) - 1.0
    return out.sort_values(["group", "wall_s"]).reset_index(drop=True)
