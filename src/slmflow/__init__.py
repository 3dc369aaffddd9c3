"""slmflow: semi-coupled resolved CFD-DEM of powder-bed selective laser melting (Yu & Zhao 2021)."""

import os as _os

import numba as _numba

__version__ = "0.1.0"

# Numba threading layer: OpenMP first. With TBB (numba's first choice when it is installed) the cost of a
# parallel launch grows with the number of launches in a process — measured 12 µs → 176 µs over 6000 calls
# of a 4096-element reduction, and the flow step 10× slower after a few hundred steps — while OpenMP stays
# at 5 µs. An explicit NUMBA_THREADING_LAYER or NUMBA_THREADING_LAYER_PRIORITY in the environment wins.
if "NUMBA_THREADING_LAYER" not in _os.environ and "NUMBA_THREADING_LAYER_PRIORITY" not in _os.environ:
    _numba.config.THREADING_LAYER_PRIORITY = ["omp", "tbb", "workqueue"]
