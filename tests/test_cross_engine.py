"""The second engine in the workflow and the report: postproc.cross_engine on synthetic tables with known z,
the `cross_engine` config key in Snakemake dry runs (no engine runs), and the report's section."""
import argparse
import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from postproc import bin_comparison, loop_throughput, report, run_bins, run_scenes
from postproc import cross_engine as xe

REPO = Path(__file__).resolve().parents[1]
Z95 = 1.959964

# synthetic truth: 5 common bins of 1 d; LIGGGHTS = LAMMPS + z * sqrt(err_a^2 + err_b^2), errors 3 and 4 -> sigma 5
R_LO = np.arange(5.0)
Z = {"v": np.array([0.5, -1.5, 2.5, 0.0, -0.9]),
     "Drr": np.array([0.98, -0.999, 0.2, 3.0, -2.2]),  # the last bin has no D in the LIGGGHTS run: 4 bins compared
     "Dtt": np.array([-0.3, 1.2, -1.9, 2.01, 0.7])}
ERR = {"v": (0.03, 0.04), "Drr": (3e-4, 4e-4), "Dtt": (6e-4, 8e-4)}  # 1 sigma, LAMMPS and LIGGGHTS
VALUE = {"v": np.array([1.0, 0.5, 0.25, 0.12, 0.06]), "Drr": np.array([8, 6, 4, 3, 2]) * 1e-3,
         "Dtt": np.array([16, 12, 8, 6, 4]) * 1e-3}
SIGMA = {q: float(np.hypot(*ERR[q])) for q in ERR}
SCENE = {"geometry": {"wheel_radius": 8.0, "ring_radius": 14.0}, "drive": {"wheel_speed": 0.1},
         "run": {"engine": "lammps", "ranks": 2}}
# (loop s, steps, atoms) per stage; LIGGGHTS adds its 0-step 'run 0' loops and a ', finish time ...' tail
LOOPS = {"lammps": {"prepare": [(2.0, 1000, 100)], "shear": [(3.0, 2000, 100), (1.0, 500, 100)],
                    "produce": [(4.0, 2500, 100)]},
         "liggghts": {"prepare": [(5.0, 1000, 100)], "shear": [(5e-7, 0, 100), (10.0, 3000, 100)],
                      "produce": [(5e-7, 0, 100), (5.0, 2500, 100)]}}


def _values(engine, q):
    a = VALUE[q]
    return a if engine == "lammps" else a + Z[q] * SIGMA[q]


def fake_run(path: Path, engine: str, scene=None) -> Path:
    """A run directory with what the comparison reads: analysis/{profile,diffusivity}.csv, log.*.lammps, scene.json;
    plus run.yaml so that `couette report` accepts it as a run."""
    k = 0 if engine == "lammps" else 1
    a = path / "analysis"
    a.mkdir(parents=True)
    n_prof = 6 if engine == "liggghts" else 5  # an extra outer bin only LIGGGHTS has: not compared
    r_lo = np.arange(float(n_prof))
    v = np.r_[_values(engine, "v"), 0.03][:n_prof]
    prof = pd.DataFrame({"r_lo": r_lo, "r_hi": r_lo + 1, "r_mid": r_lo + 0.5, "n": 40, "v_theta": v,
                         "v_theta_err": ERR["v"][k], "shear_rate": np.r_[-np.diff(v), v[-1]], "resolvable": True,
                         "r_mean": r_lo + 0.5, "n_samples": 400, "omega": v / 9.0, "shear_rate_polar": 0.1,
                         "v_min_resolvable": 1e-4, "v_max_resolvable": 0.1})
    prof.to_csv(a / "profile.csv", index=False)
    n_d = 4 if engine == "liggghts" else 5
    d = pd.DataFrame({"r_lo": R_LO[:n_d], "r_hi": R_LO[:n_d] + 1, "n": 40, "shear_rate": prof["shear_rate"][:n_d]})
    for q, col in (("Drr", "D_rr"), ("Dtt", "D_tt")):
        d[col] = _values(engine, q)[:n_d]
        d[f"{col}_lo"] = d[col] - Z95 * ERR[q][k]
        d[f"{col}_hi"] = d[col] + Z95 * ERR[q][k]
    d["D_rt"], d["D_rt_lo"], d["D_rt_hi"] = -1e-4, -2e-4, 0.0
    d.to_csv(a / "diffusivity.csv", index=False)
    for stage, loops in LOOPS[engine].items():
        tail = ", finish time Sun Dec 13 15:21:30 2026" if engine == "liggghts" else ""
        (path / f"log.{stage}.lammps").write_text(
            "LAMMPS (2 Aug 2023)\nStep Time Atoms\n0 0 100\n"
            + "".join(f"Loop time of {t} on 1 procs for {n} steps with {at} atoms{tail}\n\nPerformance: x\n"
                      for t, n, at in loops))
    cfg = json.loads(json.dumps(scene or SCENE))
    cfg["run"] = {"engine": engine, "ranks": 2 if engine == "lammps" else 1}
    (path / "scene.json").write_text(json.dumps({"config": cfg, "derived": {}}))
    (path / "run.yaml").write_text("trajectory: traj.dcd\ncenter: [0.0, 0.0]\nwheel_radius: 8.0\nframe_dt: 1.0\n"
                                   + ("engine: liggghts\n" if engine == "liggghts" else ""))
    return path


@pytest.fixture
def pair(tmp_path):
    return (fake_run(tmp_path / "results" / "tiny", "lammps"),
            fake_run(tmp_path / "results" / "tiny-liggghts", "liggghts"))


# -- the comparison module, numbers ----------------------------------------------------------------------


def test_load_gives_one_sigma_errors_per_bin(pair):
    lam = run_bins.load(pair[0])
    assert list(lam.index) == list(R_LO) and list(lam.r_hi) == list(R_LO + 1)
    np.testing.assert_allclose(lam["v"], VALUE["v"])
    np.testing.assert_allclose(lam["v_err"], ERR["v"][0])
    np.testing.assert_allclose(lam["Drr_err"], ERR["Drr"][0], rtol=1e-9)  # 95% CI half-width / 1.96
    np.testing.assert_allclose(lam["Dtt_err"], ERR["Dtt"][0], rtol=1e-9)
    lig = run_bins.load(pair[1])
    assert len(lig) == 6 and np.isnan(lig.loc[4.0, "Drr"]) and np.isfinite(lig.loc[4.0, "v"])


def test_z_per_bin_and_summary_are_the_known_ones(pair):
    t = bin_comparison.compare(run_bins.load(pair[0]), run_bins.load(pair[1]))
    assert list(t.r_lo) == list(R_LO)  # the bins both runs have; LIGGGHTS's extra outer bin is left out
    for q in Z:
        expect, sigma = Z[q].copy(), np.full(5, SIGMA[q])
        if q != "v":
            expect[4] = sigma[4] = np.nan  # no D there in the LIGGGHTS run
        np.testing.assert_allclose(t[f"{q}_sigma"], sigma, rtol=1e-9)
        np.testing.assert_allclose(t[f"{q}_z"], expect, rtol=1e-7, atol=1e-9)
        np.testing.assert_allclose(t[f"{q}_lammps"], VALUE[q])
    s = bin_comparison.summary(t)
    assert s["v"] == {"bins": 5, "within_1sigma": 3, "within_2sigma": 4, "max_abs_z": pytest.approx(2.5),
                      "mean_z2": pytest.approx(np.mean(Z["v"] ** 2))}
    # |z| = 0.98, 0.999, 0.2, 3 (the last bin's -2.2 has no LIGGGHTS D): 3 is outside 2 sigma
    assert s["Drr"] == {"bins": 4, "within_1sigma": 3, "within_2sigma": 3, "max_abs_z": pytest.approx(3.0),
                        "mean_z2": pytest.approx(np.mean(Z["Drr"][:4] ** 2))}
    assert (s["Dtt"]["bins"], s["Dtt"]["within_1sigma"], s["Dtt"]["within_2sigma"]) == (4, 1, 3)
    assert s["Dtt"]["max_abs_z"] == pytest.approx(2.01)


def test_throughput_from_loop_time_lines(pair):
    lam, lig = loop_throughput.throughput(pair[0]), loop_throughput.throughput(pair[1])
    # LAMMPS: (1000 + 2000 + 500 + 2500) steps x 100 atoms in 2 + 3 + 1 + 4 = 10 s
    assert lam["atom_steps"] == 600_000 and lam["loop_s"] == pytest.approx(10.0) and lam["steps"] == 6000
    assert lam["atom_steps_per_s"] == pytest.approx(60_000) and lam["n_atoms"] == 100
    # LIGGGHTS: 6500 steps x 100 atoms in 20 s (its 0-step loops add nothing)
    assert lig["atom_steps_per_s"] == pytest.approx(650_000 / (20 + 1e-6))
    assert loop_throughput.throughput(pair[0], ("shear",))["atom_steps_per_s"] == pytest.approx(250_000 / 4.0)
    (pair[0] / "log.produce.lammps").unlink()
    assert loop_throughput.throughput(pair[0])["stages"] == ["prepare", "shear"]


def test_throughput_counts_a_resumed_stage_s_logs(pair):
    """A production stopped and resumed: its killed log has no finished loop, the resume's log has; a resumed
    shear's stopped deck (log.shear.stopped.lammps) holds finished chunk loops. Both count."""
    run = pair[0]
    before = loop_throughput.throughput(run)
    (run / "log.produce.lammps").write_text("LAMMPS (2 Aug 2023)\nStep Time Atoms\n0 0 100\n500 1.0 100\n")
    (run / "log.resume.lammps").write_text("LAMMPS (2 Aug 2023)\nLoop time of 5 on 2 procs for 3000 steps with 100 "
                                           "atoms\n\nPerformance: x\n")
    (run / "log.shear.stopped.lammps").write_text("Loop time of 1 on 2 procs for 700 steps with 100 atoms\n")
    produce = loop_throughput.throughput(run, ("produce",))
    assert (produce["steps"], produce["loop_s"]) == (3000, pytest.approx(5.0)) and produce["stages"] == ["produce"]
    both = loop_throughput.throughput(run)
    assert both["steps"] == before["steps"] - 2500 + 3000 + 700  # the old produce loop (2500 steps) is gone
    assert both["loop_s"] == pytest.approx(before["loop_s"] - 4 + 5 + 1)


def test_pair_checks_engines_bins_and_scenes(pair, tmp_path):
    rec = xe.compare_pair(*pair)
    assert rec["scene_differences"] == []  # run.engine, run.ranks differ on purpose
    assert rec["throughput"]["lammps"]["ranks"] == 2 and rec["throughput"]["liggghts"]["ranks"] == 1
    with pytest.raises(ValueError, match="LAMMPS_RUN_DIR LIGGGHTS_RUN_DIR"):
        xe.compare_pair(pair[1], pair[0])
    other = fake_run(tmp_path / "other", "liggghts", scene=dict(SCENE, drive={"wheel_speed": 0.2}))
    assert xe.compare_pair(pair[0], other)["scene_differences"] == ["drive.wheel_speed"]
    wide = run_bins.load(pair[1])
    wide["r_hi"] = wide.index + 2.0
    with pytest.raises(ValueError, match="bin-width"):
        bin_comparison.compare(run_bins.load(pair[0]), wide)


def test_benchmark_uses_the_module():
    """benchmarks/bench_cross_engine.py keeps no copy of the comparison: its names are postproc.cross_engine's
    and its pieces'."""
    sys.path.insert(0, str(REPO / "benchmarks"))  # the benchmark scripts import their harness as a top-level module
    try:
        import bench_cross_engine as bench
    finally:
        sys.path.remove(str(REPO / "benchmarks"))
    assert bench.throughput is loop_throughput.throughput and bench.ENGINES == run_scenes.ENGINES
    assert bench.xe is xe and not hasattr(bench, "pooled")  # seed pooling is bin_comparison.ensemble


# -- seed ensembles -------------------------------------------------------------------------------------------


def _table(v, v_err, r_lo=(0.0, 1.0, 2.0)):
    r_lo = np.asarray(r_lo, float)
    t = pd.DataFrame({"r_hi": r_lo + 1, "v": v, "v_err": v_err, "Drr": 1e-3, "Drr_err": 1e-4, "Dtt": 2e-3,
                      "Dtt_err": 2e-4}, index=pd.Index(r_lo, name="r_lo"))
    return t


def test_ensemble_error_is_the_larger_of_run_scatter_and_own_errors():
    runs = [_table([1.0, 2.0, 5.0], [0.01, 0.3, 0.1]),
            _table([1.3, 2.0], [0.01, 0.3], r_lo=(0.0, 1.0)),
            _table([0.7, 2.0], [0.01, 0.3], r_lo=(0.0, 1.0))]
    e = bin_comparison.ensemble(runs)
    np.testing.assert_allclose(e["v"], [1.0, 2.0, 5.0])
    # bin 0: scatter s = 0.3 over 3 runs -> 0.3 / sqrt(3); bin 1: no scatter, own errors 0.3 -> sqrt(3 * 0.09) / 3
    np.testing.assert_allclose(e["v_err"].iloc[:2], [0.3 / np.sqrt(3), 0.3 / np.sqrt(3)])
    np.testing.assert_allclose(e["v_scatter"].iloc[:2], [0.3, 0.0], atol=1e-15)
    assert list(e["v_runs"]) == [3, 3, 1] and np.isnan(e["v_err"].iloc[2])  # one run: no error, never 0
    with pytest.raises(ValueError, match=">= 2 runs"):
        bin_comparison.ensemble(runs[:1])


def _states(scale, v_err, bins=200):
    """One table per state: a shared profile times a per-state factor (the seed-to-seed scatter)."""
    r = np.arange(float(bins))
    return [pd.DataFrame({"r_hi": r + 1, "v": f * np.exp(-r / 50), "v_err": f * v_err * np.exp(-r / 50),
                          "Drr": f * 1e-3, "Drr_err": f * 1e-4, "Dtt": f * 2e-3, "Dtt_err": f * 2e-4},
                         index=pd.Index(r, name="r_lo")) for f in scale]


def test_pairing_per_state_sees_a_change_the_seed_scatter_hides():
    rng = np.random.default_rng(7)
    scale = [0.5, 1.0, 1.5, 2.0]  # the states differ 4x, like seeds whose packings relax to their own pressure
    refs = _states(scale, 0.01)
    runs = _states(scale, 0.01)
    for t, _f in zip(runs, scale):  # the variant: +5% everywhere, plus its own noise of 1% (its stated error)
        t["v"] = t["v"] * 1.05 + rng.normal(0, 0.01, len(t)) * t["v"]
    p = bin_comparison.paired_relative(runs, refs)
    assert abs(p["v_rel"].mean() - 0.05) < 0.002
    # own errors: hypot(1%, 1%) / ~1 per state (the +5% sits on 0.01 x_ref errors), over 4 states -> ~0.7%
    assert 0.006 < p["v_rel_err"].median() < 0.009
    assert (p["v_z"] > 2).mean() > 0.95
    # unpaired: the seed ensembles' means differ by 5%, but their errors of the mean are ~ the 4x scatter
    unpaired = bin_comparison.compare(bin_comparison.ensemble(refs), bin_comparison.ensemble(runs), names=("ref", "var"))
    assert (unpaired["v_z"].abs() < 2).all()


def test_paired_relative_is_calibrated_without_a_change():
    rng = np.random.default_rng(11)
    refs, runs = _states([0.7, 1.3, 1.0], 0.02), _states([0.7, 1.3, 1.0], 0.02)
    for t in refs + runs:
        t["v"] = t["v"] * (1 + rng.normal(0, 0.02, len(t)))
    z2 = (bin_comparison.paired_relative(runs, refs)["v_z"] ** 2).mean()
    assert 0.7 < z2 < 1.3, z2  # mean z^2 ~ 1 over 200 bins when nothing changed
    # the error is the larger of own errors and the scatter between states: widen one state's difference only
    runs[0]["v"] *= 1.3
    p = bin_comparison.paired_relative(runs, refs)
    rel = np.array([(a["v"] - b["v"]) / b["v"] for a, b in zip(runs, refs)])  # states x bins
    np.testing.assert_allclose(p["v_rel_err"], rel.std(axis=0, ddof=1) / np.sqrt(3), rtol=1e-9)
    with pytest.raises(ValueError, match="one reference per run"):
        bin_comparison.paired_relative(runs, refs[:2])


def _seed_pairs(tmp_path, seeds, geometry=None):
    pairs = []
    for s in seeds:
        scene = json.loads(json.dumps(SCENE))
        scene["protocol"] = {"seed": s}
        if geometry:
            scene["geometry"] = geometry
        pairs.append((fake_run(tmp_path / f"s{s}", "lammps", scene), fake_run(tmp_path / f"s{s}-liggghts", "liggghts", scene)))
    return pairs


def test_ensembles_of_identical_seeds_shrink_the_error_by_sqrt_n(tmp_path):
    pairs = _seed_pairs(tmp_path, (1, 2))
    res = xe.compare_ensembles(pairs, time_blocks=0)
    # no scatter between the two seeds: each engine's error of the mean is err / sqrt(2), so z grows by sqrt(2)
    np.testing.assert_allclose(res["table"]["v_z"], Z["v"] * np.sqrt(2), atol=1e-9)
    assert res["summary"]["Drr"]["bins"] == 4 and res["seeds"] == [1, 2] and res["scene_differences"] == []
    assert res["same_engine"]["lammps"]["v"]["max_abs_z"] == 0.0
    assert res["throughput"]["lammps"]["atom_steps"] == 2 * 6000 * 100 and res["throughput"]["liggghts"]["runs"] == 2
    with pytest.raises(ValueError, match=">= 2"):
        xe.compare_ensembles(pairs[:1])
    with pytest.raises(ValueError, match="is a liggghts run"):
        xe.compare_ensembles([pairs[0], pairs[1][::-1]])


def test_seed_groups_pool_only_seeds_of_one_scene(tmp_path):
    a = _seed_pairs(tmp_path / "a", (1, 2, 3))
    b = _seed_pairs(tmp_path / "b", (1, 2), geometry={"wheel_radius": 9.0, "ring_radius": 14.0})
    lone = _seed_pairs(tmp_path / "c", (5,), geometry={"wheel_radius": 7.0, "ring_radius": 14.0})
    dirs = [p[0] for p in a[:2] + b[:1] + lone + a[2:] + b[1:]]
    assert run_scenes.seed_groups(dirs) == [[0, 1, 4], [2, 5]]
    assert run_scenes.seed_groups([tmp_path / "nowhere", dirs[0]]) == []


def test_report_pools_seed_pairs_into_an_ensemble_section(tmp_path):
    pairs = _seed_pairs(tmp_path, (11, 12, 13))
    res = report.build_report([pairs[0][0]], tmp_path / "rep", walk=False, forces=False, events=False, figures=["VvsR"],
                              dpi=50, cross_engine=pairs)
    md = Path(res["report"]).read_text()
    sec = md.split("### Seed ensembles: 3 runs per engine (seeds 11, 12, 13", 1)[1].split("\n## ", 1)[0]
    rows = {l.split("|")[1].strip(): [c.strip() for c in l.split("|")[2:-1]] for l in sec.splitlines() if l.startswith("| ")}
    z = np.abs(Z["v"]) * np.sqrt(3)
    assert rows["v_θ"][:4] == ["d/s", "5", str(int((z <= 1).sum())), str(int((z <= 2).sum()))]
    assert rows["v_θ"][-1] == "LAMMPS 5/5 / LIGGGHTS 6/6"  # LIGGGHTS has an extra outer bin
    t = pd.read_csv(tmp_path / "rep" / "cross_engine_ensemble.csv")
    np.testing.assert_allclose(t["v_z"], Z["v"] * np.sqrt(3), atol=1e-9)
    assert list(t["v_runs_lammps"]) == [3] * 5 and (tmp_path / "rep" / "figures" / "cross_engine_ensemble.png").exists()


# -- the report's section ---------------------------------------------------------------------------------


def test_report_renders_the_cross_engine_section(pair, tmp_path):
    out = tmp_path / "rep"
    p = argparse.ArgumentParser(prog="couette")
    report.add_parser(p.add_subparsers(dest="command", required=True))
    args = p.parse_args(["report", str(pair[0]), "--out", str(out), "--no-walk", "--no-forces", "--no-events",
                         "--figures", "VvsR", "--dpi", "60", "--cross-engine", str(pair[0]), str(pair[1])])
    assert args.func(args) == 0
    md = (out / "report.md").read_text()
    sec = md.split("## Second engine: LAMMPS vs LIGGGHTS", 1)[1].split("\n## ", 1)[0]
    assert "### `tiny` (LAMMPS) vs `tiny-liggghts` (LIGGGHTS)" in sec
    rows = {l.split("|")[1].strip(): [c.strip() for c in l.split("|")[2:-1]] for l in sec.splitlines() if l.startswith("| ")}
    assert rows["v_θ"] == ["d/s", "5", "3", "4", "2.50", f"{np.mean(Z['v'] ** 2):.2f}"]
    assert rows["D_rr"][:5] == ["d²/s", "4", "3", "3", "3.00"]
    assert rows["LAMMPS"][:7] == ["`tiny`", "2", "100", "6,000", "10", "0.06", "0.03"]
    assert rows["LIGGGHTS"][:3] == ["`tiny-liggghts`", "1", "100"] and rows["LIGGGHTS"][5] == "0.0325"
    assert "LIGGGHTS runs at 1.08× LAMMPS's atom-steps/s per rank" in sec  # 0.0325 / 0.03
    png = out / "figures" / "cross_engine_tiny.png"
    assert f"]({png.relative_to(out)})" in sec and png.stat().st_size > 20_000
    table = pd.read_csv(out / "cross_engine_tiny.csv")
    np.testing.assert_allclose(table["v_z"], Z["v"], atol=1e-9)
    assert md.index("## Second engine") < md.index("## Timings")


def test_report_without_pairs_has_no_section_and_bad_pairs_fail(pair, tmp_path):
    res = report.build_report([pair[0]], tmp_path / "a", walk=False, forces=False, events=False, figures=["VvsR"], dpi=50)
    assert "Second engine" not in Path(res["report"]).read_text() and res["cross_engine"] == []
    with pytest.raises(FileNotFoundError, match="no such directory"):
        report.build_report([pair[0]], tmp_path / "b", walk=False, forces=False, events=False, figures=["VvsR"],
                            cross_engine=[(pair[0], tmp_path / "nope")])
    with pytest.raises(ValueError, match="tiny-liggghts is a liggghts run"):
        report.build_report([pair[0]], tmp_path / "c", walk=False, forces=False, events=False, figures=["VvsR"],
                            cross_engine=[(pair[1], pair[0])])


def _csv_run(path: Path, slowdown: float, seed: int) -> Path:
    """A run dir with a trackpy-style CSV trajectory (120 frames of 1 s) of a uniform flow (0.05 d/s) that slows
    by `slowdown` (relative) over the run, its run.yaml and its analysis tables."""
    from postproc import analyze as pan
    from postproc import io as pio
    from postproc import synthetic

    tr = synthetic.random_walk(n_grains=150, n_frames=120, frame_dt=1.0, D=[[2e-3, 0.0], [0.0, 4e-3]], wheel_radius=20.0,
                               r_range=(1.0, 4.0), v_profile=lambda r: 0.05 + 0.0 * r, seed=seed)
    slow = 1.0 - slowdown * np.linspace(0.0, 1.0, tr.n_frames)[:, None]
    th = tr.theta[:1] + np.cumsum(np.r_[np.zeros((1, tr.n_grains)), np.diff(tr.theta, axis=0) * slow[1:]], axis=0)
    R = tr.r + 20.0
    path.mkdir(parents=True)
    frames, grains = np.meshgrid(np.arange(tr.n_frames), np.arange(tr.n_grains), indexing="ij")
    pd.DataFrame({"frame": frames.ravel(), "particle": grains.ravel(), "x": (R * np.cos(th)).ravel(),
                  "y": (R * np.sin(th)).ravel()}).to_csv(path / "tracks.csv", index=False)
    (path / "run.yaml").write_text("trajectory: tracks.csv\ncenter: [0.0, 0.0]\nwheel_radius: 20.0\nframe_dt: 1.0\n")
    cfg = pio.load_run_config(str(path / "run.yaml"))
    tracks = pio.read_tracks(cfg["trajectory"], center=cfg["center"], wheel_radius=20.0, frame_dt=1.0)
    pan.analyze(tracks, str(path / "analysis"), n_boot=50)
    return path


def test_time_block_errors_catch_a_drifting_run(tmp_path):
    """A run whose flow slows by 80% while it is recorded: over grains its v_theta error is small, the block
    error is not, and load(time_blocks=3) takes the larger; a steady run keeps errors of the same size."""
    drift = _csv_run(tmp_path / "drift", slowdown=0.8, seed=1)
    steady = _csv_run(tmp_path / "steady", slowdown=0.0, seed=2)
    plain, blocked = run_bins.load(drift), run_bins.load(drift, time_blocks=3)
    b = run_bins.block_errors(drift, 3)
    r0 = 2.0
    assert b.loc[r0, "v_err"] > 2 * plain.loc[r0, "v_err"]  # the drift shows in the blocks, much less over grains
    assert blocked.loc[r0, "v_err"] == pytest.approx(b.loc[r0, "v_err"])
    assert blocked.loc[r0, "v_err_source"] == "3 time blocks"
    fin = np.isfinite(plain["v_err"])
    assert np.all(blocked.loc[fin, "v_err"] >= plain.loc[fin, "v_err"] - 1e-15)  # never smaller than over grains
    assert np.isfinite(b.loc[[1.0, 2.0, 3.0], "Drr_err"]).all()  # 40-frame blocks outlast the 30 s fit window
    sb, sp = run_bins.block_errors(steady, 3), run_bins.load(steady)
    ratio = (sb["v_err"] / sp["v_err"]).loc[[1.0, 2.0, 3.0]]
    assert (ratio < 3).all(), ratio  # no drift: the two error estimates are alike
