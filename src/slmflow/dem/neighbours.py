"""Neighbour search for the DEM: cell lists feeding a Verlet list with a skin.

A pair (i, j), i < j, is listed when |x_i − x_j| < r_i + r_j + skin. The list stays valid until some
particle has moved more than skin/2 since it was built (then no unlisted pair can have come into contact),
which the engine checks every step. Building is O(N): particles are binned into cubic cells of side
≥ 2 r_max + skin and only the 27 surrounding cells are searched. Pairs of two fixed particles are never
listed (they exert nothing on each other that matters). :func:`brute_force_pairs` is the O(N²)
reference the tests compare against.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _bin(pos, cell, lo, dims):
    n = pos.shape[0]
    idx = np.empty(n, np.int64)
    for i in range(n):
        kx = min(max(int((pos[i, 0] - lo[0]) / cell), 0), dims[0] - 1)
        ky = min(max(int((pos[i, 1] - lo[1]) / cell), 0), dims[1] - 1)
        kz = min(max(int((pos[i, 2] - lo[2]) / cell), 0), dims[2] - 1)
        idx[i] = (kz * dims[1] + ky) * dims[0] + kx
    return idx


@njit(cache=True)
def _pairs(pos, rad, fixed, skin, cell, lo, dims, fill, counts, pi, pj):
    """Count (fill=False) or write (fill=True) the pairs of each particle i with j > i."""
    n = pos.shape[0]
    ncell = dims[0] * dims[1] * dims[2]
    cidx = _bin(pos, cell, lo, dims)
    order = np.argsort(cidx, kind="mergesort")
    start = np.zeros(ncell + 1, np.int64)
    for i in range(n):
        start[cidx[i] + 1] += 1
    for c in range(ncell):
        start[c + 1] += start[c]
    w = 0
    for i in range(n):
        c = cidx[i]
        cx = c % dims[0]
        cy = (c // dims[0]) % dims[1]
        cz = c // (dims[0] * dims[1])
        m = 0
        for dz in range(-1, 2):
            z = cz + dz
            if z < 0 or z >= dims[2]:
                continue
            for dy in range(-1, 2):
                y = cy + dy
                if y < 0 or y >= dims[1]:
                    continue
                for dx in range(-1, 2):
                    x = cx + dx
                    if x < 0 or x >= dims[0]:
                        continue
                    cc = (z * dims[1] + y) * dims[0] + x
                    for q in range(start[cc], start[cc + 1]):
                        j = order[q]
                        if j <= i or (fixed[i] and fixed[j]):
                            continue
                        d0 = pos[j, 0] - pos[i, 0]
                        d1 = pos[j, 1] - pos[i, 1]
                        d2 = pos[j, 2] - pos[i, 2]
                        cut = rad[i] + rad[j] + skin
                        if d0 * d0 + d1 * d1 + d2 * d2 < cut * cut:
                            if fill:
                                pi[w] = i
                                pj[w] = j
                            w += 1
                            m += 1
        counts[i] = m
    return w


def verlet_pairs(pos: np.ndarray, rad: np.ndarray, fixed: np.ndarray, skin: float) -> tuple[np.ndarray, np.ndarray]:
    """(pi, pj): all pairs i < j closer than r_i + r_j + skin, sorted by i then j."""
    n = pos.shape[0]
    if n < 2:
        return np.empty(0, np.int64), np.empty(0, np.int64)
    cell = 2.0 * float(rad.max()) + skin
    lo = pos.min(axis=0)
    dims = np.maximum(1, np.ceil((pos.max(axis=0) - lo) / cell).astype(np.int64))
    counts = np.zeros(n, np.int64)
    dummy = np.empty(0, np.int64)
    total = _pairs(pos, rad, fixed, skin, cell, lo, dims, False, counts, dummy, dummy)
    pi = np.empty(total, np.int64)
    pj = np.empty(total, np.int64)
    _pairs(pos, rad, fixed, skin, cell, lo, dims, True, counts, pi, pj)
    order = np.lexsort((pj, pi))
    return pi[order], pj[order]


@njit(cache=True)
def _brute(pos, rad, fixed, skin, out_i, out_j, fill):
    n = pos.shape[0]
    w = 0
    for i in range(n):
        for j in range(i + 1, n):
            if fixed[i] and fixed[j]:
                continue
            d = pos[j] - pos[i]
            cut = rad[i] + rad[j] + skin
            if d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < cut * cut:
                if fill:
                    out_i[w] = i
                    out_j[w] = j
                w += 1
    return w


def brute_force_pairs(pos, rad, fixed, skin):
    """O(N²) reference for :func:`verlet_pairs` (tests only)."""
    e = np.empty(0, np.int64)
    n = _brute(pos, rad, fixed, skin, e, e, False)
    pi, pj = np.empty(n, np.int64), np.empty(n, np.int64)
    _brute(pos, rad, fixed, skin, pi, pj, True)
    return pi, pj
