"""Figures: per case, a top view of T with the liquidus contour, the longitudinal section A–A and the
cross-section B–B (as the paper's Fig. 2), and the solidified surface h(x, y) with its sections and their
profiles (Fig. 5–6); per study, melt-pool size against power per distribution, and d_m and Ra against power
per distribution at each section (Fig. 7). Every figure names its case's parameters."""

from __future__ import annotations

from pathlib import Path
from typing import Callable

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from .errors import InputError  # noqa: E402
from .io.checkpoint import read_checkpoint  # noqa: E402


def _save(fig, out: str | Path) -> None:
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(".tmp." + out.name)
    fig.savefig(tmp, dpi=120, bbox_inches="tight", format=out.suffix.lstrip("."))
    plt.close(fig)
    tmp.replace(out)


def case_label(scene) -> str:
    """The parameters that make a case, for a figure's title: power (and the absorptivity where it is not the
    paper's 1), distribution, physics, cell size, speed."""
    ph = scene.physics
    physics = "flow" + (" + recoil" if ph.recoil else "") if ph.flow else "conduction only"
    if ph.powder:
        physics = "powder bed, " + physics
    absorbed = f" (absorptivity {scene.laser.absorptivity:g})" if scene.laser.absorptivity != 1.0 else ""
    return (f"{scene.laser.power_W:g} W{absorbed} {scene.laser.distribution}, {physics}, Δx = {scene.domain.cell_um:g} µm, "
            f"{scene.laser.speed_m_per_s:g} m/s")


def _true(v) -> bool:
    return str(v).lower() == "true"


def _physics_groups(df: pd.DataFrame) -> tuple[list[str], Callable[[tuple], str]]:
    """The columns a study figure draws one line per value of (distribution, and flow and powder where they
    vary), and the legend label of a group's key. A table whose rows lack a powder value (bare-plate cases
    beside a powder case) counts them as bare plate."""
    if "powder" in df:
        df["powder"] = df["powder"].fillna(False).map(_true)
    groups = ["distribution"] + [c for c in ("flow", "powder") if c in df and df[c].nunique() > 1]

    def label(key: tuple) -> str:
        parts = dict(zip(groups, key))
        out = [str(parts["distribution"])]
        if "flow" in parts:
            out.append("with flow" if _true(parts["flow"]) else "conduction only")
        if "powder" in parts:
            out.append("powder bed" if _true(parts["powder"]) else "bare plate")
        return ", ".join(out)
    return groups, label


def melt_sections(melt_nc: str | Path, out: str | Path) -> None:
    """Top view, A–A (x–z through the beam's y) and B–B (y–z through the pool's widest x) of the snapshot
    with the largest pool, with the liquidus contour in white; the metal as it was at that snapshot (the
    α1 snapshots where the metal moved) and powder particles that are still powder in grey."""
    ds = read_checkpoint(melt_nc, "melt")
    Tl = float(ds.attrs["liquidus_K"])
    top = float(ds.attrs["bed_top_m"])
    snaps = ds["T"].values
    n = snaps.shape[0]
    alphas = ds["alpha1_snap"].values if "alpha1_snap" in ds else np.broadcast_to(ds["alpha1"].values, snaps.shape)
    phis = ds["particle_fraction_snap"].values if "particle_fraction_snap" in ds else np.zeros((n, 1, 1, 1))
    molten = [((snaps[i] >= Tl) & (alphas[i] >= 0.5)).sum() for i in range(n)]
    it = int(np.argmax(molten))
    alpha, phi = alphas[it], np.broadcast_to(phis[it], alphas[it].shape)
    T = np.where(alpha >= 0.5, snaps[it], np.nan)
    powder = np.where((phi >= 0.5) & (alpha < 0.5), 1.0, np.nan)
    x, y, z = (ds[a].values * 1e6 for a in "xyz")
    kz = int(np.searchsorted(ds["z"].values, top)) - 1
    melt = (snaps[it] >= Tl) & (alpha >= 0.5)
    t_snap = float(ds["time"].values[it])
    beam_y = float(ds["beam_y"].values[int(np.argmin(np.abs(ds["diag_time"].values - t_snap)))])
    if np.isfinite(beam_y):                # A–A through the beam, else through the most melt
        jy = int(np.clip(np.searchsorted(ds["y"].values, beam_y), 0, len(y) - 1))
    else:
        jy = int(np.argmax(melt.sum(axis=(0, 2)))) if melt.any() else len(y) // 2
    ix = int(np.argmax(melt.sum(axis=(0, 1)))) if melt.any() else len(x) // 2
    vmax = np.nanmax(T)
    fig, axs = plt.subplots(3, 1, figsize=(7, 9), constrained_layout=True)
    panels = [(x, y, (kz, slice(None), slice(None)), "x [µm]", "y [µm]", f"top view (z = {z[kz]:.0f} µm)"),
              (x, z, (slice(None), jy, slice(None)), "x [µm]", "z [µm]", f"A–A, y = {y[jy]:.0f} µm"),
              (y, z, (slice(None), slice(None), ix), "y [µm]", "z [µm]", f"B–B, x = {x[ix]:.0f} µm")]
    for ax, (h, v, cut, xl, yl, title) in zip(axs, panels):
        F = T[cut]
        im = ax.pcolormesh(h, v, F, shading="nearest", cmap="inferno", vmin=float(np.nanmin(T)), vmax=vmax)
        if np.isfinite(powder[cut]).any():
            ax.pcolormesh(h, v, powder[cut], shading="nearest", cmap="Greys", vmin=0.0, vmax=2.0)
        if np.nanmax(F) >= Tl:
            ax.contour(h, v, np.nan_to_num(F, nan=0.0), levels=[Tl], colors="w", linewidths=1.2)
        ax.set_aspect("equal")
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        ax.set_title(f"{title}, t = {ds['time'].values[it] * 1e6:.0f} µs")
    label = "T [K] (liquidus contour white" + ("; powder grey)" if np.isfinite(powder).any() else ")")
    fig.colorbar(im, ax=axs, label=label, shrink=0.6)
    from .metrics import scene_of
    fig.suptitle(case_label(scene_of(ds)), fontsize=9)
    _save(fig, out)


#: Columns of a melt-pool table (aggregate.MELT_POOL_COLUMNS) the study figure plots.
STUDY_PLOT_COLUMNS = ["distribution", "power_W", "width_um", "depth_um", "length_um"]


def _read_table(path: str | Path, need: list[str], kind: str, command: str) -> pd.DataFrame:
    """A study table with the columns `need`; InputError naming the file when it is missing, not CSV, or
    another kind of table (`kind`, written by `command`)."""
    try:
        df = pd.read_csv(path)
    except FileNotFoundError:
        raise InputError(f"{path}: no such table") from None
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: not a CSV table ({exc.__class__.__name__})") from None
    missing = [c for c in need if c not in df]
    if missing:
        raise InputError(f"{path}: not a {kind} table (no column {', '.join(missing)}; write one with `{command}`)")
    return df


def melt_pool_vs_power(table_csv: str | Path, out: str | Path) -> None:
    """Width, depth and length against power, one line per distribution (and flow setting)."""
    df = _read_table(table_csv, STUDY_PLOT_COLUMNS, "melt-pool", "slmflow table")
    fig, axs = plt.subplots(1, 3, figsize=(12, 3.8), constrained_layout=True)
    groups, label_of = _physics_groups(df)
    for key, g in df.groupby(groups):
        g = g.sort_values("power_W")
        label = label_of(key if isinstance(key, tuple) else (key,))
        for ax, col in zip(axs, ("width_um", "depth_um", "length_um")):
            ax.plot(g["power_W"], g[col], "o-", label=label)
    for ax, col in zip(axs, ("width [µm]", "depth [µm]", "length [µm]")):
        ax.set_xlabel("laser power [W]")
        ax.set_ylabel(col)
        ax.grid(alpha=0.3)
    axs[0].legend(title="distribution, physics", fontsize=8)
    fig.suptitle("quasi-steady melt pool (liquidus) against laser power", fontsize=9)
    _save(fig, out)


def surface_map(surface_nc: str | Path, out: str | Path) -> None:
    """Top view of the solidified surface h(x, y) above the substrate top with its sections marked, and the
    sections' profiles over their evaluation windows (metrics.surface_sections)."""
    from .metrics import scene_of, section_offsets_m, track_lines
    ds = read_checkpoint(surface_nc, "surface", require=("surface_height",))
    scene = scene_of(ds)
    h = ds["surface_height"].values * 1e6
    x, y = ds["x"].values * 1e6, ds["y"].values * 1e6
    fig, axs = plt.subplots(2, 1, figsize=(7.5, 6.5), constrained_layout=True)
    solid = ds["solidified"].values.astype(bool)
    im = axs[0].pcolormesh(x, y, h, shading="nearest", cmap="viridis")
    fig.colorbar(im, ax=axs[0], label="surface height above the substrate top [µm]")
    if (~solid).any():                                     # still molten at the end: greyed out, not measured
        axs[0].pcolormesh(x, y, np.where(solid, np.nan, 1.0), shading="nearest", cmap="Greys", vmin=0, vmax=2, alpha=0.6)
    tl = track_lines(scene)
    for track, line in enumerate(tl.lines if tl is not None else []):
        along = x if tl.axis == "x" else y
        for off in section_offsets_m(scene):
            j = int(np.clip(np.floor((line + off) / (scene.domain.cell_um * 1e-6)), 0, h.shape[tl.axis == "y"] - 1))
            prof, ok = (h[j], solid[j]) if tl.axis == "x" else (h[:, j], solid[:, j])
            at = (y if tl.axis == "x" else x)[j]
            (axs[0].axhline if tl.axis == "x" else axs[0].axvline)(at, color="w", lw=0.8, ls="--")
            (ln,) = axs[1].plot(along, np.where(ok, prof, np.nan), lw=1.2,
                                label=f"track {track + 1}, {'yx'[tl.axis == 'y']} = {at:.0f} µm ({off * 1e6:+.0f} µm)")
            axs[1].plot(along, np.where(ok, np.nan, prof), lw=0.8, ls=":", color=ln.get_color())
    axs[0].set_aspect("equal")
    axs[0].set_xlabel("x [µm]")
    axs[0].set_ylabel("y [µm]")
    axs[0].set_title("top surface at the end; grey: still above the solidus (not measured); sections dashed", fontsize=9)
    axs[1].set_xlabel(f"{tl.axis if tl is not None else 'x'} [µm] (along the tracks)")
    axs[1].set_ylabel("height above the substrate top [µm]\n(dotted: not yet solid)")
    axs[1].grid(alpha=0.3)
    axs[1].legend(fontsize=7)
    fig.suptitle(f"{case_label(scene)}, t = {float(ds.attrs['simulated_time_s']) * 1e6:.0f} µs", fontsize=9)
    _save(fig, out)


def surfaces_side_by_side(surface_ncs: list[str | Path], out: str | Path) -> None:
    """Top views of several cases' solidified surfaces h(x, y) on one colour scale, by absorptivity and then
    by hatch, widest first: the paper's Fig. 10 (tracks at 1.25 / 1.0 / 0.75 D_L). Track centre lines dashed, the seams
    between neighbouring tracks (metrics.seam_metrics) dotted; grey: still above the solidus."""
    from .metrics import scene_of, track_lines
    if len(surface_ncs) < 1:
        raise InputError("plot surfaces: give at least one surface.nc")
    cases = []
    for f in surface_ncs:
        ds = read_checkpoint(f, "surface", require=("surface_height",))
        cases.append((scene_of(ds), ds))
    cases.sort(key=lambda c: (-c[0].laser.absorptivity, -c[0].scan.hatch(c[0].laser.radius_um)))
    hs = [ds["surface_height"].values * 1e6 for _, ds in cases]
    finite = np.concatenate([h[np.isfinite(h)] for h in hs])
    vmin, vmax = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    fig, axs = plt.subplots(1, len(cases), figsize=(5.2 * len(cases), 4.8), constrained_layout=True, squeeze=False)
    for ax, (scene, ds), h in zip(axs[0], cases, hs):
        x, y = ds["x"].values * 1e6, ds["y"].values * 1e6
        solid = ds["solidified"].values.astype(bool)
        im = ax.pcolormesh(x, y, h, shading="nearest", cmap="viridis", vmin=vmin, vmax=vmax)
        if (~solid).any():
            ax.pcolormesh(x, y, np.where(solid, np.nan, 1.0), shading="nearest", cmap="Greys", vmin=0, vmax=2, alpha=0.6)
        tl = track_lines(scene)
        lines = [v * 1e6 for v in (tl.lines if tl is not None else [])]
        draw = (ax.axhline if tl is not None and tl.axis == "x" else ax.axvline)
        for v in lines:
            draw(v, color="w", lw=0.8, ls="--")
        for a, b in zip(lines, lines[1:]):
            draw(0.5 * (a + b), color="w", lw=0.8, ls=":")
        hatch = scene.scan.hatch(scene.laser.radius_um)
        ax.set_title(f"hatch {hatch:g} µm = {hatch / (2 * scene.laser.radius_um):.2f} D_L, {scene.scan.tracks} tracks\n"
                     f"{case_label(scene)}\nt = {float(ds.attrs['simulated_time_s']) * 1e6:.0f} µs", fontsize=8)
        ax.set_aspect("equal")
        ax.set_xlabel("x [µm]")
        ax.set_ylabel("y [µm]")
    fig.colorbar(im, ax=axs[0].tolist(), label="surface height above the substrate top [µm]", shrink=0.8)
    fig.suptitle("solidified surface per hatch; dashed: track centre lines, dotted: seams between tracks, "
                 "grey: still above the solidus", fontsize=9)
    _save(fig, out)


def surface_vs_power(surface_csv: str | Path, out: str | Path) -> None:
    """d_m and Ra against laser power, one line per distribution (and physics), one column per section offset
    of the first track (the paper's Fig. 7 layout)."""
    df = _read_table(surface_csv, ["power_W", "distribution", "track", "offset_um", "d_m_um", "ra_um"], "surface",
                     "slmflow table --kind surface")
    df = df[df["track"] == 0]
    offsets = sorted(df["offset_um"].unique())
    fig, axs = plt.subplots(2, len(offsets), figsize=(3.6 * len(offsets) + 1, 5.5), squeeze=False, constrained_layout=True)
    groups, label_of = _physics_groups(df)
    for c, off in enumerate(offsets):
        sub = df[df["offset_um"] == off]
        for key, g in sub.groupby(groups):
            label = label_of(key if isinstance(key, tuple) else (key,))
            g = g.sort_values("power_W")
            axs[0, c].plot(g["power_W"], g["d_m_um"], "o-", label=label)
            axs[1, c].plot(g["power_W"], g["ra_um"], "o-", label=label)
        axs[0, c].set_title(f"section at {off:+g} µm from the centre line", fontsize=9)
        axs[0, c].set_ylabel("d_m: mean height above the substrate [µm]")
        axs[1, c].set_ylabel("Ra about the mean line [µm]")
        for r in range(2):
            axs[r, c].set_xlabel("laser power [W]")
            axs[r, c].grid(alpha=0.3)
    axs[0, 0].legend(title="distribution, physics", fontsize=8)
    fig.suptitle("solidified surface against laser power (first track)", fontsize=9)
    _save(fig, out)


#: Regime colours of the process map (metrics/regime.py).
REGIME_COLOURS = {"lack_of_fusion": "tab:blue", "conduction": "tab:green", "keyhole": "tab:red",
                  "balling": "tab:orange", "domain_bound": "tab:gray"}


#: Relative speed offset between the distributions' markers on the process map, so they do not cover each other.
MARKER_SHIFT = 0.02


def process_map(summary_csv: str | Path, out: str | Path) -> None:
    """Each case of a power × speed study at its (speed, power), coloured by its regime (metrics/regime.py),
    one marker per distribution, with its depth/width written beside it."""
    from .metrics.regime import REGIMES
    df = _read_table(summary_csv, ["regime", "speed_m_per_s", "power_W", "distribution", "width_um", "depth_um"],
                     "summary", "slmflow table --kind summary")
    fig, ax = plt.subplots(figsize=(6.5, 4.8), constrained_layout=True)
    markers = dict(zip(sorted(df["distribution"].unique()), "os^D"))
    shift = {d: (i - (len(markers) - 1) / 2) * MARKER_SHIFT for i, d in enumerate(markers)}
    for _, r in df.iterrows():
        xs = r["speed_m_per_s"] * (1 + shift[r["distribution"]])
        ax.scatter(xs, r["power_W"], s=140, marker=markers[r["distribution"]], color=REGIME_COLOURS[r["regime"]],
                   edgecolor="k", lw=0.6, zorder=3)
        ax.annotate(f"D/W {r['depth_um'] / r['width_um']:.2f}" if r["width_um"] > 0 else "no pool",
                    (xs, r["power_W"]), textcoords="offset points", xytext=(9, -3), fontsize=7)
    for reg in REGIMES:
        if (df["regime"] == reg).any():
            ax.scatter([], [], s=100, color=REGIME_COLOURS[reg], edgecolor="k", label=reg.replace("_", " "))
    for d, m in markers.items():
        ax.scatter([], [], s=80, marker=m, color="w", edgecolor="k", label=d)
    ax.set_xlabel("scan speed [m/s]")
    ax.set_ylabel("laser power [W]")
    ax.grid(alpha=0.3)
    ax.margins(0.15)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0), title="regime; distribution")
    fig.suptitle("process map: regime of each track (criteria: metrics/regime.py)", fontsize=9)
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
    if "packing_fraction" in ds:          # a DEM run's bed (a replace checkpoint has none)
        axes[2].plot(ds["packing_fraction"].values, ds["z_bin"].values * um, "o-", ms=3)
        axes[2].axhline(top, color="tab:red", lw=0.8, ls="--")
        axes[2].set(title="packing fraction", xlabel="solid fraction [-]", ylabel="z [µm]", xlim=(0, 0.75))
    else:
        axes[2].axis("off")
    fig.colorbar(coll, ax=axes[:2], label="diameter [µm]", shrink=0.8)
    if "layer_packing_fraction" in ds.attrs:
        what = f"layer packing {float(ds.attrs['layer_packing_fraction']):.3f}, gas {ds.attrs['gas_model']}"
    else:
        what = f"{int(p.fixed.sum())} fixed (the part), {int((~p.fixed).sum())} powder"
    fig.suptitle(f"{ds.attrs['stage']}: {p.n} particles, {what}", fontsize=9)
    _save(fig, out)


def ladder(ladder_csv: str | Path, out: str | Path) -> None:
    """Speed against error of a study's ladder (aggregate.ladder_table): each measure's change from the
    reference rung against the wall time, one line per ladder case, each point marked with its value."""
    from matplotlib.ticker import LogLocator, NullFormatter, ScalarFormatter

    from .aggregate import LADDER_MEASURES, LADDER_TITLES
    df = _read_table(ladder_csv, ["group", "label", "ladder_key", "ladder_value", "wall_s", "reference",
                                  *[f"{m}_rel_error" for m in LADDER_MEASURES]], "ladder", "slmflow table --kind ladder")
    key = str(df["ladder_key"].iloc[0])
    fig, axes = plt.subplots(1, len(LADDER_MEASURES), figsize=(3.0 * len(LADDER_MEASURES), 3.4), constrained_layout=True,
                             sharex=True)
    for ax, m in zip(axes, LADDER_MEASURES):
        for (g, label), sub in df.groupby(["group", "label"]):
            sub = sub.sort_values("wall_s")
            y = 100.0 * sub[f"{m}_rel_error"]
            ax.plot(sub["wall_s"], y, "o-", ms=4, label=f"{g}: {label}")
            for x_, y_, v in zip(sub["wall_s"], y, sub["ladder_value"]):
                if pd.notna(y_):
                    ax.annotate(f"{v:g}", (x_, y_), textcoords="offset points", xytext=(4, 4), fontsize=7)
        if df[f"{m}_rel_error"].isna().all():
            ax.text(0.5, 0.5, "not measured\n(no solidified section)", transform=ax.transAxes, ha="center", fontsize=8)
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set_xscale("log")
        ax.xaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
        ax.xaxis.set_major_formatter(ScalarFormatter())
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel("wall time [s]")
        ax.set_title(LADDER_TITLES.get(m, m), fontsize=9)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("change from the reference [%]")
    fig.legend(*axes[0].get_legend_handles_labels(), fontsize=7, loc="lower center", ncol=2, title="ladder case",
               title_fontsize=7, bbox_to_anchor=(0.5, -0.02))
    ref = df[df["reference"].astype(bool)]["ladder_value"].iloc[0]
    fig.suptitle(f"speed against error over {key} (points marked with its value; reference {ref:g}): the change of each "
                 f"measure from the reference run against wall time", fontsize=9)
    fig.get_layout_engine().set(rect=(0, 0.12, 1, 0.88))
    _save(fig, out)
