"""Powder particles in the melt grid (issue 30, paper §2.2–2.3): the voxelised fictitious domain, particles
heated through as metal of the energy equation, melted into the melt at the criterion with volume and
energy closed, and the stage's particle record."""

import math

import numpy as np
import pytest
import xarray as xr

from slmflow.config import validate_scene
from slmflow.coupling.resolved import MELTED, OUTSIDE, POWDER, VOXEL_SUBSAMPLES, voxelise
from slmflow.dem.engine import Particles
from slmflow.io.particles import write_particles
from slmflow.melt_model import MeltModel
from slmflow.stages.melt import run_melt

from ..conftest import run_cli

UM = 1e-6
RHO = 4420.0      # Ti-6Al-4V


def one_particle_scene(**physics):
    """A 36 µm particle (9 cells of 4 µm) on a plate under a beam that crawls (0.001 m/s: stationary over the
    run), the whole particle inside the beam."""
    return {
        "material": "Ti6Al4V",
        "domain": {"size_um": [120, 120, 100], "cell_um": 4, "substrate_um": 40},
        "laser": {"power_W": 60, "radius_um": 30, "distribution": "gaussian", "speed_m_per_s": 0.001,
                  "absorptivity": 0.5},
        "scan": {"start_um": [60, 60], "length_um": 1},
        "physics": {"evaporation": False, "radiation": False, "convection": False, "powder": True, **physics},
        "numerics": {"t_end_us": 60, "checkpoint_every_us": 20},
    }


def one_particle(z_gap_um=0.0):
    r = 18 * UM
    return Particles.create([[60 * UM, 60 * UM, (40 + 18 + z_gap_um) * UM]], [r], RHO)


def test_voxelised_sphere_volume_within_half_a_percent():
    """D = 9Δx at random centres: |V_vox / (4/3 π r³) − 1| ≤ 0.5 % (issue 30 §1); also D = 6 and 12 Δx."""
    rng = np.random.default_rng(7)
    dx, n = 1.0, 40
    for D, tol in ((9, 5e-3), (6, 5e-3), (12, 5e-3)):
        r = D / 2
        pos = 20 + rng.random((50, 3))
        off, cells, fr = voxelise(pos, np.full(50, r), np.arange(50), dx, n, n, n, VOXEL_SUBSAMPLES)
        vol = np.add.reduceat(fr, off[:-1]) * dx ** 3
        err = vol / (4 / 3 * math.pi * r ** 3) - 1
        assert np.abs(err).max() <= tol, (D, np.abs(err).max())
        assert np.all(fr > 0) and np.all(fr <= 1)


def test_particles_trimmed_to_the_room_the_plate_leaves():
    """A particle sunk 2 µm into the plate: α1 + φ_p ≤ 1 everywhere, the trimmed volume is the cap below the
    plate's top (within the voxelisation's accuracy)."""
    m = MeltModel(validate_scene(one_particle_scene()), particles=one_particle(z_gap_um=-2.0))
    assert (m.alpha + m.particle_fraction).max() <= 1 + 1e-12
    h, r = 2 * UM, 18 * UM
    cap = math.pi * h ** 2 * (3 * r - h) / 3
    assert m.powder.trimmed_volume == pytest.approx(cap, rel=0.05)


def test_particle_heats_through_and_melts_with_volume_and_energy_closed():
    """Under a stationary beam the particle heats through (its own temperature field, hot on top), melts at
    the paper's criterion and joins the melt: metal volume (α1 + φ_p) and energy closed to round-off."""
    m = MeltModel(validate_scene(one_particle_scene()), particles=one_particle(z_gap_um=0.01))
    V0 = m.metal_volume()
    E0 = m.stored_energy()
    cells = m.powder.cells
    spread = 0.0
    while m.powder.state[0] == POWDER and m.time < 60e-6:
        m.step(m.stable_dt())
        if m.powder.state[0] == POWDER:
            Tp = m.T.reshape(-1)[cells]
            spread = max(spread, Tp.max() - Tp.min())
    assert m.powder.state[0] == MELTED, "the particle must melt under 30 W within 60 µs"
    assert spread > 100.0, f"a resolved temperature field: top and bottom of the particle differ ({spread:.0f} K)"
    assert m.particle_fraction.max() == 0.0 and m.tally.powder_melted_volume > 0
    assert m.metal_volume() == pytest.approx(V0, rel=1e-13)
    assert m.alpha.max() <= 1 + 1e-12
    stored = m.stored_energy() - E0
    assert stored == pytest.approx(m.tally.absorbed, rel=1e-12), "laser energy = stored energy (no losses)"
    # at the step it melted, its cells' fractions moved into α1 at unchanged α' and enthalpy
    assert m.powder.melt_time[0] < m.time


def test_conversion_leaves_metal_and_enthalpy_unchanged():
    """The conversion itself (steps 2–3): α' = α1 + φ_p and the enthalpy are the same before and after, cell
    by cell, to round-off."""
    m = MeltModel(validate_scene(one_particle_scene()), particles=one_particle(z_gap_um=0.01))
    top = m.powder.cells[np.argmax(m.powder.fracs)]
    m.T.reshape(-1)[top] = m.material.spec.liquidus_K + 10.0
    m.enthalpy[:] = m.conduction.enthalpy(m.T)
    m.state_changed()
    a0, h0 = m.metal.copy(), m.enthalpy.copy()
    particles = m.operators[0]
    assert particles.name == "particles"
    particles.apply(m.state, 1e-9)
    particles.sync(m.state)
    assert m.powder.state[0] == MELTED
    assert np.abs(m.metal - a0).max() <= 1e-15 and np.array_equal(m.enthalpy, h0)


def test_solidus_volume_fraction_criterion():
    """The second criterion melts the particle once that share of its volume is above the solidus: later for a
    larger share, and with the share recorded."""
    times = {}
    for share in (0.3, 0.9):
        d = one_particle_scene()
        d["powder"] = {"melting": {"criterion": "solidus_volume_fraction", "solidus_volume_fraction": share}}
        m = MeltModel(validate_scene(d), particles=one_particle(z_gap_um=0.01))
        while m.powder.state[0] == POWDER and m.time < 60e-6:
            m.step(m.stable_dt())
        times[share] = m.powder.melt_time[0]
        assert m.powder.solidus_fraction_peak[0] >= share
    assert times[0.3] < times[0.9] < 60e-6


def test_laser_energy_audit_through_powder():
    """Beer–Lambert down the columns through powder and plate: absorbed = absorptivity × P within 0.5 %."""
    m = MeltModel(validate_scene(one_particle_scene()), particles=one_particle(z_gap_um=0.01))
    m.step(m.stable_dt())
    assert m.last_power == pytest.approx(0.5 * 60, rel=5e-3)


@pytest.fixture
def bed(tmp_path):
    """Three particles: one under the beam, one partly outside the grid (carried through), one cold."""
    r = 18 * UM
    p = Particles.create([[60 * UM, 60 * UM, 58.01 * UM], [110 * UM, 60 * UM, 58.01 * UM], [20 * UM, 100 * UM, 58.01 * UM]],
                         [r, r, r], RHO)
    path = tmp_path / "bed.nc"
    write_particles(p, path, "pack", "{}", 40 * UM)
    return path


def test_stage_records_particles_and_carries_the_outside_ones(bed, tmp_path):
    out = tmp_path / "melt.nc"
    run_melt(validate_scene(one_particle_scene()), out, powder=bed, progress=False)
    with xr.open_dataset(out) as ds:
        st = ds["particle_state"].values
        assert list(st) == [MELTED, OUTSIDE, POWDER]
        assert ds["px"].values[1] == pytest.approx(110 * UM) and ds.attrs["particles_melted"] == 1
        assert "particle_fraction_snap" in ds and ds.sizes["time"] == 4
        snap = ds["particle_state_snap"].values
        assert snap.shape == (4, 3) and list(snap[0]) == [POWDER, OUTSIDE, POWDER] and list(snap[-1]) == list(st)
        assert abs(ds["balance_error"].values[-1]) < 1e-12


def test_stage_resumes_powder_run_bit_for_bit(bed, tmp_path):
    sc = validate_scene(one_particle_scene())
    a, b = tmp_path / "a.nc", tmp_path / "b.nc"
    run_melt(sc, a, powder=bed, progress=False)
    with pytest.raises(KeyboardInterrupt):
        run_melt(sc, b, powder=bed, progress=False, halt_after=1)
    run_melt(sc, b, powder=bed, progress=False)
    with xr.open_dataset(a) as da, xr.open_dataset(b) as db:
        for k in ("state_T", "state_h", "alpha1", "particle_fraction", "particle_state", "particle_melt_time"):
            assert np.array_equal(da[k].values, db[k].values, equal_nan=True), k


def test_powder_inputs_refused_with_one_line(bed, tmp_path):
    import yaml
    sc = tmp_path / "s.yaml"
    sc.write_text(yaml.safe_dump(one_particle_scene()))
    r = run_cli("melt", sc, "--out", tmp_path / "m.nc")
    assert r.returncode == 2 and "--powder" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    bare = one_particle_scene()
    bare["physics"]["powder"] = False
    sc.write_text(yaml.safe_dump(bare))
    r = run_cli("melt", sc, "--powder", bed, "--out", tmp_path / "m.nc")
    assert r.returncode == 2 and "physics.powder" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "m.nc").exists()


@pytest.mark.slow
def test_stage_resumes_a_moving_powder_run(bed, tmp_path):
    """The melt stage with moving powder (flow, physics.particle_motion) writes its motion state in the
    restart file and resumes from it: the killed and resumed run ends equal to the uninterrupted one (fields,
    particle states and positions), and melt.nc carries where the particles went."""
    sc = validate_scene(one_particle_scene(flow=True, particle_motion=True))
    a, b = tmp_path / "a.nc", tmp_path / "b.nc"
    run_melt(sc, a, powder=bed, progress=False)
    with pytest.raises(KeyboardInterrupt):
        run_melt(sc, b, powder=bed, progress=False, halt_after=2)
    run_melt(sc, b, powder=bed, progress=False)
    with xr.open_dataset(a) as da, xr.open_dataset(b) as db:
        for k in ("state_T", "state_h", "alpha1", "particle_fraction", "particle_state", "px", "pz",
                  "particle_motion_state"):
            assert np.array_equal(da[k].values, db[k].values, equal_nan=True), k
        assert int(da.attrs["particle_dem_steps"]) > 0
