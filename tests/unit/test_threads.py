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


def _wait_policy(env_extra):
    env = {k: v for k, v in os.environ.items() if k not in ("OMP_WAIT_POLICY", "GOMP_SPINCOUNT")}
    env.update(env_extra)
    probe = "import os, slmflow; print(os.environ.get('OMP_WAIT_POLICY'))"
    return subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, env=env,
                          check=True).stdout.split()[-1]


def test_openmp_workers_wait_passively_unless_the_user_says_otherwise():
    """Spinning OpenMP workers made 2 threads slower than 1 on a busy machine (2.25 against 1.78 s for 100
    thermal steps, 475 against 78 s for 637 flow steps; bench r): slmflow asks for passive waiting before
    Numba starts the runtime, and leaves a wait policy the user chose alone."""
    assert _wait_policy({}) == "passive"
    assert _wait_policy({"OMP_WAIT_POLICY": "active"}) == "active"
    assert _wait_policy({"GOMP_SPINCOUNT": "10000"}) == "None"
