"""The same scene on LIGGGHTS: the unit/material mapping, refusals before any run, and the tiny preset
run in Debian's LIGGGHTS 3.8.0 (/usr/bin/liggghts): counts, no lost grains, wheel speed, v_theta(r)
falling with r, the steady-state verdict, and `couette analyze` reading the text dump.

Without the binary the run tests are skipped with the reason; with COUETTE_REQUIRE_LIGGGHTS=1 (CI)
a missing binary fails them instead.
"""
import json
import math
import os
import shutil
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.spatial import cKDTree

from inputs import liggghts
from inputs.build import write_run_dir
from inputs.rundir import STAGES, RunDir
from inputs.runner.errors import LammpsError
from inputs.runner.launch import run_stage
from inputs.runner.stage import run_checked_stage
from inputs.scene import FLOW_TYPES, RING_TYPE, WHEEL_TYPE, Scene, load_config

ENGINE = {"run": {"engine": "liggghts"}}
BINARY = shutil.which("liggghts") or ("/usr/bin/liggghts" if Path("/usr/bin/liggghts").exists() else None)


def _scene(**over) -> Scene:
    cfg = {"run": {"engine": "liggghts"}}
    for k, v in over.items():
        cfg.setdefault(k, {}).update(v)
    return Scene(load_config("tiny", overrides=cfg))


# ---------- mapping and refusals: no binary needed ----------

def test_unit_mapping_keeps_the_dimensionless_physics():
    scene = _scene()
    u = liggghts.units(scene)
    v = liggghts.deck_values(scene)
    c = scene.config
    assert u["length_cm"] == 0.46 and u["time_s"] == pytest.approx(scene.paper_seconds_per_sim_time, rel=1e-15)
    m_small_sim = c["grains"]["density"] * math.pi / 4 * scene.d_small ** 2
    m_small_cgs = v["density"] * math.pi / 4 * v["d_small"] ** 2  # LIGGGHTS 2D: m = pi r^2 rho
    kn_cgs = v["m_kn"][0]
    # kn dt^2 / m, dt / t_c, wheel speed in d per contact time, kt / kn, friction: the same numbers
    assert kn_cgs * v["dt"] ** 2 / m_small_cgs == pytest.approx(c["contact"]["kn"] * scene.dt ** 2 / m_small_sim, rel=1e-12)
    t_c_cgs = math.pi / math.sqrt(kn_cgs / (m_small_cgs / 2) * (1 - math.log(0.5) ** 2 / (math.pi ** 2 + math.log(0.5) ** 2)))
    assert v["dt"] / t_c_cgs == pytest.approx(c["time"]["dt_over_tc"], rel=1e-12)
    assert v["wheel_speed"] * t_c_cgs / u["length_cm"] == pytest.approx(
        c["drive"]["wheel_speed"] * scene.contact_time, rel=1e-12)
    assert v["m_kt"][0] / v["m_kn"][0] == pytest.approx(c["contact"]["kt_over_kn"])
    assert set(v["m_friction"]) == {c["contact"]["friction"]}
    # same integer steps; one engine second is one paper second, so frame_dt is the LAMMPS run's
    assert v["frame_every"] == scene.frame_every and v["production_steps"] == scene.production_steps
    assert v["frame_every"] * v["dt"] == pytest.approx(scene.frame_dt, rel=1e-12)
    assert v["wheel_speed"] / u["length_cm"] * u["time_s"] == pytest.approx(c["drive"]["wheel_speed"], rel=1e-12)
    assert 2 * math.pi * c["geometry"]["wheel_radius"] / (v["wheel_period"]) == pytest.approx(scene.paper_v0, rel=1e-12)
    meta = liggghts.run_metadata(scene)
    assert meta["frame_dt"] == scene.frame_dt and meta["diameter"] == 0.46
    assert meta["wheel_radius"] == pytest.approx(c["geometry"]["wheel_radius"] * 0.46)
    assert meta["trajectory"] == "traj.dump" and meta["paper_seconds_per_engine_second"] == 1.0


@pytest.mark.parametrize("pair_style", ["granular", "classic"])
def test_every_pair_gets_the_restitution_lammps_gives_it(pair_style):
    scene = _scene(contact={"pair_style": pair_style})
    mats = liggghts.pair_matrices(scene)
    m = liggghts._type_masses(scene)
    e = scene.config["contact"]["restitution"]
    for i in range(4):
        for j in range(4):
            m_eff = m[i] * m[j] / (m[i] + m[j])
            eta = m_eff * mats["gamman"][i][j]  # LIGGGHTS hooke/stiffness: F_damp = -m_eff gamman v_n
            if pair_style == "classic":  # gran/hooke/history: eta = m_eff gamma_n for every pair
                assert eta == pytest.approx(m_eff * scene.normal_damping_classic, rel=1e-14)
                continue
            zeta = eta / (2 * math.sqrt(mats["kn"][i][j] * m_eff))
            assert math.exp(-math.pi * zeta / math.sqrt(1 - zeta ** 2)) == pytest.approx(e, rel=1e-12), (i, j)
    assert mats["gammat"] == [[0.0] * 4] * 4  # LAMMPS: tangential linear_history kt 0 mu


def test_hertz_is_refused_before_any_run(tmp_path):
    with pytest.raises(liggghts.LiggghtsError, match=r"contact\.model = 'hertz'.*hooke"):
        _scene(contact={"model": "hertz", "kn": 1e5})  # validate: at load time, before any deck
    lammps_hertz = load_config("tiny", overrides={"contact": {"model": "hertz", "kn": 1e5}})
    lammps_hertz["run"]["engine"] = "liggghts"  # changed after validation: write_run_dir validates again
    with pytest.raises(liggghts.LiggghtsError, match=r"contact\.model = 'hertz'.*hooke"):
        write_run_dir(Scene(lammps_hertz), tmp_path / "run")
    assert not list((tmp_path / "run").glob("in.*.lmp"))


def test_more_than_one_rank_is_refused_before_any_run(tmp_path):
    with pytest.raises(liggghts.LiggghtsError, match=r"run\.ranks = 2"):
        _scene(run={"ranks": 2})
    scene = _scene()
    scene.config["run"]["ranks"] = 2  # what `couette render --ranks 2` does after loading
    with pytest.raises(liggghts.LiggghtsError, match=r"run\.ranks = 2"):
        write_run_dir(scene, tmp_path / "run")
    assert not list((tmp_path / "run").glob("in.*.lmp"))


def test_only_checked_values_reach_a_deck():
    with pytest.raises(ValueError, match="not finite"):
        liggghts._checked({"m_kn": (1.0, float("nan"))})
    with pytest.raises(ValueError, match="pair_model"):
        liggghts._checked({"pair_model": "hooke\nshell rm -rf x"})
    with pytest.raises(ValueError, match="kn = '1e4'"):
        liggghts._checked({"kn": "1e4"})
    with pytest.raises(ValueError, match="neither"):
        liggghts._checked({"kn": [1.0]})
    decks = liggghts.render_decks(_scene())
    assert set(decks) == set(STAGES)
    assert "{{" not in "".join(decks.values())
    for text in decks.values():
        assert "units           cgs" in text and "communicate     single vel yes" in text and "newton          off" in text
        assert "pair_style      gran model hooke/stiffness tangential history tangential_damping off" in text
        assert "fix             plane all enforce2d" in text
    assert 'format "%d %d %.15g %.15g %.15g"' in decks["produce"]


def test_insertion_is_seeded_exact_and_non_overlapping():
    scene = _scene()
    xy, types = liggghts.insertion(scene)
    xy2, types2 = liggghts.insertion(scene)
    assert np.array_equal(xy, xy2) and np.array_equal(types, types2)
    assert len(xy) == scene.n_atoms
    assert (types == 1).sum() == scene.n_small and (types == 2).sum() == scene.n_large
    assert (types == WHEEL_TYPE).sum() == scene.n_wheel and (types == RING_TYPE).sum() == scene.n_ring
    flow = np.isin(types, FLOW_TYPES)
    gap = scene.config["protocol"]["grow_from"] * scene.d_large
    dist, _ = cKDTree(xy[flow]).query(xy[flow], k=2)
    assert dist[:, 1].min() >= gap
    R = np.hypot(*xy[flow].T)
    assert R.min() >= scene.config["geometry"]["wheel_radius"] and R.max() <= scene.config["geometry"]["ring_radius"]
    other = liggghts.insertion(_scene(protocol={"seed": 7}))[0]
    assert not np.array_equal(other, xy)


# ---------- the tiny preset in LIGGGHTS ----------

def _need_binary():
    if BINARY is None:
        reason = ("LIGGGHTS binary /usr/bin/liggghts not found (install Debian's: apt-get install liggghts); "
                  "the tiny-preset LIGGGHTS run is not tested")
        if os.environ.get("COUETTE_REQUIRE_LIGGGHTS") == "1":
            pytest.fail(reason + " -- and COUETTE_REQUIRE_LIGGGHTS=1 says it must be")
        pytest.skip(reason)


@pytest.fixture(scope="module")
def lig_run(tmp_path_factory) -> Path:
    _need_binary()
    out = tmp_path_factory.mktemp("tiny_liggghts")
    scene = _scene()
    write_run_dir(scene, out)
    for stage in STAGES:  # produce: final step, no grain lost, then traj.partial.dump -> traj.dump
        RunDir(out).write_timing(stage, run_checked_stage(scene, out, stage, echo=False))
    assert not (out / "traj.partial.dump").exists()
    return out


def _frames(run_dir):
    """(types, positions frames x atoms x 2 in d) from the text dump, atoms sorted by id."""
    text = (run_dir / "traj.dump").read_text().split("ITEM: TIMESTEP\n")[1:]
    frames, steps = [], []
    for block in text:
        lines = block.splitlines()
        steps.append(int(lines[0]))
        n = int(lines[2])
        a = np.array([l.split() for l in lines[8:8 + n]], dtype=float)
        frames.append(a[np.argsort(a[:, 0])])
    a = np.stack(frames)
    return a[0, :, 1].astype(int), a[:, :, 2:4] / liggghts.LENGTH_UNIT_CM, np.array(steps)


@pytest.mark.lammps
def test_counts_frames_and_no_grain_lost(lig_run):
    scene = Scene(load_config("tiny", overrides=ENGINE))
    types, pos, steps = _frames(lig_run)
    assert len(types) == scene.n_atoms
    assert (types == 1).sum() == scene.n_small == 3 * (types == 2).sum()
    assert (types == WHEEL_TYPE).sum() == scene.n_wheel and (types == RING_TYPE).sum() == scene.n_ring
    assert list(steps) == list(range(0, scene.production_steps + 1, scene.frame_every))
    flow = np.isin(types, FLOW_TYPES)
    R = np.hypot(pos[:, flow, 0], pos[:, flow, 1])
    assert np.isfinite(R).all()
    assert R.min() > scene.wheel_tooth_radius + 0.5 and R.max() < scene.ring_tooth_radius - 0.5
    assert not (lig_run / "traj.partial.dump").exists()


@pytest.mark.lammps
def test_prepared_packing(lig_run):
    scene = Scene(load_config("tiny", overrides=ENGINE))
    lines = (lig_run / "system.data").read_text().split("Atoms")[1].strip().splitlines()[:scene.n_atoms]
    a = np.array([l.split()[:7] for l in lines], dtype=float)
    types, d, xy = a[:, 1].astype(int), a[:, 2] / 0.46, a[:, 4:6] / 0.46
    flow = np.isin(types, FLOW_TYPES)
    assert abs(np.sum(np.pi / 4 * d[flow] ** 2) / scene.annulus_area - scene.config["grains"]["area_fraction"]) < 0.005
    pairs = cKDTree(xy).query_pairs(1.2, output_type="ndarray")
    pairs = pairs[~(~flow[pairs[:, 0]] & ~flow[pairs[:, 1]])]
    overlap = 0.5 * (d[pairs[:, 0]] + d[pairs[:, 1]]) - np.linalg.norm(xy[pairs[:, 0]] - xy[pairs[:, 1]], axis=1)
    assert overlap.max() < 0.08 and overlap[overlap > 0].mean() < 0.025  # the LAMMPS bounds (tests/test_tiny_run.py)
    assert (overlap > 0).sum() > flow.sum()
    # the prepare stage's own packing check reads the cm data file in d too
    rec = RunDir(lig_run).timing("prepare")["packing"]
    assert rec["area_fraction"] == pytest.approx(np.sum(np.pi / 4 * d[flow] ** 2) / scene.annulus_area, rel=1e-9)
    assert rec["overlap_max"] == pytest.approx(overlap.max(), rel=1e-9)


@pytest.mark.lammps
def test_wheel_turns_at_the_set_speed_and_ring_is_fixed(lig_run):
    scene = Scene(load_config("tiny", overrides=ENGINE))
    types, pos, _ = _frames(lig_run)
    theta = np.unwrap(np.arctan2(pos[..., 1], pos[..., 0]), axis=0)
    omega = np.diff(theta[:, types == WHEEL_TYPE], axis=0) / scene.frame_dt  # rad per paper (= engine) second
    expected = scene.paper_v0 / scene.config["geometry"]["wheel_radius"]
    assert omega.mean() == pytest.approx(expected, rel=1e-4) and omega.std() < 1e-3 * expected
    meta = yaml.safe_load((lig_run / "run.yaml").read_text())
    assert omega.mean() * scene.config["geometry"]["wheel_radius"] == pytest.approx(meta["wheel_speed_d_per_s"], rel=1e-4)
    assert np.abs(np.diff(theta[:, types == RING_TYPE], axis=0)).max() < 1e-9


@pytest.mark.lammps
def test_grains_are_dragged_and_slow_down_with_r(lig_run):
    scene = Scene(load_config("tiny", overrides=ENGINE))
    types, pos, _ = _frames(lig_run)
    p = pos[:, np.isin(types, FLOW_TYPES)]
    R = np.hypot(p[..., 0], p[..., 1])
    v = np.diff(np.unwrap(np.arctan2(p[..., 1], p[..., 0]), axis=0), axis=0) * R[:-1] / scene.frame_dt
    r = R[:-1] - scene.config["geometry"]["wheel_radius"]
    means = [v[(r >= lo) & (r < lo + 1)].mean() for lo in range(4)]
    assert all(a > b for a, b in zip(means, means[1:])), means
    assert 0.2 * scene.paper_v0 < means[0] < scene.paper_v0


@pytest.mark.lammps
def test_steady_state_verdict_and_pressure_in_sim_units(lig_run):
    scene = Scene(load_config("tiny", overrides=ENGINE))
    record = json.loads((lig_run / "timing.shear.json").read_text())
    verdict = record["steady_state"]
    assert verdict["steady"] and scene.shear_min_steps <= verdict["step"] <= scene.shear_max_steps
    rows = np.loadtxt(lig_run / "torque_shear.dat")
    assert rows[-1, 0] == verdict["step"] and rows[-1, 1] < 0  # the grains resist the wheel
    tol = scene.config["protocol"]["steady_tolerance"]
    assert abs(rows[-1, 1] - rows[-2, 1]) < tol * abs(rows[-1, 1])
    # pressure printed in sim units (force per d): the same order as LAMMPS's tiny run (~60 at kn = 1e4)
    assert 10 < verdict["pressure"] < 300
    assert 0 < record["inertial_number_wheel"] < scene.config["drive"]["max_inertial_number"]


@pytest.mark.lammps
def test_couette_analyze_reads_the_dump(lig_run, tmp_path):
    from postproc import io as pio
    from postproc.cli import main

    out = tmp_path / "analysis"
    assert main(["analyze", "--config", str(lig_run / "run.yaml"), "--n-boot", "20", "--out", str(out)]) == 0
    import pandas as pd

    prof = pd.read_csv(out / "profile.csv")
    assert prof["v_theta"].iloc[0] > prof["v_theta"].iloc[3] > 0  # d per paper second, falling with r
    assert prof["v_theta"].iloc[0] < Scene(load_config("tiny", overrides=ENGINE)).paper_v0
    diff = pd.read_csv(out / "diffusivity.csv")
    assert (diff["D_rr"].iloc[:4] > 0).all()
    # the MDAnalysis reader (box lower corner undone) gives the same tracks as the fast parser
    meta = yaml.safe_load((lig_run / "run.yaml").read_text())
    geo = dict(center=meta["center"], wheel_radius=meta["wheel_radius"], frame_dt=meta["frame_dt"],
               diameter=meta["diameter"], types=meta["flow_types"])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fast = pio.read_tracks(str(lig_run / "traj.dump"), **geo)
        mda = pio.read_tracks(str(lig_run / "traj.dump"), engine="mdanalysis", **geo)
    scene = Scene(load_config("tiny", overrides=ENGINE))
    assert np.allclose(fast.r, mda.r, atol=1e-5) and fast.r.shape == (scene.production_frames + 1, scene.n_flow)


@pytest.mark.lammps
def test_a_liggghts_error_fails_the_stage_with_its_own_line(tmp_path):
    _need_binary()
    scene = _scene()
    write_run_dir(scene, tmp_path)
    deck = tmp_path / "in.prepare.lmp"
    deck.write_text(deck.read_text().replace("pair_coeff      * *", "pair_coeff      9 9", 1))
    with pytest.raises(LammpsError, match=r"prepare failed \(exit 1\).*ERROR: Numeric index is out of bounds"):
        run_stage(tmp_path, "prepare", echo=False, engine="liggghts")


@pytest.mark.lammps
def test_contact_forces_dumped_and_consistent_with_pressure(lig_run):
    scene = Scene(load_config("tiny", overrides=ENGINE))
    meta = yaml.safe_load((lig_run / "run.yaml").read_text())
    cols = meta["contacts_columns"]
    assert cols[:2] == ["x1", "y1"] and meta["contacts_units"]["length"] == "cm"
    types, _, _ = _frames(lig_run)
    type_of = dict(zip(range(1, len(types) + 1), types))
    blocks = (lig_run / "contacts.dump").read_text().split("ITEM: TIMESTEP\n")[1:]
    steps, virial = [], []
    area = scene.annulus_area * 0.46 ** 2
    f0 = meta["contacts_units"]["force_per_sim_unit"]
    for block in blocks:
        lines = block.splitlines()
        steps.append(int(lines[0]))
        n = int(lines[2])
        a = np.array([l.split() for l in lines[8:8 + n]], dtype=float).reshape(n, len(cols))
        col = {c: a[:, k] for k, c in enumerate(cols)}
        dx, dy = col["x1"] - col["x2"], col["y1"] - col["y2"]
        assert (np.hypot(dx, dy) / 0.46 < 1.1).all()  # touching pairs only
        flow_i = np.isin([type_of[int(i)] for i in col["id1"]], FLOW_TYPES)
        flow_j = np.isin([type_of[int(j)] for j in col["id2"]], FLOW_TYPES)
        w = 0.5 * flow_i + 0.5 * flow_j  # stress/atom gives each flowing atom half of its pair virial
        # P (sim units, force per d) = sum f.r / (2 A), in cgs divided by the unit force per unit length
        virial.append(np.sum(w * (col["fx"] * dx + col["fy"] * dy)) / (2 * area) / (f0 / 0.46))
    assert steps == list(range(0, scene.production_steps + 1, scene.contact_every))
    pressures = np.loadtxt(lig_run / "torque_produce.dat")[:, 2]
    assert np.mean(virial) == pytest.approx(pressures.mean(), rel=0.25)
