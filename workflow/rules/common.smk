# Builds the sweep from the study file: one chain of jobs per case, case ids from slmflow.study.
import sys
from pathlib import Path

from slmflow.errors import InputError
from slmflow.resources import melt_memory_mb, melt_runtime_minutes
from slmflow.study import load_study

STUDY_FILE = config["study"]
try:
    STUDY = load_study(STUDY_FILE)        # checks its materials too: a bad one stops here, not in a job
except InputError as exc:                 # bad input: one line and exit status 2, as the slmflow command
    print(f"slmflow: error: {exc}", file=sys.stderr)
    sys.exit(2)
RESULTS = f"results/{STUDY.name}"
CASES = [c.id for c in STUDY.cases]

STUDY_OUTPUTS = (
    [
        f"{RESULTS}/tables/melt_pool.csv",
        f"{RESULTS}/tables/surface.csv",
        f"{RESULTS}/tables/summary.csv",
        f"{RESULTS}/figures/melt_pool_vs_power.png",
        f"{RESULTS}/figures/surface_vs_power.png",
    ]
    + expand(f"{RESULTS}/{{case}}/figures/sections.png", case=CASES)
    + expand(f"{RESULTS}/{{case}}/figures/surface.png", case=CASES)
    + [f"{RESULTS}/{c.id}/layer{n:02d}/{out}" for c in STUDY.cases for n in range(STUDY.layers_of(c))
       for out in ("replace.nc", "metrics.json")]
)
# every melted layer of every case: the metrics files the tables read
LAYER_METRICS = [f"{RESULTS}/{c.id}/layer{n:02d}/metrics.json" for c in STUDY.cases for n in range(STUDY.layers_of(c))]

# speed against error, when the study names a ladder
if STUDY.ladder_key is not None:
    STUDY_OUTPUTS += [f"{RESULTS}/tables/ladder.csv", f"{RESULTS}/figures/ladder.png"]

# a process map, when the study sweeps power and speed
if {"laser.power_W", "laser.speed_m_per_s"} <= set(STUDY.axes):
    STUDY_OUTPUTS.append(f"{RESULTS}/figures/process_map.png")

# the cases' surfaces side by side (the paper's Fig. 10), when several cases scan several tracks
MULTI_TRACK_CASES = [c.id for c in STUDY.cases if c.scene.scan.tracks > 1]
if len(MULTI_TRACK_CASES) > 1:
    STUDY_OUTPUTS.append(f"{RESULTS}/figures/surfaces.png")

# powder stages, when the study has a `powder:` section
BED_NAMES = (
    ["pack"] + [f"layer{n:02d}" for n in range(1, STUDY.powder_layers + 1)] if STUDY.powder is not None else []
)
POWDER_BEDS = [f"{RESULTS}/powder/{b}.nc" for b in BED_NAMES] + [
    f"{RESULTS}/{c.id}/layer{n:02d}/bed.nc" for c in STUDY.cases for n in range(1, STUDY.layers_of(c))
]  # the study's own beds, then the ones the build cycle spread over each case's part
if BED_NAMES:
    STUDY_OUTPUTS += [f"{RESULTS}/tables/powder.csv"] + [f"{RESULTS}/powder/figures/{b}.png" for b in BED_NAMES]


def layer_below(wildcards):
    """Input of layer NN: the pack for layer 01, else layer NN−1."""
    n = int(wildcards.n)
    return f"{RESULTS}/powder/pack.nc" if n == 1 else f"{RESULTS}/powder/layer{n - 1:02d}.nc"


def melt_scene(wildcards):
    """The scene of a case's layer: the case's own for layer00, the layer's (grown domain, turned scan) after."""
    n = int(wildcards.layer[5:])
    return f"{RESULTS}/{wildcards.case}/scene.yaml" if n == 0 else f"{RESULTS}/{wildcards.case}/{wildcards.layer}/scene.yaml"


def melt_bed(wildcards):
    """The powder bed a melt case melts (physics.powder): the study's pack for layer00, else the bed the case's
    own layer stage spread over its part (the build cycle)."""
    if not STUDY.case(wildcards.case).scene.physics.powder:
        return []
    n = int(wildcards.layer[5:])
    return f"{RESULTS}/powder/pack.nc" if n == 0 else f"{RESULTS}/{wildcards.case}/{wildcards.layer}/bed.nc"


# Numba's kernels, compiled once before the flow jobs (rule warm_kernels)
KERNELS_WARM = f"{RESULTS}/logs/kernels.warm"


def melt_kernels(wildcards):
    """A melt with the flow waits for the kernels' warm-up: two flow jobs started side by side on a fresh
    machine each compiled the same kernels (~2 min) before either could load them from Numba's cache."""
    return [KERNELS_WARM] if STUDY.case(wildcards.case).scene.physics.flow else []


def melt_resources(wildcards):
    """The scene of a case's layer, for the melt's resource request (slmflow.resources' estimates)."""
    from slmflow.cycle import layer_scene
    return layer_scene(STUDY.case(wildcards.case).scene, int(wildcards.layer[5:]))


def melt_part(wildcards):
    """The part a later layer melts on: the cleaned state of the layer below (none for layer00)."""
    n = int(wildcards.layer[5:])
    return [] if n == 0 else f"{RESULTS}/{wildcards.case}/layer{n - 1:02d}/cleanup.nc"


def replaced_below(wildcards):
    """Input of a case's layer stage NN: the part and powder of layer NN−1 as particles (its replace stage)."""
    return f"{RESULTS}/{wildcards.case}/layer{int(wildcards.n) - 1:02d}/replace.nc"


wildcard_constraints:
    case=r"c[0-9a-f]{10}",
    layer=r"layer\d\d",
