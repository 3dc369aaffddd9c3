# Study-level tables and figures.


rule melt_pool_table:
    input:
        study=STUDY_FILE,
        metrics=expand(f"{RESULTS}/{{case}}/layer00/metrics.json", case=CASES),
    output:
        report(f"{RESULTS}/tables/melt_pool.csv", caption="../report/melt_pool_table.rst", category="Tables"),
    log:
        f"{RESULTS}/logs/melt_pool_table.log",
    benchmark:
        f"{RESULTS}/benchmarks/melt_pool_table.tsv"
    conda:
        "../envs/slmflow.yaml"
    shell:
        "slmflow table {input.study} {input.metrics} --out {output} > {log} 2>&1"


rule melt_pool_figure:
    input:
        f"{RESULTS}/tables/melt_pool.csv",
    output:
        report(
            f"{RESULTS}/figures/melt_pool_vs_power.png",
            caption="../report/melt_pool_vs_power.rst",
            category="Study",
        ),
    log:
        f"{RESULTS}/logs/melt_pool_figure.log",
    benchmark:
        f"{RESULTS}/benchmarks/melt_pool_figure.tsv"
    conda:
        "../envs/slmflow.yaml"
    shell:
        "slmflow plot study {input} --out {output} > {log} 2>&1"
