"""slmflow runs BLAS on one thread (src/slmflow/__init__.py): with BLAS's own workers beside Numba's
OpenMP workers on the same cores, a 33 k-element dot product took 38–50 ms right after a Numba kernel
instead of 10 µs, and the flow step ran 6× slower. The limit must hold whatever was imported first."""

import json
import os
import subprocess
import sys

PROBE = ("import numpy, json; import slmflow; from threadpoolctl import threadpool_info; "
         "print(json.dumps([p['num_threads'] for p in threadpool_info() if p['user_api'] == 'blas']))")


def _blas_threads(env_extra=None):
    env = {k: v for k, v in os.environ.items() if k != "SLMFLOW_BLAS_THREADS"}
    env.update(env_extra or {})
    out = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True, env=env, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_blas_runs_on_one_thread_even_when_numpy_came_first():
    threads = _blas_threads()
    assert threads, "numpy's BLAS was not found by threadpoolctl"
    assert all(n == 1 for n in threads)


def test_blas_thread_count_can_be_raised():
    assert all(n == 2 for n in _blas_threads({"SLMFLOW_BLAS_THREADS": "2"}))
