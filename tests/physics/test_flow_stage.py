"""The melt stage with physics.flow: a coarse 100 W track on a bare plate (issue 3 §2, §4, §5) — metal
volume and energy closed, α1 bounded, no flow step before the plate melts, flow only in the active
region, the time-step controller cutting an oversized request, and a resumed run matching an
uninterrupted one."""

import numpy as np
import pytest
import xarray as xr

from slmflow.config import validate_scene
from slmflow.io.checkpoint import read_checkpoint
from slmflow.melt_model import MeltModel
from slmflow.stages.melt import restart_path, run_melt

from ..conftest import ROOT


def _ejected_cells(ds) -> float:
    """The metal volume that left the domain (vapour, or through an absorbing lid), in cells."""
    dx = float(ds["x"].values[1] - ds["x"].values[0])
    return float(ds.attrs["ejected_volume_m3"]) / dx ** 3


@pytest.fixture
def flow_scene(small_scene_dict):
    small_scene_dict["physics"]["flow"] = True
    small_scene_dict["numerics"].update(t_end_us=100, checkpoint_every_us=25)
    return small_scene_dict


def test_flow_track_conserves_metal_and_energy(tmp_path, flow_scene):
    ds = read_checkpoint(run_melt(validate_scene(flow_scene), tmp_path / "m.nc", progress=False))
    a0 = ds["alpha1_snap"].values[0].astype(float)          # the initial plate: exactly 0 or 1
    a = ds["alpha1"].values
    out = _ejected_cells(ds)
    drift = abs(a.sum() + out - a0.sum()) / a0.sum()    # the metal that left as vapour is booked (flow/vapour.py)
    err = np.abs(ds["balance_error"].values).max()
    steps, flow_steps = ds.attrs["steps"], ds.attrs["flow_steps"]
    active = ds.attrs["flow_active_cells"] / flow_steps / ds.attrs["cells"]
    print(f"metal volume drift {drift:.1e}; α1 in [{a.min():.1e}, {a.max() - 1:+.1e} + 1]; energy closure "
          f"{err:.1e}; {flow_steps} flow steps of {steps}; active region {active:.0%} of the grid; "
          f"max speed {ds['max_speed'].values.max():.2f} m/s; "
          f"{ds.attrs['flow_pressure_iterations'] / flow_steps:.1f} pressure and "
          f"{ds.attrs['flow_viscous_iterations'] / flow_steps:.1f} viscous iterations a flow step")
    assert drift <= 1e-10
    assert a.min() >= -1e-12 and a.max() <= 1 + 1e-12
    assert err <= 1e-2
    assert 0 < flow_steps < steps, "no flow step may run before the plate melts"
    assert active < 1.0
    assert ds.attrs["flow_pressure_iterations"] >= flow_steps, "every flow step solves for the pressure"
    assert ds.attrs["flow_viscous_iterations"] >= flow_steps, "and for the implicit viscous velocity"
    assert ds["max_speed"].values.max() > 0.01, "the melt must move"
    for v in ("state_u", "state_v", "state_w", "state_p"):
        assert np.isfinite(ds[v].values).all()


def test_absorbing_lid_books_the_spatter_it_takes(flow_scene):
    """flow.lid = absorbing: molten metal put into the top layer of cells (a splash at the lid) leaves the
    domain in the first flow step, and the metal volume and the energy balance still close with what the lid
    took booked (flow/lid.py)."""
    flow_scene["flow"] = {"lid": "absorbing"}
    model = MeltModel(validate_scene(flow_scene))
    nz, ny, nx = model.alpha.shape
    blob = (slice(nz - 2, nz), slice(ny // 2 - 2, ny // 2 + 2), slice(nx // 2 - 2, nx // 2 + 2))
    model.alpha[blob] = 1.0
    model.T[blob] = model.material.spec.liquidus_K + 200.0
    model.enthalpy[:] = model.conduction.enthalpy(model.T)
    model.state_changed()
    vol0, E0 = model.alpha.sum() * model.grid.cell_volume, model.stored_energy()
    taken = model.alpha[-1].sum() * model.grid.cell_volume
    for _ in range(3):
        model.step(model.stable_dt())
    tl = model.tally
    vol = model.alpha.sum() * model.grid.cell_volume
    balance = (model.stored_energy() - E0) - tl.absorbed + tl.lost_total - tl.dissipated + tl.ejected
    print(f"absorbing lid: took {tl.ejected_volume / taken:.3f} of the top layer's metal, volume closure "
          f"{abs(vol + tl.ejected_volume - vol0) / vol0:.1e}, energy closure {abs(balance) / tl.ejected:.1e} of the "
          f"ejected {tl.ejected:.3e} J")
    assert model.flow.flow_steps > 0
    assert not (model.alpha[-1] > 0).any()
    assert tl.ejected_volume >= taken * (1 - 1e-12) and tl.vaporized_volume == 0.0
    assert abs(vol + tl.ejected_volume - vol0) <= 1e-10 * vol0
    assert tl.ejected > 0 and abs(balance) <= 1e-9 * tl.ejected


def test_metal_above_the_vapour_limit_leaves_with_its_volume_and_enthalpy_booked(flow_scene):
    """A sub-cell fragment (α1 = 0.05) at 12 000 K in the gas above the plate: above flow.vaporize_above_K
    (10 000 K) it is vapour and leaves in the first flow step (flow/vapour.py); the metal volume and the
    energy balance still close with it booked."""
    model = MeltModel(validate_scene(flow_scene))
    nz, ny, nx = model.alpha.shape
    top = int(np.flatnonzero(model.alpha[:, 0, 0] > 0.5).max())
    cell = (top + 3, ny // 2, nx // 2)
    model.alpha[cell] = 0.05
    model.T[cell] = 12000.0
    model.enthalpy[:] = model.conduction.enthalpy(model.T)
    model.state_changed()
    vol0, E0 = model.alpha.sum() * model.grid.cell_volume, model.stored_energy()
    model.step(model.stable_dt())
    tl = model.tally
    vol = model.alpha.sum() * model.grid.cell_volume
    balance = (model.stored_energy() - E0) - tl.absorbed + tl.lost_total - tl.dissipated + tl.ejected
    assert model.flow.flow_steps == 1
    assert not ((model.alpha > 0) & (model.T >= model.scene.flow.vaporize_above_K)).any()
    above = model.alpha[top + 1:].sum() * model.grid.cell_volume
    print(f"vapour: {tl.ejected_volume / (0.05 * model.grid.cell_volume):.3f} of the fragment left, "
          f"{above / (0.05 * model.grid.cell_volume):.3f} stayed (moved to cooler cells in the step)")
    assert tl.ejected_volume >= 0.5 * 0.05 * model.grid.cell_volume
    assert tl.vaporized_volume == tl.ejected_volume          # no lid here: all of it left as vapour
    assert tl.ejected_volume > 0 and abs(vol + tl.ejected_volume - vol0) <= 1e-10 * vol0
    assert tl.ejected > 0 and abs(balance) <= 1e-9 * tl.ejected


def test_controller_cuts_an_oversized_step_request(flow_scene):
    flow_scene["numerics"]["dt_max_us"] = 1000.0           # far above every limit
    model = MeltModel(validate_scene(flow_scene))
    while model.flow.flow_steps < 5:
        limits = model.limits()
        dt = model.stable_dt()
        assert dt == pytest.approx(model.scene.numerics.cfl * min(limits.values()), rel=1e-12)
        model.step(dt)
    assert {"capillary", "vof", "advection"} <= set(model.limits())
    assert np.isfinite(model.T).all()


def test_flow_resume_matches_uninterrupted(tmp_path, flow_scene):
    flow_scene["numerics"]["t_end_us"] = 60
    sc = validate_scene(flow_scene)
    ref = read_checkpoint(run_melt(sc, tmp_path / "ref.nc", progress=False))
    out = tmp_path / "run.nc"
    with pytest.raises(KeyboardInterrupt):
        run_melt(sc, out, progress=False, halt_after=2)
    assert restart_path(out).exists()
    res = read_checkpoint(run_melt(sc, out, progress=False))
    for v in ("state_T", "state_h", "alpha1", "state_u", "state_v", "state_w", "state_p", "balance_error"):
        xr.testing.assert_identical(ref[v], res[v])
    for a in ("steps", "flow_steps", "flow_pressure_iterations", "flow_viscous_iterations"):
        assert res.attrs[a] == ref.attrs[a], a


def test_hard_case_solid_like_viscosity_track(tmp_path, flow_scene):
    """μs = 10^7.5 Pa s, the experimental solid-like viscosity the paper could not afford (it used 1.41), on
    the issue's 200 W track at the default cfl: no NaN, α1 bounded, metal volume and energy closed (issue 3 §4).
    Before flow steps were redone in sub-steps when their own result broke the advection CFL, this blew up
    after ~35 µs at cfl 0.5 and 0.9 (the gas beside the moving melt went from 3 to 100+ m/s in one step).
    The same at 5 µm and 150 W (`make bench` (m): 15 min with the Jacobi-preconditioned viscous CG, 80 s now)
    stopped with cells off the property table until the viscous heat was taken from u* and a cell joining the
    active box started at its neighbours' pressure (the two tests above)."""
    from slmflow.materials import load_material
    text = (ROOT / "config" / "materials" / "Ti6Al4V.yaml").read_text()
    key = f"viscosity_solidus_Pa_s: {load_material('Ti6Al4V').spec.viscosity_solidus_Pa_s:g}"
    assert key in text, f"the material file no longer has {key!r}: the replace below would run the default μs"
    mat = tmp_path / "Ti6Al4V_mu7.5.yaml"
    mat.write_text(text.replace(key, f"viscosity_solidus_Pa_s: {10 ** 7.5:g}"))
    assert load_material(str(mat)).spec.viscosity_solidus_Pa_s == pytest.approx(10 ** 7.5, rel=1e-5)
    flow_scene["material"] = str(mat)
    flow_scene["laser"]["power_W"] = 200
    flow_scene["numerics"]["t_end_us"] = 60
    ds = read_checkpoint(run_melt(validate_scene(flow_scene), tmp_path / "m.nc", progress=False))
    a0, a = ds["alpha1_snap"].values[0].astype(float), ds["alpha1"].values
    out = _ejected_cells(ds)
    drift = abs(a.sum() + out - a0.sum()) / a0.sum()    # the metal that left as vapour is booked (flow/vapour.py)
    err = np.abs(ds["balance_error"].values).max()
    print(f"μs = 10^7.5: volume drift {drift:.1e}, energy closure {err:.1e}, "
          f"{ds.attrs['flow_steps']} flow steps, max speed {ds['max_speed'].values.max():.2f} m/s, "
          f"peak T {ds['peak_T'].values.max():.0f} K")
    assert all(np.isfinite(ds[v].values).all() for v in ("state_u", "state_v", "state_w", "state_T"))
    assert a.min() >= -1e-12 and a.max() <= 1 + 1e-12
    assert drift <= 1e-10 and err <= 1e-2
    assert ds.attrs["flow_steps"] > 0


def test_hard_case_falling_droplet_hits_a_molten_plate():
    """A Ti-6Al-4V droplet (D = 40 µm) at 3 m/s in the 4420× lighter gas falls onto a molten plate: 8 µs
    through the impact without NaN, with α1 bounded and the metal volume conserved (issue 3 §4)."""
    from slmflow.flow.plic import volume_fraction_of
    from slmflow.flow.solver import FlowSolver, FlowState, FlowTerms
    from slmflow.flow.melt_flow import flow_properties
    sc = validate_scene({"domain": {"size_um": [96, 96, 120], "cell_um": 4, "substrate_um": 40},
                         "laser": {"power_W": 100, "radius_um": 40, "speed_m_per_s": 1.0},
                         "scan": {"start_um": [40, 48], "length_um": 10}, "physics": {"flow": True},
                         "numerics": {"t_end_us": 1, "checkpoint_every_us": 1}})
    from slmflow.materials import load_material
    mat = load_material("Ti6Al4V")
    h, R = 4e-6, 20e-6
    nz, ny, nx = sc.domain.shape
    z, y, x = ((np.arange(n) + 0.5) * h for n in (nz, ny, nx))
    cz = 40e-6 + R + 8e-6
    plate = lambda X, Y, Z: 40e-6 - Z  # noqa: E731
    drop = lambda X, Y, Z: R - np.sqrt((X - 48.3e-6) ** 2 + (Y - 47.6e-6) ** 2 + (Z - cz) ** 2)  # noqa: E731
    Zc, Yc, Xc = np.meshgrid(z, y, x, indexing="ij")
    f = volume_fraction_of(lambda Z, Y, X: np.maximum(plate(X, Y, Z), drop(X, Y, Z)), 8, z, y, x, h, h, h)
    T = np.full(f.shape, 2300.0)
    solver = FlowSolver(flow_properties(sc, mat), FlowTerms(marangoni=False, recoil=False), h)
    st = FlowState.zeros(f.shape)
    in_drop = drop(Xc, Yc, Zc) > 0
    st.U[0][1:-1][(in_drop[1:] | in_drop[:-1])] = -3.0
    vol0, t = f.sum(), 0.0
    while t < 8e-6 * (1 - 1e-9):
        dt = min(0.5 * solver.stable_dt(st), 8e-6 - t)
        solver.step(st, f, T, dt)
        t += dt
        assert np.isfinite(solver.umax)
    drift = abs(f.sum() - vol0) / vol0
    print(f"falling droplet: {solver.sweeps} VOF steps, max |u| now {solver.umax:.2f} m/s, α1 in "
          f"[{f.min():.1e}, 1{f.max() - 1:+.1e}], volume drift {drift:.1e}")
    assert f.min() >= -1e-12 and f.max() <= 1 + 1e-12
    assert drift <= 1e-10


#: The demo study's base scene (200 W Gaussian, 10 µm cells, absorptivity 0.4), its track shortened to 240 µm
#: and the run to 400 µs.
WIDENING_SHORTER = {"scan": {"length_um": 240}, "numerics": {"t_end_us": 400}}


#: W/D with Marangoni flow over W/D by conduction alone that the test asks for (measured 3.24 / 2.44 = 1.33;
#: the same flow without Marangoni stress gives 2.44, the conduction value, so 1.15 separates the two).
MIN_WIDENING = 1.15


def test_marangoni_widens_the_pool(tmp_path):
    """Issue 3 §5: Ti-6Al-4V's dσ/dT < 0 drives the surface outward from the hot centre, so the flow pool is
    wider and shallower than the conduction pool of the same track. Recoil is off here: at this power the
    surface passes boiling and the recoil-driven depression deepens the pool (W/D 1.6 with it, docs/record.md)."""
    from slmflow.config import read_yaml
    from slmflow.metrics import melt_metrics
    base = read_yaml(ROOT / "config" / "studies" / "demo.yaml")["base"]
    for key, values in WIDENING_SHORTER.items():
        base[key] = dict(base[key], **values)
    out = {}
    for name, physics in (("conduction", {}), ("flow", {"flow": True, "recoil": False})):
        sc = dict(base, physics=dict(base["physics"], **physics))
        out[name] = melt_metrics(read_checkpoint(run_melt(validate_scene(sc), tmp_path / f"{name}.nc", progress=False)))
    c, f = out["conduction"], out["flow"]
    print(f"W×D: conduction {c['width_um']:.0f}×{c['depth_um']:.0f} µm (W/D {c['width_depth_ratio']:.2f}), "
          f"Marangoni flow {f['width_um']:.0f}×{f['depth_um']:.0f} µm (W/D {f['width_depth_ratio']:.2f})")
    assert f["width_depth_ratio"] >= MIN_WIDENING * c["width_depth_ratio"]
    assert f["width_um"] > c["width_um"] and f["depth_um"] < c["depth_um"]


def test_a_cell_joining_the_active_region_starts_at_its_neighbours_pressure():
    """The active box grows and moves with the pool. Its pressure has zero mean over the box, so the gas in
    it sits at some −10⁴ Pa beside a recoil-driven pool; a cell that joins the box must start there, not at
    0, or the next predictor's ∇pⁿ across the old edge drives the gas at 10² m/s (measured on a 5 µm
    μs = 10^7.5 track, which then failed). MeltFlow keeps the pressure extended past the box by its nearest
    box cell; here a molten droplet in balance grows its box by two cells a side and its speed stays at the
    spurious-current level."""
    from slmflow.flow.melt_flow import MeltFlow
    from slmflow.flow.plic import volume_fraction_of
    from slmflow.materials import build_tables, load_material
    from slmflow.thermal import enthalpy_of
    sc = validate_scene({"domain": {"size_um": [120, 120, 120], "cell_um": 4, "substrate_um": 8},
                         "laser": {"power_W": 100, "radius_um": 40, "speed_m_per_s": 1.0},
                         "scan": {"start_um": [40, 48], "length_um": 10},
                         "physics": {"flow": True, "recoil": False, "marangoni": False},
                         "flow": {"gravity_m_per_s2": 0.0}, "numerics": {"t_end_us": 1, "checkpoint_every_us": 1}})
    mat = load_material("Ti6Al4V")
    tb = build_tables(mat)
    h, R, n = 4e-6, 20e-6, 30
    x = (np.arange(n) + 0.5) * h
    c = (60.3e-6, 59.6e-6, 60.2e-6)
    f = volume_fraction_of(lambda X, Y, Z: R - np.sqrt((X - c[0]) ** 2 + (Y - c[1]) ** 2 + (Z - c[2]) ** 2),
                           8, x, x, x, h, h, h)
    T = np.full(f.shape, mat.spec.liquidus_K + 100.0)
    hv = np.empty_like(T)
    enthalpy_of(T, f, tb.h1, tb.rho_c2, tb.T0, tb.dT, hv)
    flow = MeltFlow(sc, mat, tb, f.shape, h)
    small, big = (slice(7, 23),) * 3, (slice(5, 25),) * 3
    for _ in range(6):
        flow.box = small
        flow.step(f, T, hv, 2e-8)
    p, speed = flow.state.p.copy(), flow.solver.umax
    inside = p[small]
    assert np.ptp(inside) > 1e4, "the droplet's Laplace pressure"
    clamp = [np.clip(np.arange(n), s.start, s.stop - 1) for s in small]
    assert np.array_equal(p, p[np.ix_(*clamp)]), "outside the box: the nearest box cell's pressure"
    flow.box = big
    flow.step(f, T, hv, 2e-8)
    print(f"droplet: max speed {speed:.2e} m/s in its box, {flow.solver.umax:.2e} m/s after the box grew")
    assert flow.solver.umax <= 2 * speed
