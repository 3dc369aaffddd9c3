# Builds the sweep from the study file: one chain of jobs per case, case ids from slmflow.study.
from slmflow.study import load_study

STUDY_FILE = config["study"]
STUDY = load_study(STUDY_FILE)
RESULTS = f"results/{STUDY.name}"
CASES = [c.id for c in STUDY.cases]

STUDY_OUTPUTS = [
    f"{RESULTS}/tables/melt_pool.csv",
    f"{RESULTS}/figures/melt_pool_vs_power.png",
] + expand(f"{RESULTS}/{{case}}/figures/sections.png", case=CASES)


wildcard_constraints:
    case=r"c[0-9a-f]{10}",
    layer=r"layer\d\d",
