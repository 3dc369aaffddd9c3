# Environment for `snakemake --use-conda` (the default runs use the project's .venv instead).
channels: [conda-forge]
dependencies:
  - python=3.11
  - pip
  - pip:
      - -r ../../requirements.lock
      - -e ../..
