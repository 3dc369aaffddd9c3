"""Figures: per case, a top view of T with the liquidus contour, the longitudinal section A–A and the
cross-section B–B (as the paper's Fig. 2); per study, melt-pool size against power per distribution."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import xarray as xr  # noqa: E402

from .errors import InputError  # noqa: E402
from .io.checkpoint import read_checkpoint  # noqa: E402


def _save(fig, out: str | Path) -> None:
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(".tmp." + out.name)
    fig.savefig(tmp, dpi=120, bbox_inches="tight", format=out.suffix.lstrip("."))
    plt.close(fig)
    tmp.replace(out)


def melt_sections(melt_nc: str | Path, out: str | Path) -> None:
    """Top view, A–A (x–z through the beam's y) and B–B (y–z through the pool's widest x) of the snapshot
    with the largest pool, with the liquidus contour in white."""
    ds = read_checkpoint(melt_nc, "melt")
    Tl = float(ds.attrs["liquidus_K"])
    top = float(ds.attrs["bed_top_m"])
    snaps = ds["T"].values
    alpha = ds["alpha1"].values
    molten = [((s >= Tl) & (alpha >= 0.5)).sum() for s in snaps]
    it = int(np.argmax(molten))
    T = np.where(alpha >= 0.5, snaps[it], np.nan)
    x, y, z = (ds[a].values * 1e6 for a in "xyz")
    kz = int(np.searchsorted(ds["z"].values, top)) - 1
    melt = (snaps[it] >= Tl) & (alpha >= 0.5)
    jy = int(np.argmax(melt.sum(axis=(0, 2)))) if melt.any() else len(y) // 2
    ix = int(np.argmax(melt.sum(axis=(0, 1)))) if melt.any() else len(x) // 2
    vmax = np.nanmax(T)
    fig, axs = plt.subplots(3, 1, figsize=(7, 9), constrained_layout=True)
    panels = [(x, y, T[kz], "x [µm]", "y [µm]", f"top view (z = {z[kz]:.0f} µm)"),
              (x, z, T[:, jy, :], "x [µm]", "z [µm]", f"A–A, y = {y[jy]:.0f} µm"),
              (y, z, T[:, :, ix], "y [µm]", "z [µm]", f"B–B, x = {x[ix]:.0f} µm")]
    for ax, (h, v, F, xl, yl, title) in zip(axs, panels):
        im = ax.pcolormesh(h, v, F, shading="nearest", cmap="inferno", vmin=float(np.nanmin(T)), vmax=vmax)
        if np.nanmax(F) >= Tl:
            ax.contour(h, v, np.nan_to_num(F, nan=0.0), levels=[Tl], colors="w", linewidths=1.2)
        ax.set_aspect("equal")
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        ax.set_title(f"{title}, t = {ds['time'].values[it] * 1e6:.0f} µs")
    fig.colorbar(im, ax=axs, label="T [K] (liquidus contour white)", shrink=0.6)
    _save(fig, out)


#: Columns of a melt-pool table (aggregate.MELT_POOL_COLUMNS) the study figure plots.
STUDY_PLOT_COLUMNS = ["distribution", "power_W", "width_um", "depth_um", "length_um"]


def melt_pool_vs_power(table_csv: str | Path, out: str | Path) -> None:
    """Width, depth and length against power, one line per distribution (and flow setting)."""
    try:
        df = pd.read_csv(table_csv)
    except FileNotFoundError:
        raise InputError(f"{table_csv}: no such table") from None
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise InputError(f"{table_csv}: not a CSV table ({exc.__class__.__name__})") from None
    missing = [c for c in STUDY_PLOT_COLUMNS if c not in df]
    if missing:
        raise InputError(f"{table_csv}: not a melt-pool table (no column {', '.join(missing)}; "
                         f"write one with `slmflow table`)")
    fig, axs = plt.subplots(1, 3, figsize=(12, 3.8), constrained_layout=True)
    groups = ["distribution"] + (["flow"] if "flow" in df and df["flow"].nunique() > 1 else [])
    for key, g in df.groupby(groups):
        g = g.sort_values("power_W")
        label = " ".join(str(k) for k in (key if isinstance(key, tuple) else (key,)))
        for ax, col in zip(axs, ("width_um", "depth_um", "length_um")):
            ax.plot(g["power_W"], g[col], "o-", label=label)
    for ax, col in zip(axs, ("width [µm]", "depth [µm]", "length [µm]")):
        ax.set_xlabel("laser power [W]")
        ax.set_ylabel(col)
        ax.grid(alpha=0.3)
    axs[0].legend()
    _save(fig, out)


def powder_bed(bed_nc: str | Path, out: str | Path) -> None:
    """A pack/layer checkpoint: top view and a side section (|y − Ly/2| < d_mean) of the particles coloured
    by diameter, and the packing fraction against height."""
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Circle

    from .io.particles import read_particles
    p, ds = read_particles(bed_nc)
    um = 1e6
    d = 2 * p.rad * um
    sub = float(ds.attrs["substrate_top_m"]) * um
    top = float(ds.attrs["layer_top_m"]) * um
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.6), gridspec_kw={"width_ratios": [2, 2, 1]})
    norm = plt.Normalize(d.min() if d.size else 0, d.max() if d.size else 1)
    cmap = plt.get_cmap("viridis")

    def disks(ax, cx, cy, r, c):
        coll = PatchCollection([Circle((a, b), rr) for a, b, rr in zip(cx, cy, r)], cmap=cmap, norm=norm)
        coll.set_array(c)
        ax.add_collection(coll)
        return coll
    order = np.argsort(p.pos[:, 2])          # draw the top particles last in the top view
    coll = disks(axes[0], p.pos[order, 0] * um, p.pos[order, 1] * um, p.rad[order] * um, d[order])
    axes[0].set(title="top view", xlabel="x [µm]", ylabel="y [µm]")
    y_mid = 0.5 * (p.pos[:, 1].min() + p.pos[:, 1].max()) if p.n else 0
    band = np.abs(p.pos[:, 1] - y_mid) < (np.mean(p.rad) if p.n else 1)
    disks(axes[1], p.pos[band, 0] * um, p.pos[band, 2] * um, p.rad[band] * um, d[band])
    axes[1].axhline(sub, color="k", lw=1)
    axes[1].axhline(top, color="tab:red", lw=0.8, ls="--", label="layer top")
    axes[1].set(title=f"side section |y − {y_mid * um:.0f} µm| < r̄", xlabel="x [µm]", ylabel="z [µm]")
    axes[1].legend(loc="upper right", fontsize=7)
    for ax in axes[:2]:
        ax.set_aspect("equal")
        ax.autoscale_view()
    axes[2].plot(ds["packing_fraction"].values, ds["z_bin"].values * um, "o-", ms=3)
    axes[2].axhline(top, color="tab:red", lw=0.8, ls="--")
    axes[2].set(title="packing fraction", xlabel="solid fraction [-]", ylabel="z [µm]", xlim=(0, 0.75))
    fig.colorbar(coll, ax=axes[:2], label="diameter [µm]", shrink=0.8)
    fig.suptitle(f"{ds.attrs['stage']}: {p.n} particles, layer packing {float(ds.attrs['layer_packing_fraction']):.3f}, "
                 f"gas {ds.attrs['gas_model']}", fontsize=9)
    _save(fig, out)
