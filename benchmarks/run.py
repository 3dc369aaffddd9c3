"""`make bench`: speed against error, and speed.

(a) Eagar–Tsai case (tests/physics/test_eagar_tsai.py) on a grid ladder: wall time vs relative error of
    melt-pool length, width and depth → benchmarks/out/speed_vs_error_thermal.csv and .png.
(b) The thermal step on the paper's 180×100×55 grid: cell-updates/s, and the bandwidth it reaches
    (bytes the conduction kernel must move per cell × cell-updates/s) as a ratio to a Numba triad
    measured in the same run. Absolute times drift on shared machines; ratios are what to compare.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
from numba import njit, prange

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "benchmarks" / "out"
sys.path.insert(0, str(ROOT))


@njit(cache=True, parallel=True)
def triad(a, b, c, s):
    for i in prange(a.size):
        a[i] = b[i] + s * c[i]


def triad_bandwidth(n=20_000_000, reps=10) -> float:
    a, b, c = np.zeros(n), np.random.rand(n), np.random.rand(n)
    triad(a, b, c, 2.0)
    best = min(_timed(lambda: triad(a, b, c, 2.0)) for _ in range(reps))
    return 3 * 8 * n / best


def _timed(f) -> float:
    t = time.perf_counter()
    f()
    return time.perf_counter() - t


@njit(cache=True, parallel=True)
def plain_stencil(h, T, k, dt, inv_dx2):
    """A bare variable-coefficient heat stencil: the roofline reference for conduct_update's flux part."""
    nz, ny, nx = h.shape
    for z in prange(1, nz - 1):
        for y in range(1, ny - 1):
            for x in range(1, nx - 1):
                Ti, ki = T[z, y, x], k[z, y, x]
                q = 0.0
                for dz, dy, dx in ((0, 0, -1), (0, 0, 1), (0, -1, 0), (0, 1, 0), (-1, 0, 0), (1, 0, 0)):
                    kj = k[z + dz, y + dy, x + dx]
                    q += 2.0 * ki * kj / (ki + kj) * (T[z + dz, y + dy, x + dx] - Ti)
                h[z, y, x] += dt * q * inv_dx2


def speed_vs_error() -> None:
    import pandas as pd
    from slmflow.analytic import eagar_tsai_pool
    from tests.physics import test_eagar_tsai as et

    ref = eagar_tsai_pool(et.T_RISE, Q=et.Q_W, rho=et.RHO, c=et.C, alpha=et.ALPHA, sigma=et.R0_UM * 1e-6 / 2, v=et.V)
    rows = []
    for dx in (20.0, 16.0, 10.0, 8.0, 5.0):
        t = time.perf_counter()
        got = et.run_case(dx, size=(1600, 480, 240), travel=1200)
        wall = time.perf_counter() - t
        row = {"cell_um": dx, "R0_over_dx": et.R0_UM / dx, "wall_s": wall}
        for name, g, r in zip(("length", "width", "depth"), got, ref):
            row[f"{name}_um"] = g * 1e6
            row[f"{name}_ref_um"] = r * 1e6
            row[f"{name}_rel_error"] = g / r - 1
        rows.append(row)
        print(f"  dx = {dx:5.1f} µm: {wall:7.1f} s, errors L {row['length_rel_error']:+.2%} "
              f"W {row['width_rel_error']:+.2%} D {row['depth_rel_error']:+.2%}", flush=True)
    df = pd.DataFrame(rows)
    OUT.mkdir(parents=True, exist_ok=True)
    df.to_csv(OUT / "speed_vs_error_thermal.csv", index=False, float_format="%.6g")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(5.5, 4))
    for name in ("length", "width", "depth"):
        ax.loglog(df["wall_s"], df[f"{name}_rel_error"].abs().clip(lower=1e-5), "o-", label=name)
    for _, r in df.iterrows():
        ax.annotate(f"{r.cell_um:g} µm", (r.wall_s, abs(r.length_rel_error)), fontsize=7)
    ax.set_xlabel("wall time [s] (2 cores)")
    ax.set_ylabel("|relative error| vs Eagar–Tsai")
    ax.legend()
    ax.grid(alpha=0.3, which="both")
    fig.savefig(OUT / "speed_vs_error_thermal.png", dpi=120, bbox_inches="tight")
    print(f"  wrote {OUT / 'speed_vs_error_thermal.csv'} and .png")


def thermal_step_speed(bw: float) -> None:
    from slmflow.config import validate_scene
    from slmflow.melt_model import MeltModel
    from slmflow.thermal import conduct_update

    sc = validate_scene({
        "material": "Ti6Al4V", "domain": {"size_um": [720, 400, 220], "cell_um": 4, "substrate_um": 80},
        "laser": {"power_W": 200, "radius_um": 70, "speed_m_per_s": 0.6},
        "scan": {"start_um": [100, 200], "length_um": 520}, "numerics": {"t_end_us": 900, "checkpoint_every_us": 50}})
    m = MeltModel(sc)
    n = m.grid.ncells
    for _ in range(300):  # heat up: a melt pool under the beam, so the table walks are realistic
        m.step(m.stable_dt())
    reps = 20
    t_step = min(_timed(lambda: m.step(m.stable_dt())) for _ in range(reps))
    c, tb = m.conduction, m.tables
    h, T = m.h.copy(), m.T.copy()
    T2, k2 = np.empty_like(T), np.empty_like(T)
    args = lambda: (h, T, c.k, m.alpha, 1e-9, c.inv_dx2, tb.h1, tb.c1, tb.k1, tb.rho_c2, tb.k2, tb.T0, tb.dT, T2, k2)  # noqa: E731
    conduct_update(*args())
    t_kernel = min(_timed(lambda: conduct_update(*args())) for _ in range(reps))
    bytes_per_cell = 7 * 8  # read h, T, k, α'; write h, T, k
    print(f"  grid {m.grid.shape[::-1]} = {n:,} cells; active terms: {', '.join(m.active_terms)}")
    print(f"  conduction kernel: {n / t_kernel:.3e} cell-updates/s, {bytes_per_cell * n / t_kernel / 1e9:.1f} GB/s "
          f"→ ratio to triad {bytes_per_cell * n / t_kernel / bw:.2f} (target ≥ 0.6)")
    hs = h.copy()
    plain_stencil(hs, T, c.k, 1e-9, c.inv_dx2)
    t_plain = min(_timed(lambda: plain_stencil(hs, T, c.k, 1e-9, c.inv_dx2)) for _ in range(reps))
    print(f"  reference, plain variable-k 7-point stencil (no enthalpy inversion, no k(T), interior only): "
          f"{n / t_plain:.3e} cell-updates/s, ratio to triad {4 * 8 * n / t_plain / bw:.2f} (reads h, T, k, writes h)")
    print(f"  whole thermal step (laser + losses + conduction): {t_step * 1e3:.1f} ms, {n / t_step:.3e} cell-updates/s, "
          f"ratio to triad {bytes_per_cell * n / t_step / bw:.2f}")


def main() -> None:
    import numba
    print(f"numba threads: {numba.get_num_threads()}")
    bw = triad_bandwidth()
    print(f"triad bandwidth: {bw / 1e9:.1f} GB/s")
    print("(b) thermal step on the paper's 180×100×55 grid")
    thermal_step_speed(bw)
    print("(a) speed vs error: Eagar–Tsai grid ladder")
    speed_vs_error()


if __name__ == "__main__":
    main()
