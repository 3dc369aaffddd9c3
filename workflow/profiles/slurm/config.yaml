# Cluster runs (needs `pip install snakemake-executor-plugin-slurm`):
#   snakemake --profile workflow/profiles/slurm
executor: slurm
jobs: 50
rerun-incomplete: true
printshellcmds: true
default-resources:
  slurm_partition: "standard"
  runtime: 60
  mem_mb: 2000
set-resources:
  melt:
    runtime: 720
    mem_mb: 8000
