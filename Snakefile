# slmflow pipeline. Physics lives in src/slmflow; this file only wires the rules.
from snakemake.utils import min_version

min_version("8.0")


configfile: "config/config.yaml"


include: "workflow/rules/common.smk"
include: "workflow/rules/melt.smk"
include: "workflow/rules/powder.smk"
include: "workflow/rules/cycle.smk"
include: "workflow/rules/aggregate.smk"


rule all:
    input:
        STUDY_OUTPUTS,
    default_target: True
