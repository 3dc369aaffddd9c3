"""The build cycle (issue 31): two overlapping tracks on a bare plate, and two layers of the tiny cycle study
run stage by stage (pack → melt → cleanup → replace → layer → melt → cleanup): the metal budget across the
cycle, the stand-in particles on the part's surface, the second bed resting on them, and the refusals."""

import hashlib

import numpy as np
import pytest
import xarray as xr
from scipy.spatial import cKDTree

from slmflow.config import validate_scene
from slmflow.cycle import layer_scene
from slmflow.diagnostics import METAL_THRESHOLD
from slmflow.errors import InputError
from slmflow.io.particles import read_particles
from slmflow.melt_model import MeltModel
from slmflow.stages.cleanup import run_cleanup
from slmflow.stages.melt import run_melt
from slmflow.stages.powder import run_layer, run_pack
from slmflow.stages.replace import run_replace
from slmflow.study import load_study

from ..conftest import DATA, run_cli

UM = 1e-6


def two_track_scene(hatch_um):
    """Two 180 µm tracks along +x on a bare plate, 20 µs of dwell between them, thermal model only; the beam's
    3 R0 window stays inside the grid."""
    return validate_scene({
        "material": "Ti6Al4V",
        "domain": {"size_um": [420, 320, 120], "cell_um": 10, "substrate_um": 80},
        "laser": {"power_W": 100, "radius_um": 40, "speed_m_per_s": 1.0, "absorptivity": 0.5},
        "scan": {"tracks": 2, "hatch_um": hatch_um, "start_um": [120, 120], "length_um": 180, "dwell_us": 20},
        "physics": {"evaporation": False, "radiation": False, "convection": False},
        "numerics": {"t_end_us": 400, "checkpoint_every_us": 100},
    })


def test_overlapping_tracks_melt_the_seam_twice():
    """Two tracks 75 µm apart, a quarter of the first pool's 100 µm width overlapping: the second track, over
    metal the first one preheated, melts a wider pool, and the seam between the centre lines that the first
    track melted melts again under the second; the energy absorbed over the path (with its dwell) is
    absorptivity × P × the lit time (the Gaussian beyond its 3 R0 window, 4e-9 of P, aside).

    Each track's melted region is the metal above the liquidus while its beam crosses the window
    x = 200–260 µm (past the start transient), so the first track's cooling tail is not counted twice."""
    hatch = 75
    sc = two_track_scene(hatch)
    m = MeltModel(sc)
    path = m.laser.path
    Tl = m.material.spec.liquidus_K
    x, y = m.grid.centres("x"), m.grid.centres("y")
    window = (x > 200 * UM) & (x < 260 * UM)
    peak = [np.full(m.grid.shape, -np.inf), np.full(m.grid.shape, -np.inf)]
    while m.time < sc.t_end_s:
        m.step(min(m.stable_dt(), sc.t_end_s - m.time))
        X, _, on = path.position(m.time)
        if on and X >= 200 * UM:
            track = int(m.time >= path.track_start(1))
            np.maximum(peak[track], m.T, out=peak[track])
    assert m.tally.absorbed == pytest.approx(0.5 * 100 * 2 * path.track_time, rel=1e-8)
    top = 80 // 10 - 1                                  # the plate's top layer of cells
    melted = [(p[top][:, window] >= Tl).any(axis=1) for p in peak]
    W1, W2 = (m.grid.dx * (np.nonzero(mk)[0][-1] - np.nonzero(mk)[0][0] + 1) for mk in melted)
    assert W1 == pytest.approx(4 * hatch * UM / 3, abs=m.grid.dx), "the first pool is 4/3 of the hatch wide"
    assert W2 > W1, (W1, W2)
    seam = (y > 120 * UM) & (y < 195 * UM)
    assert (melted[0] & melted[1] & seam).sum() >= 2, "the seam melts under both tracks"
    assert not (melted[0] & (y > 195 * UM)).any(), "the first track did not reach the second's centre line"


@pytest.fixture(scope="module")
def cycle(tmp_path_factory):
    """The tiny cycle study's case, its two layers run stage by stage; the files by name."""
    d = tmp_path_factory.mktemp("cycle")
    study = load_study(DATA / "tiny_cycle.yaml")
    case = study.cases[0]
    f = {k: d / f"{k}.nc" for k in ("pack", "melt0", "clean0", "repl0", "bed1", "melt1", "clean1", "repl1")}
    run_pack(study.powder, f["pack"], progress=False)
    run_melt(case.scene, f["melt0"], powder=f["pack"], progress=False)
    run_cleanup(f["melt0"], f["clean0"])
    run_replace(f["clean0"], f["repl0"])
    run_layer(study.powder, f["repl0"], f["bed1"], progress=False)
    s1 = layer_scene(case.scene, 1)
    run_melt(s1, f["melt1"], powder=f["bed1"], part=f["clean0"], progress=False)
    run_cleanup(f["melt1"], f["clean1"])
    run_replace(f["clean1"], f["repl1"])
    return study, case, s1, f


def test_layer_scene_grows_the_domain_and_turns_the_scan(cycle):
    study, case, s1, _ = cycle
    L = study.powder.roller.layer_um
    assert s1.domain.size_um[2] == case.scene.domain.size_um[2] + L
    assert s1.domain.powder_layer_um == case.scene.domain.powder_layer_um + L
    assert s1.cycle.layer == 1 and s1.scan.angle_deg == 180.0
    ends0 = case.scene.scan.track_ends_um(40.0)
    ends1 = s1.scan.track_ends_um(40.0)                  # turned by 180° about the pattern's centre
    assert np.allclose(sorted(p for e in ends0 for p in e), sorted(p for e in ends1 for p in e), atol=1e-9)


def test_metal_budget_closes_across_the_cycle(cycle):
    """plate + powder melted in each layer = the part after the last cleanup + everything removed or lost,
    to round-off; and each later melt starts on exactly the part the cleanup left."""
    _, case, _, f = cycle
    with xr.open_dataset(f["melt0"]) as m0, xr.open_dataset(f["melt1"]) as m1, \
            xr.open_dataset(f["clean0"]) as c0, xr.open_dataset(f["clean1"]) as c1:
        V = (10 * UM) ** 3
        plate = m0["alpha1"].shape[1] * m0["alpha1"].shape[2] * 12 * V      # 120 µm of plate at 10 µm cells
        melted = m0.attrs["powder_melted_volume_m3"] + m1.attrs["powder_melted_volume_m3"]
        gone = sum(c.attrs["removed_volume_m3"] + c.attrs["melt_left_volume_m3"] for c in (c0, c1))
        part = c1.attrs["part_volume_m3"]
        assert melted > 0 and m1.attrs["powder_melted_volume_m3"] > 0, "both layers melt powder"
        assert abs(plate + melted - gone - part) / part < 1e-12
        assert m1.attrs["part_volume_in_m3"] == pytest.approx(c0.attrs["part_volume_m3"], rel=1e-14)
        assert abs(c0.attrs["metal_budget_error"]) < 1e-12 and abs(c1.attrs["metal_budget_error"]) < 1e-12


def test_stand_ins_lie_on_the_part_and_the_next_bed_rests_on_them(cycle):
    """Every fixed grid-size particle of the replace stage sits in a cell of the cleaned part (none floating)
    that has an open-gas face neighbour (none inside); the powder the roller spread over them is at rest on
    them: none sinks into the part by more than 1 % of its radius, and the lowest new particles touch it;
    the next melt leaves out exactly the stand-ins."""
    _, _, _, f = cycle
    p, ds = read_particles(f["repl0"])
    n_part = int(ds.attrs["replaced_particles"])
    assert n_part > 0
    with xr.open_dataset(f["clean0"]) as c:
        alpha = c["alpha1"].values
        phi = c["particle_fraction"].values
        shift = float(c.attrs["powder_z_shift_m"])
    dx = 10 * UM
    stand = p.rad == 0.5 * dx
    assert stand.sum() == n_part and p.fixed[stand].all()
    pos = p.pos[stand].copy()
    pos[:, 2] += shift                                   # back in the melt grid's frame
    k, j, i = (np.floor(pos[:, a] / dx).astype(int) for a in (2, 1, 0))
    assert np.all(alpha[k, j, i] >= METAL_THRESHOLD), "a stand-in outside the part"
    gas = np.pad((alpha + phi) < METAL_THRESHOLD, 1, constant_values=False)
    gas[-1] = True                                       # the open top
    K, J, I = k + 1, j + 1, i + 1
    open_nb = (gas[K + 1, J, I] | gas[K - 1, J, I] | gas[K, J + 1, I] | gas[K, J - 1, I] | gas[K, J, I + 1]
               | gas[K, J, I - 1])
    assert open_nb.all(), "a stand-in inside the part"
    bed, bds = read_particles(f["bed1"])
    new = bed.pid > p.pid.max()
    assert new.sum() > 10
    tree = cKDTree(p.pos[stand])
    d, nearest = tree.query(bed.pos[new])
    gap = d - bed.rad[new] - p.rad[stand][nearest]
    assert gap.min() > -0.01 * bed.rad[new].min(), "a new particle sinks into the part"
    assert (gap < 0.01 * bed.rad[new]).sum() >= 3, "the new layer rests on the part"
    assert np.sqrt((bed.vel[new] ** 2).sum(axis=1)).max() < 5e-3, "the new bed is at rest"
    with xr.open_dataset(f["melt1"]) as m1:
        assert int(m1.attrs["part_stand_in_particles"]) == n_part
        assert m1.attrs["part_top_m"] > 120 * UM, "the next layer's pool is measured from the part's top"


def test_layer_fuses_to_the_part_below(cycle):
    """The second layer's pool reaches into the part below it (no lack of fusion between the layers)."""
    from slmflow.metrics import melt_metrics
    _, _, _, f = cycle
    with xr.open_dataset(f["melt1"]) as m1:
        m = melt_metrics(m1)
    assert m["depth_um"] > 0 and m["width_um"] > 0


def _digest(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_bad_cycle_inputs_exit_2_and_leave_the_previous_layer(cycle, tmp_path):
    """A layer stage given a melt checkpoint or a missing previous layer, a melt given the wrong part file or
    none for a later layer: exit 2, one line, nothing written, the previous layer's files unchanged."""
    _, case, s1, f = cycle
    before = {k: _digest(v) for k, v in f.items()}
    study = DATA / "tiny_cycle.yaml"
    out = tmp_path / "bed.nc"
    for args, needle in ((("layer", study, "--in", f["melt0"], "--out", out), "stage = 'melt'"),
                         (("layer", study, "--in", tmp_path / "layer00" / "replace.nc", "--out", out), "no such"),):
        r = run_cli(*args)
        assert r.returncode == 2 and needle in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
        assert not out.exists()
    scene1 = tmp_path / "s1.yaml"
    import yaml
    scene1.write_text(yaml.safe_dump(s1.model_dump(mode="json")))
    melt = tmp_path / "m.nc"
    for extra, needle in ((("--part", f["melt0"]), "expected 'cleanup'"), ((), "--part")):
        r = run_cli("melt", scene1, "--powder", f["bed1"], *extra, "--out", melt)
        assert r.returncode == 2 and needle in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
        assert not melt.exists()
    assert {k: _digest(v) for k, v in f.items()} == before


@pytest.mark.parametrize("scan, needle", [
    ({"tracks": 3, "hatch_um": 60}, "track 3 of 3 leaves the domain"),
    ({"tracks": 2, "hatch_DL": 1.0, "layer_rotation_deg": 90}, "[layer 1]"),
])
def test_a_track_outside_the_domain_is_refused(tmp_path, scan, needle):
    """A hatch that puts a track outside the domain, or a layer rotation that turns one out of it, is refused
    when the study is read (slmflow validate and the pipeline: exit 2, one line)."""
    import yaml
    raw = yaml.safe_load((DATA / "tiny_cycle.yaml").read_text())
    raw["base"]["scan"].update(scan)
    raw["base"]["scan"].pop("hatch_um") if "hatch_DL" in scan else None
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(raw))
    with pytest.raises(InputError):
        load_study(bad)
    r = run_cli("validate", bad)
    assert r.returncode == 2 and needle in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr


def test_part_read_back_as_metal_cooled_or_carried(cycle):
    """The next melt starts on the cleaned part: its α1 in the same cells of the taller grid (gas above), at the
    initial temperature (cycle.part_temperature = ambient) or at the previous melt's final one (carried)."""
    from slmflow.grid import Grid
    from slmflow.io.part import read_part
    _, _, s1, f = cycle
    grid = Grid(*s1.domain.shape, s1.cell_m)
    with xr.open_dataset(f["clean0"]) as c:
        a0, T0 = c["alpha1"].values, c["state_T"].values
    nz = a0.shape[0]
    alpha, T, _ = read_part(f["clean0"], s1, grid)
    assert T is None and np.array_equal(alpha[:nz], a0) and not alpha[nz:].any() and grid.nz > nz
    carried = s1.model_copy(update={"cycle": s1.cycle.model_copy(update={"part_temperature": "carried"})})
    _, T, _ = read_part(f["clean0"], carried, grid)
    assert np.array_equal(T[:nz], T0) and np.all(T[nz:] == s1.environment.initial_K)
    with pytest.raises(InputError, match="x-y cells"):
        read_part(f["clean0"], s1, Grid(grid.nz, grid.ny + 1, grid.nx, grid.dx))
