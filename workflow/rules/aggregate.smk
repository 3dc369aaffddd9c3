# Study-level tables and figures.


rule melt_pool_table:
    input:
        study=STUDY_FILE,
        metrics=LAYER_METRICS,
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


rule surface_table:
    input:
        study=STUDY_FILE,
        metrics=LAYER_METRICS,
    output:
        report(f"{RESULTS}/tables/surface.csv", caption="../report/surface_table.rst", category="Tables"),
    log:
        f"{RESULTS}/logs/surface_table.log",
    benchmark:
        f"{RESULTS}/benchmarks/surface_table.tsv"
    conda:
        "../envs/slmflow.yaml"
    shell:
        "slmflow table {input.study} {input.metrics} --kind surface --out {output} > {log} 2>&1"


rule summary_table:
    input:
        study=STUDY_FILE,
        metrics=LAYER_METRICS,
    output:
        report(f"{RESULTS}/tables/summary.csv", caption="../report/summary_table.rst", category="Tables"),
    log:
        f"{RESULTS}/logs/summary_table.log",
    benchmark:
        f"{RESULTS}/benchmarks/summary_table.tsv"
    conda:
        "../envs/slmflow.yaml"
    shell:
        "slmflow table {input.study} {input.metrics} --kind summary --out {output} > {log} 2>&1"


rule surface_study_figure:
    input:
        f"{RESULTS}/tables/surface.csv",
    output:
        report(
            f"{RESULTS}/figures/surface_vs_power.png",
            caption="../report/surface_vs_power.rst",
            category="Study",
        ),
    log:
        f"{RESULTS}/logs/surface_study_figure.log",
    benchmark:
        f"{RESULTS}/benchmarks/surface_study_figure.tsv"
    conda:
        "../envs/slmflow.yaml"
    shell:
        "slmflow plot surface-study {input} --out {output} > {log} 2>&1"


rule surfaces_figure:
    input:
        expand(f"{RESULTS}/{{case}}/layer00/surface.nc", case=MULTI_TRACK_CASES),
    output:
        report(f"{RESULTS}/figures/surfaces.png", caption="../report/surfaces.rst", category="Study"),
    log:
        f"{RESULTS}/logs/surfaces_figure.log",
    benchmark:
        f"{RESULTS}/benchmarks/surfaces_figure.tsv"
    conda:
        "../envs/slmflow.yaml"
    shell:
        "slmflow plot surfaces {input} --out {output} > {log} 2>&1"


rule process_map_figure:
    input:
        f"{RESULTS}/tables/summary.csv",
    output:
        report(f"{RESULTS}/figures/process_map.png", caption="../report/process_map.rst", category="Study"),
    log:
        f"{RESULTS}/logs/process_map_figure.log",
    benchmark:
        f"{RESULTS}/benchmarks/process_map_figure.tsv"
    conda:
        "../envs/slmflow.yaml"
    shell:
        "slmflow plot process-map {input} --out {output} > {log} 2>&1"


rule ladder_table:
    input:
        study=STUDY_FILE,
        summary=f"{RESULTS}/tables/summary.csv",
    output:
        report(f"{RESULTS}/tables/ladder.csv", caption="../report/ladder_table.rst", category="Tables"),
    log:
        f"{RESULTS}/logs/ladder_table.log",
    benchmark:
        f"{RESULTS}/benchmarks/ladder_table.tsv"
    conda:
        "../envs/slmflow.yaml"
    shell:
        "slmflow table {input.study} {input.summary} --kind ladder --out {output} > {log} 2>&1"


rule ladder_figure:
    input:
        f"{RESULTS}/tables/ladder.csv",
    output:
        report(f"{RESULTS}/figures/ladder.png", caption="../report/ladder.rst", category="Study"),
    log:
        f"{RESULTS}/logs/ladder_figure.log",
    benchmark:
        f"{RESULTS}/benchmarks/ladder_figure.tsv"
    conda:
        "../envs/slmflow.yaml"
    shell:
        "slmflow plot ladder {input} --out {output} > {log} 2>&1"
