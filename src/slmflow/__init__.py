"""slmflow: semi-coupled resolved CFD-DEM of powder-bed selective laser melting (Yu & Zhao 2021)."""

import os as _os

import numba as _numba
from threadpoolctl import threadpool_limits as _threadpool_limits

__version__ = "0.1.0"

# Numba threading layer: OpenMP first. With TBB (numba's first choice when it is installed) the cost of a
# parallel launch grows with the number of launches in a process — measured 12 µs → 176 µs over 6000 calls
# of a 4096-element reduction, and the flow step 10× slower after a few hundred steps — while OpenMP stays
# at 5 µs. An explicit NUMBA_THREADING_LAYER or NUMBA_THREADING_LAYER_PRIORITY in the environment wins.
if "NUMBA_THREADING_LAYER" not in _os.environ and "NUMBA_THREADING_LAYER_PRIORITY" not in _os.environ:
    _numba.config.THREADING_LAYER_PRIORITY = ["omp", "tbb", "workqueue"]

# OpenMP workers wait passively (sleep at once) after a parallel region instead of spinning for a while. On
# a machine that has other work, a spinning worker holds a core that the lagging worker of the same region
# needs: on 2 cores beside two busy processes, 100 thermal steps on 180×100×55 took 2.25 s on 2 threads
# against 1.78 s on one (passive: 1.24 s), and 637 flow steps 475 s against 78 s on one (passive: 54 s).
# Idle, passive costs 0 % on the thermal steps and 0–8 % on the flow steps (bench r; docs/record.md). Must
# be set before the OpenMP runtime starts (Numba loads it at the first parallel launch); a value the user
# set for OMP_WAIT_POLICY or GOMP_SPINCOUNT wins.
if "OMP_WAIT_POLICY" not in _os.environ and "GOMP_SPINCOUNT" not in _os.environ:
    _os.environ["OMP_WAIT_POLICY"] = "passive"

#: Environment variable that sets the BLAS thread count (default 1).
BLAS_THREADS_ENV = "SLMFLOW_BLAS_THREADS"

# BLAS (numpy's OpenBLAS) runs on one thread. Its worker threads and Numba's OpenMP workers both spin-wait
# after their parallel regions, and on a machine with as many cores as Numba threads they take the cores
# from each other: on 2 cores a 33 k-element np.vdot took 38–50 ms right after a Numba parallel kernel
# (10 µs alone), a 40 k-element Numba reduction 1.2–2.7 ms (25 µs), and the flow step on the benchmark's
# 33 k-cell box 1.47 s (0.23 s with BLAS on one thread). The vectors slmflow hands to BLAS (dot products,
# norms of one grid) gain nothing from its threads. Set at run time, so the import order does not matter.
_blas = _os.environ.get(BLAS_THREADS_ENV, "1")
if not (_blas.isdigit() and int(_blas) >= 1):
    import warnings as _warnings
    _warnings.warn(f"{BLAS_THREADS_ENV}={_blas!r} is not a whole number ≥ 1; BLAS runs on 1 thread", stacklevel=2)
    _blas = "1"
_threadpool_limits(limits=int(_blas), user_api="blas")
