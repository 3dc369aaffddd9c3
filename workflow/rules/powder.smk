# Powder stages of a study with a `powder:` section: pack, then layer01..layerNN, each with a figure,
# and one table of all beds.


rule pack:
    input:
        STUDY_FILE,
    output:
        f"{RESULTS}/powder/pack.nc",
    log:
        f"{RESULTS}/logs/powder/pack.log",
    benchmark:
        f"{RESULTS}/benchmarks/powder/pack.tsv"
    threads: 1
    conda:
        "../envs/slmflow.yaml"
    shell:
        "NUMBA_NUM_THREADS={threads} slmflow pack {input} --out {output} --no-progress > {log} 2>&1"


rule layer:
    input:
        study=STUDY_FILE,
        below=layer_below,
    output:
        f"{RESULTS}/powder/layer{{n}}.nc",
    log:
        f"{RESULTS}/logs/powder/layer{{n}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/powder/layer{{n}}.tsv"
    wildcard_constraints:
        n=r"\d\d",
    threads: 1
    conda:
        "../envs/slmflow.yaml"
    shell:
        "NUMBA_NUM_THREADS={threads} slmflow layer {input.study} --in {input.below} --out {output} --no-progress > {log} 2>&1"


rule bed_figure:
    input:
        f"{RESULTS}/powder/{{bed}}.nc",
    output:
        report(f"{RESULTS}/powder/figures/{{bed}}.png", caption="../report/powder_bed.rst", category="Powder"),
    log:
        f"{RESULTS}/logs/powder/{{bed}}_figure.log",
    benchmark:
        f"{RESULTS}/benchmarks/powder/{{bed}}_figure.tsv"
    wildcard_constraints:
        bed=r"pack|layer\d\d",
    conda:
        "../envs/slmflow.yaml"
    shell:
        "slmflow plot bed {input} --out {output} > {log} 2>&1"


rule powder_table:
    input:
        POWDER_BEDS,
    output:
        report(f"{RESULTS}/tables/powder.csv", caption="../report/powder_table.rst", category="Tables"),
    log:
        f"{RESULTS}/logs/powder_table.log",
    benchmark:
        f"{RESULTS}/benchmarks/powder_table.tsv"
    conda:
        "../envs/slmflow.yaml"
    shell:
        "slmflow powder-table {input} --out {output} > {log} 2>&1"
