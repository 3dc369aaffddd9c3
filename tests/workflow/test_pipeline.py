"""The Snakemake pipeline: dry run and lint of the default study, and a tiny study end to end (table,
figures, HTML report)."""

import os
import subprocess

import pandas as pd
import pytest

from slmflow.aggregate import MELT_POOL_COLUMNS

from ..conftest import BIN, DATA, ROOT


def snakemake(*args, cwd=ROOT):
    env = dict(os.environ, PATH=f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}")
    return subprocess.run([str(BIN / "snakemake"), "-s", str(ROOT / "Snakefile"), *map(str, args)],
                          capture_output=True, text=True, cwd=cwd, env=env)


def test_dry_run_of_every_shipped_study(tmp_path):
    studies = sorted((ROOT / "config" / "studies").glob("*.yaml"))
    assert len(studies) >= 5
    for study in studies:
        r = snakemake("-n", "-p", "--cores", "1", "--directory", tmp_path, "--configfile", ROOT / "config" / "config.yaml",
                      "--config", f"study={study}")
        assert r.returncode == 0, study.name + ": " + r.stderr + r.stdout
        assert "melt" in r.stdout
        if study.stem == "demo":   # the demo's powder section adds pack → layer01, their figures and the table
            for rule in ("pack", "layer", "bed_figure", "powder_table"):
                assert f"rule {rule}:" in r.stdout or f"\n{rule} " in r.stdout, rule
            assert "--powder results/demo/powder/pack.nc" in r.stdout, "the powder case melts the packed bed"


def test_bad_study_stops_the_pipeline_with_one_line(tmp_path):
    """A study the slmflow command would reject (here: an unknown material in the powder section only) stops
    Snakemake before any job, with the command's one line and exit status 2 (a key error printed
    Snakemake's traceback and status 1; a bad material was found only when its job ran)."""
    text = (ROOT / "config" / "studies" / "demo.yaml").read_text()
    head, powder = text.split("\npowder:", 1)
    study = tmp_path / "bad.yaml"
    study.write_text(head + "\npowder:\n  material: Unobtanium" + powder)
    r = snakemake("-n", "--cores", "1", "--directory", tmp_path, "--configfile", ROOT / "config" / "config.yaml",
                  "--config", f"study={study}")
    assert r.returncode == 2, r.stdout + r.stderr
    assert "slmflow: error: material = 'Unobtanium'" in r.stderr and "Traceback" not in r.stderr


def test_lint_clean():
    r = snakemake("--lint")
    assert r.returncode == 0, r.stdout + r.stderr
    assert "Lints for" not in r.stdout + r.stderr


@pytest.mark.slow
def test_tiny_study_end_to_end(tmp_path):
    r = snakemake("--cores", "2", "--directory", tmp_path, "--configfile", ROOT / "config" / "config.yaml",
                  "--config", f"study={DATA / 'tiny_study.yaml'}")
    assert r.returncode == 0, r.stderr[-3000:]
    res = tmp_path / "results" / "tiny"
    df = pd.read_csv(res / "tables" / "melt_pool.csv")
    assert list(df.columns[:len(MELT_POOL_COLUMNS)]) == MELT_POOL_COLUMNS
    assert len(df) == 2 and set(df["distribution"]) == {"gaussian", "uniform"}
    assert (df["width_um"] > 0).all() and (df["energy_balance_error"].abs() < 1e-6).all()
    assert (res / "figures" / "melt_pool_vs_power.png").stat().st_size > 1000
    assert all((res / c / "figures" / "sections.png").exists() for c in df["case"])
    surf = pd.read_csv(res / "tables" / "surface.csv")              # one row per case × section (one section here)
    assert len(surf) == 2 and {"d_m_um", "ra_um", "ripple_spacing_um", "continuity", "steady"} <= set(surf.columns)
    summary = pd.read_csv(res / "tables" / "summary.csv")
    assert len(summary) == 2 and {"pool_steady", "surface_steady", "ra_um"} <= set(summary.columns)
    assert (res / "figures" / "surface_vs_power.png").stat().st_size > 1000
    assert all((res / c / "figures" / "surface.png").exists() and (res / c / "layer00" / "surface.nc").exists()
               for c in df["case"])
    assert list((res / "benchmarks").rglob("melt.tsv")) and list((res / "logs").rglob("melt.log"))
    r = snakemake("--cores", "1", "--directory", tmp_path, "--configfile", ROOT / "config" / "config.yaml",
                  "--config", f"study={DATA / 'tiny_study.yaml'}", "--report", tmp_path / "report.html")
    assert r.returncode == 0, r.stderr[-3000:]
    assert (tmp_path / "report.html").stat().st_size > 10000
