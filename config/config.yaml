# Snakemake config: which study the pipeline runs. Override with
#   snakemake --config study=config/studies/paper_single_track.yaml
study: config/studies/demo.yaml
