"""Numba helpers shared by the kernels.

serial_copy: the serial twin of a parallel kernel, for small grids where a parallel launch costs more than
the work. ``njit(cache=True)(kernel.py_func)`` is not one: Numba names a cache entry after the function's
module, qualified name and first line, and keys it by signature and CPU, not by the compile options, so
the two dispatchers share one entry and each loads whichever the process that filled the cache compiled
first. Measured: the parallel red–black smoother of the pressure solve ran the serial code, 3.9 ms a
colour pass on 180×100×55 instead of 0.97 ms, after a run whose first solve was on a small box.
"""

from __future__ import annotations

import functools
import types

from numba import njit

#: Arrays smaller than this run a kernel's serial twin; from this size on, its parallel code. Measured on
#: 2 cores: the parallel code is faster per cell at every size down to ~10³ cells, one thread included
#: (red–black smoother on 12×10×10: 7.8 ns a cell on one thread, 14.6 for the serial twin; the residual
#: 9.2 against 34.9; a bare 7-point stencil on two arrays runs as fast either way, so the likely cause is
#: that the serial loop over many arrays that may alias is not vectorised); below ~10³ cells the
#: parallel launch (~3 µs) costs more. A 150 W flow track at 10 µm ran in
#: 53.3 s with the threshold at 32768 and 40.4 s at 1024 (57.0 and 49.0 s on one thread).
PARALLEL_MIN_SIZE = 1024

#: Suffix of the serial twin's qualified name (and so of its cache files).
SERIAL_SUFFIX = "_serial"


def serial_copy(kernel):
    """A serial njit dispatcher of the parallel kernel's Python function, with the kernel's other options
    (fastmath, ...) and a cache entry of its own."""
    f = kernel.py_func
    g = types.FunctionType(f.__code__, f.__globals__, f.__name__ + SERIAL_SUFFIX, f.__defaults__, f.__closure__)
    g.__qualname__ = f.__qualname__ + SERIAL_SUFFIX
    g.__module__ = f.__module__
    g.__doc__ = f.__doc__
    options = {k: v for k, v in kernel.targetoptions.items() if k not in ("parallel", "nopython")}
    return njit(cache=True, **options)(g)


def by_size(kernel):
    """A Python-level dispatcher of a parallel kernel: the kernel itself when its first argument has at least
    PARALLEL_MIN_SIZE elements, its serial twin (serial_copy) below. Both are kept as .parallel, .serial."""
    serial = serial_copy(kernel)

    @functools.wraps(kernel.py_func)
    def call(*args):
        return (kernel if args[0].size >= PARALLEL_MIN_SIZE else serial)(*args)
    call.parallel, call.serial = kernel, serial
    return call


def cached(*kernels) -> bool:
    """Whether every one of these njit(cache=True) kernels has an entry in Numba's cache (False: the run
    compiles it first, which takes minutes for the flow). Reads Numba's cache index path (a private
    attribute, stable since Numba 0.49); True when it cannot tell, so the caller stays quiet."""
    import os
    try:
        return all(os.path.exists(k._cache._cache_file._index_path) for k in kernels)
    except AttributeError:
        return True
