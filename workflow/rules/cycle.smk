# The build cycle of a study with `layers: N` (src/slmflow/cycle.py): per powder case, layer NN (NN >= 1)
# is spread by the roller over the part and powder of layer NN-1 (its replace stage), then melted on that
# part (melt.smk: melt layerNN --powder layerNN/bed.nc --part layer{NN-1}/cleanup.nc).


rule cycle_layer:
    input:
        study=STUDY_FILE,
        below=replaced_below,
    output:
        f"{RESULTS}/{{case}}/layer{{n}}/bed.nc",
    log:
        f"{RESULTS}/logs/{{case}}/layer{{n}}/bed.log",
    benchmark:
        f"{RESULTS}/benchmarks/{{case}}/layer{{n}}/bed.tsv"
    wildcard_constraints:
        n=r"0[1-9]|[1-9]\d",
    threads: 1
    conda:
        "../envs/slmflow.yaml"
    shell:
        "NUMBA_NUM_THREADS={threads} slmflow layer {input.study} --in {input.below} --out {output} --no-progress > {log} 2>&1"
