"""The ``slmflow`` command. Exit codes: 0 ok, 2 bad input (one line names key, value, what is allowed),
3 numerical blow-up (the last good restart point is kept), 130 interrupted (restart point kept), 141 the
reader of stdout went away."""

from __future__ import annotations

import argparse
import json
import logging
import os
import sys
from pathlib import Path

import yaml

from . import __version__
from .errors import InputError, NumericalError

#: Exit status when stdout's reader closed the pipe: 128 + SIGPIPE, as the shell reports such a tool.
EXIT_BROKEN_PIPE = 141

EPILOG = """\
exit codes: 0 success; 2 bad input (config, material, study or checkpoint file), reported in one line;
3 numerical blow-up (the message names step and field; the last good restart point <out>.restart.nc
stays); 130 interrupted (melt: run the same command again to resume from <out>.restart.nc; the other
stages start over); 141 the reader of
the output went away (as `slmflow cases study | head`), the exit status of a tool killed by SIGPIPE.

examples:
  slmflow validate config/studies/demo.yaml
  slmflow cases config/studies/demo.yaml
  slmflow scene config/studies/demo.yaml --case c1234567890 --out scene.yaml
  slmflow melt scene.yaml --out melt.nc
  slmflow melt powder_scene.yaml --powder results/demo/powder/pack.nc --out melt.nc
  slmflow scene study.yaml --case c1234567890 --layer 1 --out scene1.yaml
  slmflow melt scene1.yaml --powder layer01/bed.nc --part layer00/cleanup.nc --out layer01/melt.nc
  slmflow metrics melt.nc --out metrics.json
"""


def _cmd_melt(a):
    from .config import load_scene
    from .stages.melt import run_melt
    scene = load_scene(a.config)
    run_melt(scene, a.out, a.start, powder=a.powder, part=a.part, progress=None if not a.no_progress else False)


def _cmd_cleanup(a):
    from .stages.cleanup import run_cleanup
    run_cleanup(a.melt, a.out)


def _cmd_replace(a):
    from .stages.replace import run_replace
    run_replace(a.cleanup, a.out)


def _cmd_metrics(a):
    from .metrics import write_metrics
    m = write_metrics(a.melt, a.out, a.surface)
    print(json.dumps({k: m[k] for k in ("width_um", "depth_um", "length_um", "peak_T_K", "energy_balance_error")}))


#: Keys only a melt scene has: a file with none of them is read as a powder scene (stages pack and layer).
SCENE_ONLY_KEYS = ("laser", "scan", "numerics")


def _load_any(path):
    """A study, a melt scene or a powder scene, by what the file holds."""
    from .config import read_yaml, validate_powder_scene, validate_scene
    from .study import load_study
    raw = read_yaml(path)
    if isinstance(raw, dict) and "base" in raw:
        return load_study(path)
    if isinstance(raw, dict) and not any(k in raw for k in SCENE_ONLY_KEYS):
        return validate_powder_scene(raw, str(path))
    return validate_scene(raw, str(path))


def _cmd_validate(a):
    from .materials import load_material
    from .study import Study
    from .config import PowderScene
    from .cycle import layer_scene
    from .resources import check_melt
    obj = _load_any(a.file)
    if isinstance(obj, Study):                  # load_study has loaded its materials
        for c in obj.cases:                     # every melt of every layer must fit
            for n in range(obj.layers_of(c)):
                check_melt(layer_scene(c.scene, n), f"{a.file} [{c.id}, layer {n}]")
        print(f"{a.file}: study {obj.name!r}, {len(obj.cases)} valid cases")
    elif isinstance(obj, PowderScene):          # what pack and layer read
        load_material(obj.material)
        print(f"{a.file}: valid powder scene, DEM box {' × '.join(f'{L:g}' for L in obj.domain.size_um)} µm")
    else:
        load_material(obj.material)             # an unknown material stops every stage: bad input here too
        check_melt(obj, str(a.file))
        print(f"{a.file}: valid scene, grid (z, y, x) = {obj.domain.shape}")


def _cmd_cases(a):
    from .study import load_study
    st = load_study(a.study)
    for c in st.cases:
        print(c.id, json.dumps(c.overrides, sort_keys=True))


def _cmd_scene(a):
    from .cycle import layer_scene
    from .study import load_study
    study = load_study(a.study)
    case = study.case(a.case)
    if a.layer >= max(1, study.layers_of(case)):
        raise InputError(f"--layer {a.layer}: case {case.id} of {a.study} melts layers 0..{study.layers_of(case) - 1}")
    scene = layer_scene(case.scene, a.layer, f"{a.study} [{case.id}]")
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    body = yaml.safe_dump(scene.model_dump(mode="json"), sort_keys=False)
    head = f"# case {case.id} of {a.study}, layer {a.layer}: {json.dumps(case.overrides, sort_keys=True)}\n"
    tmp = out.with_suffix(out.suffix + ".tmp")
    tmp.write_text(head + body)
    tmp.replace(out)


def _cmd_table(a):
    from .aggregate import ladder_table, melt_pool_table, summary_table, surface_table, write_table
    if a.kind == "ladder":
        if len(a.metrics) != 1:
            raise InputError(f"--kind ladder: give the study's summary table (one file), not {len(a.metrics)} files")
        write_table(ladder_table(a.study, a.metrics[0]), a.out)
        return
    make = {"melt-pool": melt_pool_table, "surface": surface_table, "summary": summary_table}[a.kind]
    write_table(make(a.study, a.metrics), a.out)


def _cmd_plot(a):
    from . import plots
    if a.kind == "surfaces":
        plots.surfaces_side_by_side(a.input, a.out)
        return
    if len(a.input) != 1:
        raise InputError(f"plot {a.kind}: give one input file, not {len(a.input)} (only 'surfaces' takes several)")
    {"sections": plots.melt_sections, "bed": plots.powder_bed, "study": plots.melt_pool_vs_power,
     "surface": plots.surface_map, "surface-study": plots.surface_vs_power,
     "process-map": plots.process_map, "ladder": plots.ladder}[a.kind](a.input[0], a.out)


def _cmd_warmup(a):
    from .stages.warmup import warm_kernels
    warm_kernels(a.out)


def _cmd_pack(a):
    from .stages.powder import run_pack
    from .study import load_powder_any
    run_pack(load_powder_any(a.config), a.out, progress=False if a.no_progress else None)


def _cmd_layer(a):
    from .stages.powder import run_layer
    from .study import load_powder_any
    run_layer(load_powder_any(a.config), a.input, a.out, progress=False if a.no_progress else None)


def _cmd_powder_table(a):
    from .aggregate import powder_table, write_table
    write_table(powder_table(a.beds), a.out)


def _cmd_schema(a):
    from .config import scene_json_schema
    text = json.dumps(scene_json_schema(), indent=2, sort_keys=True) + "\n"
    if a.out:
        Path(a.out).write_text(text)
    else:
        sys.stdout.write(text)


def _output_args(s: argparse.ArgumentParser) -> None:
    """--out and --no-progress, shared by the stage commands."""
    s.add_argument("--out", required=True, help="output netCDF checkpoint")
    s.add_argument("--no-progress", action="store_true", help="plain log lines even on a terminal")
    s.add_argument("--log", help="also append the log lines to this file (it keeps a killed run's lines and its "
                   "resume's; the pipeline keeps melt.log beside melt.nc)")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="slmflow", formatter_class=argparse.RawDescriptionHelpFormatter, epilog=EPILOG,
        description="Powder-scale simulation of laser powder-bed fusion (Yu & Zhao 2021): stages of the "
                    "pipeline and the tools to run parameter studies. Configs are YAML; see config/README.md.")
    p.add_argument("--version", action="version", version=f"slmflow {__version__}")
    p.add_argument("-v", "--verbose", action="store_true", help="debug logging")
    sub = p.add_subparsers(dest="cmd", required=True, metavar="COMMAND")

    s = sub.add_parser("melt", help="run the melt stage of a scene", description=
                       "Run the melting model of a scene: the thermal model, with physics.flow also the melt-pool flow "
                       "(surface tension, Marangoni, recoil, Darcy) on a bare plate, with physics.powder the powder bed "
                       "given by --powder heated through and melted into the melt. Writes snapshots every "
                       "numerics.checkpoint_every_us (appended to OUT's .snapshots.nc while it runs), the final state and a "
                       "diagnostics time series to OUT; resumes from OUT's .restart.nc when one with the same config "
                       "exists.")
    s.add_argument("config", help="scene YAML (see config/README.md)")
    s.add_argument("--in", dest="start", help="start from the state_T field of this checkpoint")
    s.add_argument("--powder", help="pack or layer checkpoint whose particles are the powder (needs physics.powder: true; "
                   "its substrate top is aligned with the scene's, particles not wholly inside the grid are carried "
                   "through unchanged)")
    s.add_argument("--part", help="cleanup checkpoint of the layer below (the build cycle: a scene with cycle.layer ≥ 1): "
                   "its part is the metal the melt starts on, at the ambient or its own temperature "
                   "(cycle.part_temperature); the bed's fixed particles, the part's stand-ins, are left out")
    _output_args(s)
    s.set_defaults(func=_cmd_melt)

    s = sub.add_parser("warmup", help="compile the melt stage's kernels once (a small flow track), so that the jobs "
                       "after it load them from Numba's cache", description="Melt a small bare-plate track with the flow "
                       "just past the start of melting and write a stamp file to OUT. The pipeline runs it before a "
                       "study's flow jobs: on a fresh machine they would each compile the same kernels side by side.")
    s.add_argument("--out", required=True, help="the stamp file to write")
    s.set_defaults(func=_cmd_warmup)

    s = sub.add_parser("pack", help="stage pack: settle a powder layer on the substrate (DEM)", description=
                       "Rain powder (config psd) onto the substrate of the DEM box, let it settle to static "
                       "equilibrium (config settle), strike it off at pack.layer_um and settle again. Writes the "
                       "particles, contacts and the packing-fraction profile to OUT (netCDF, 'particle' dimension). "
                       "While it runs, OUT's restart point (<stem>.restart.nc, every settle.restart_every_min) lets "
                       "the same command resume a killed run; it ends with the same OUT as an uninterrupted run.")
    s.add_argument("config", help="powder scene YAML, or a study file with a 'powder:' section (see config/README.md)")
    _output_args(s)
    s.set_defaults(func=_cmd_pack)

    s = sub.add_parser("layer", help="stage layer: a roller spreads a new powder layer (DEM)", description=
                       "Put a heap of standby powder at x = 0, let it settle, drive the roller (config roller) "
                       "across the box with its lowest point roller.layer_um above the layer below (the input "
                       "checkpoint: free powder and fixed particles of a replaced track), remove what is pushed "
                       "past x = Lx, settle, and write the bed to OUT. A killed run resumes from its restart point, as pack's.")
    s.add_argument("config", help="powder scene YAML, or a study file with a 'powder:' section")
    s.add_argument("--in", dest="input", required=True, help="checkpoint of the layer below (pack, layer or replace stage)")
    _output_args(s)
    s.set_defaults(func=_cmd_layer)

    s = sub.add_parser("cleanup", help="stage cleanup: remove suspended melt (spatter) not attached to the part",
                       description="Read the final state of a melt checkpoint, remove the metal not connected to the "
                       "substrate (6-connected components of alpha1 > 0: spatter, droplets, balls on nothing) at its own "
                       "temperature, and write the cleaned state with the removed count, volume, mass and enthalpy and "
                       "the run's metal budget (substrate + powder = part + powder left + removed + left the melt).")
    s.add_argument("melt", help="melt-stage netCDF checkpoint (complete)")
    s.add_argument("--out", required=True, help="cleanup checkpoint to write (netCDF)")
    s.set_defaults(func=_cmd_cleanup)

    s = sub.add_parser("replace", help="stage replace: the solidified part's exposed surface as fixed grid-size particles",
                       description="Read a cleanup checkpoint and write a particle checkpoint for the next layer stage: a "
                       "fixed sphere of diameter cell_um at every part cell above the plate with an open-gas face "
                       "neighbour (the surface powder can touch), and the powder that did not melt, in the bed's frame.")
    s.add_argument("cleanup", help="cleanup-stage netCDF checkpoint")
    s.add_argument("--out", required=True, help="particle checkpoint to write (netCDF, stage replace)")
    s.set_defaults(func=_cmd_replace)

    s = sub.add_parser("metrics", help="quasi-steady melt-pool size, energy balance and the solidified surface's "
                       "measures (d_m, Ra, ripples) of a melt checkpoint")
    s.add_argument("melt", help="melt-stage netCDF checkpoint")
    s.add_argument("--out", required=True, help="output JSON")
    s.add_argument("--surface", help="also write the solidified surface h(x, y) to this netCDF file")
    s.set_defaults(func=_cmd_metrics)

    s = sub.add_parser("validate", help="check a scene or study file and exit (0 valid, 2 invalid)")
    s.add_argument("file")
    s.set_defaults(func=_cmd_validate)

    s = sub.add_parser("cases", help="list the case ids of a study and their parameters")
    s.add_argument("study")
    s.set_defaults(func=_cmd_cases)

    s = sub.add_parser("scene", help="write the full scene YAML of one case of a study (and of one of its layers)")
    s.add_argument("study")
    s.add_argument("--case", required=True)
    s.add_argument("--layer", type=int, default=0, help="the layer of the build cycle, from 0 (the study's layers: the "
                   "domain grows by powder.roller.layer_um a layer, the scan turns by scan.layer_rotation_deg)")
    s.add_argument("--out", required=True)
    s.set_defaults(func=_cmd_scene)

    s = sub.add_parser("table", help="aggregate metrics JSON files of a study into a CSV table: melt-pool (one row a "
                       "case), surface (one row a case and section), summary (one row a case); ladder (one row a rung "
                       "of the study's ladder: speed against error) from the summary table")
    s.add_argument("study")
    s.add_argument("--kind", choices=["melt-pool", "surface", "summary", "ladder"], default="melt-pool", help="which table")
    s.add_argument("metrics", nargs="+", help="the metrics JSON files (--kind ladder: the summary table)")
    s.add_argument("--out", required=True)
    s.set_defaults(func=_cmd_table)

    s = sub.add_parser("powder-table", help="one CSV row per pack/layer checkpoint: particles, packing, gas model, cost")
    s.add_argument("beds", nargs="+", help="pack/layer netCDF checkpoints")
    s.add_argument("--out", required=True)
    s.set_defaults(func=_cmd_powder_table)

    s = sub.add_parser("plot", help="figures: 'sections' of a melt checkpoint, 'surface' of a surface.nc, 'surfaces' "
                       "of several surface.nc side by side (by hatch), 'study' from a melt-pool table, 'surface-study' "
                       "from a surface table, 'process-map' from a summary table, 'ladder' from a ladder table, 'bed' of "
                       "a pack/layer checkpoint")
    s.add_argument("kind", choices=["sections", "surface", "surfaces", "study", "surface-study", "process-map", "ladder",
                                    "bed"])
    s.add_argument("input", nargs="+", help="the input file ('surfaces': one or more)")
    s.add_argument("--out", required=True)
    s.set_defaults(func=_cmd_plot)

    s = sub.add_parser("schema", help="print the JSON schema of a scene")
    s.add_argument("--out")
    s.set_defaults(func=_cmd_schema)
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    fmt = "%(asctime)s %(name)s: %(message)s"
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.INFO, stream=sys.stderr, format=fmt,
                        datefmt="%H:%M:%S")
    out = getattr(args, "out", None)
    try:
        if getattr(args, "log", None):
            try:
                Path(args.log).parent.mkdir(parents=True, exist_ok=True)
                fh = logging.FileHandler(args.log, mode="a", encoding="utf-8")
            except OSError as exc:
                raise InputError(f"--log {args.log}: cannot append to it ({exc.strerror})") from None
            fh.setFormatter(logging.Formatter(fmt, datefmt="%Y-%m-%d %H:%M:%S"))     # a log across days: dated
            logging.getLogger().addHandler(fh)
        if out is not None and Path(out).is_dir():      # before any work: a stage writes its file at the end
            raise InputError(f"--out {out}: is a directory; give the file to write")
        args.func(args)
    except InputError as exc:
        print(f"slmflow: error: {exc}", file=sys.stderr)
        return 2
    except NumericalError as exc:
        print(f"slmflow: numerical failure: {exc}; earlier checkpoints (and a melt run's restart point) are kept", file=sys.stderr)
        return 3
    except KeyboardInterrupt:
        from .io.dem_restart import restart_path
        if args.cmd == "melt" or (out is not None and restart_path(out).exists()):
            print("slmflow: interrupted; run the same command again to resume from the restart point", file=sys.stderr)
        else:                                   # interrupted before its first restart point: say so
            print(f"slmflow: interrupted before {args.cmd}'s first restart point (settle.restart_every_min): the "
                  f"same command starts over", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # the reader of stdout went away (`slmflow cases study | head`): not an error of ours; stdout is
        # pointed at devnull so that Python's flush at exit does not raise again
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_BROKEN_PIPE
    return 0


if __name__ == "__main__":
    sys.exit(main())
