"""Study tables: one row per case, unit suffixes in the column names."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from .study import load_study

MELT_POOL_COLUMNS = ["case", "power_W", "distribution", "flow", "width_um", "depth_um", "length_um", "peak_T_K",
                     "energy_balance_error", "wall_s", "cells", "steps"]


def melt_pool_table(study_file: str | Path, metrics_files: list[str | Path]) -> pd.DataFrame:
    """Rows of metrics.json files (results/<study>/<case>/layer00/metrics.json), with the sweep axes."""
    study = load_study(study_file)
    rows = []
    for f in metrics_files:
        f = Path(f)
        case_id = f.parents[1].name
        m = json.loads(f.read_text())
        row = {"case": case_id, **{k: m.get(k) for k in MELT_POOL_COLUMNS if k != "case"}}
        for axis, value in study.case(case_id).overrides.items():
            col = axis.split(".")[-1]
            if col not in row:
                row[col] = value
        for k in ("width_spread", "depth_spread", "length_spread", "cell_um", "hatch_um", "tracks"):
            row[k] = m.get(k)
        rows.append(row)
    df = pd.DataFrame(rows)
    extra = [c for c in df.columns if c not in MELT_POOL_COLUMNS]
    return df[MELT_POOL_COLUMNS + extra].sort_values(["distribution", "power_W", "case"]).reset_index(drop=True)


def write_table(df: pd.DataFrame, out: str | Path) -> None:
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(out.suffix + ".tmp")
    df.to_csv(tmp, index=False, float_format="%.6g")
    tmp.replace(out)
