"""Numba helpers shared by the kernels.

serial_copy: the serial twin of a parallel kernel, for small grids where a parallel launch costs more than
the work. ``njit(cache=True)(kernel.py_func)`` is not one: Numba names a cache entry after the function's
module, qualified name and first line, and keys it by signature and CPU, not by the compile options, so
the two dispatchers share one entry and each loads whichever the process that filled the cache compiled
first. Measured: the parallel red–black smoother of the pressure solve ran the serial code, 3.9 ms a
colour pass on 180×100×55 instead of 0.97 ms, after a run whose first solve was on a small box.
"""

from __future__ import annotations

import types

from numba import njit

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
