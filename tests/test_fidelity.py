"""The fidelity table builder on small synthetic run tables with known verdicts."""
import json

import numpy as np
import pandas as pd
import pytest

from postproc.fidelity import BY_KEY, FIDELITY_COLUMNS, convergence, paper_verdict, summarise


def _runs(setting, key, values, se=0.01):
    return pd.DataFrame(dict(setting=setting, seed=np.arange(len(values)), quantity=key, value=values, se=se))


def test_means_errors_and_paper_verdicts():
    runs = pd.concat([
        _runs("band", "D_rr_over_rate", [0.100, 0.110, 0.105, 0.115]),    # 0.1075: within 25% of 0.108
        _runs("band", "D_ratio", [2.9, 3.1, 3.0, 3.0]),                      # 3.0 +- 0.04: outside 2 +- 20%
        _runs("band", "chain_angle", [36.0, 38.0, 37.0, 37.0]),             # 7 deg beyond 30: outside 5 deg
        _runs("band", "D_rt_far", [-0.002, -0.003, -0.0025, -0.0028]),      # negative, clear of zero
        _runs("band", "vtheta_decay", [0.58, 0.50, 0.62, 0.54]),            # 0.56 +- 0.026: 7.5% off: agrees
    ])
    diag = pd.DataFrame(dict(setting="band", seed=range(4), I_wheel=[0.01, 0.02, 0.03, 0.02]))
    tab = summarise(runs, diag).set_index("quantity")
    assert list(summarise(runs).columns) == list(FIDELITY_COLUMNS)
    r = tab.loc["D_rr_over_rate"]
    assert r["mean"] == pytest.approx(0.1075) and r["n_seeds"] == 4
    assert r["error"] == pytest.approx(np.std([0.100, 0.110, 0.105, 0.115], ddof=1) / 2)
    assert r["verdict"] == "agrees" and r["I_wheel"] == pytest.approx(0.02) and r["role"] == "validation"
    assert tab.loc["D_ratio", "verdict"] == "outside"
    assert tab.loc["chain_angle", "verdict"] == "outside"
    assert tab.loc["D_rt_far", "verdict"] == "agrees"
    assert tab.loc["vtheta_decay", "verdict"] == "agrees" and tab.loc["vtheta_decay", "role"] == "calibration"


def test_undecided_when_the_error_straddles_the_tolerance_edge():
    h = BY_KEY["D_rr_over_rate"]  # agrees within 0.027 of 0.108
    assert paper_verdict(h, 0.140, 0.010) == "undecided"   # 0.032 off, 2 sigma reaches back inside
    assert paper_verdict(h, 0.160, 0.010) == "outside"
    assert paper_verdict(h, np.nan, 0.01) == "not measured"
    s = BY_KEY["D_rt_far"]
    assert paper_verdict(s, -0.001, 0.001) == "undecided" and paper_verdict(s, 0.01, 0.001) == "outside"
    a = BY_KEY["phi_min_far"]
    assert paper_verdict(a, 16.0, 0.5) == "agrees" and paper_verdict(a, 4.9, 1.7) == "outside"


def test_one_seed_uses_the_runs_own_error_when_no_setting_has_two():
    tab = summarise(_runs("small", "D_rr_over_rate", [0.058], se=0.0033))
    assert tab["error"].iloc[0] == pytest.approx(0.0033) and tab["n_seeds"].iloc[0] == 1
    assert tab["error_from"].iloc[0] == "run" and np.isnan(tab["seed_sd"].iloc[0])


def test_seed_scatter_pools_the_settings_variances_by_their_degrees_of_freedom():
    from postproc.fidelity import seed_scatter

    runs = pd.concat([_runs("a", "D_ratio", [1.0, 2.0, 3.0]), _runs("b", "D_ratio", [5.0, 7.0]),
                      _runs("c", "D_ratio", [9.0]), _runs("a", "chain_angle", [40.0])])
    sc = seed_scatter(runs).loc["all"]
    # a: var 1 on 2 dof, b: var 2 on 1 dof -> (2*1 + 1*2) / 3; c (one seed) adds nothing; chain_angle has no pool
    assert sc.loc["D_ratio", "sd"] == pytest.approx(np.sqrt(4 / 3)) and sc.loc["D_ratio", "dof"] == 3
    assert "chain_angle" not in sc.index
    # groups: c with b (a is a group of its own): c's floor is b's scatter alone
    by = seed_scatter(runs, {"b": "small cell", "c": "small cell"})
    assert by.loc[("small cell", "D_ratio"), "sd"] == pytest.approx(np.sqrt(2)) and by.loc[("a", "D_ratio"), "dof"] == 2
    grouped = summarise(runs, groups={"b": "small cell", "c": "small cell"}).set_index(["setting", "quantity"])
    assert grouped.loc[("c", "D_ratio"), "error"] == pytest.approx(np.sqrt(2))
    tab = summarise(runs).set_index(["setting", "quantity"])
    assert tab.loc[("c", "D_ratio"), "error"] == pytest.approx(np.sqrt(4 / 3))  # one seed: the pooled scatter
    assert tab.loc[("c", "D_ratio"), "error_from"] == "pooled seed scatter"
    assert tab.loc[("b", "D_ratio"), "error"] == pytest.approx(1.0)  # its own, above the floor
    assert tab.loc[("a", "chain_angle"), "error_from"] == "run"
    # three seeds whose own scatter (1/sqrt 3) is below the floor (sqrt(4/3)/sqrt 3) take the floor
    assert tab.loc[("a", "D_ratio"), "error"] == pytest.approx(np.sqrt(4 / 3) / np.sqrt(3))
    assert tab.loc[("a", "D_ratio"), "error_from"] == "pooled seed scatter"
    # a one-seed run without an error of its own (se NaN) takes the floor too
    no_se = pd.concat([runs, _runs("d", "D_ratio", [4.0], se=np.nan)])
    assert summarise(no_se).set_index(["setting", "quantity"]).loc[("d", "D_ratio"), "error"] == pytest.approx(np.sqrt(4 / 3))


def test_errors_cover_the_truth_at_their_rate_when_runs_understate_the_seed_scatter():
    """Each seed's value = truth + a packing's offset (sd 0.01) + time noise (its stated se, 0.001): the 2-sigma
    interval of a one- or two-seed setting must cover the truth ~95% of the time, as a five-seed one does."""
    rng = np.random.default_rng(11)
    truth, sd_seed, se = 0.1, 0.01, 0.001
    sizes = {"band": 5, **{f"leg {k}": 2 for k in range(6)}, **{f"one {k}": 1 for k in range(4)}}
    hits = {1: [], 2: [], 5: []}
    for _ in range(200):
        runs = pd.concat([_runs(name, "D_rr_binmean", truth + sd_seed * rng.standard_normal(n)
                                + se * rng.standard_normal(n), se=se) for name, n in sizes.items()])
        tab = summarise(runs)
        for n, err, mean in zip(tab["n_seeds"], tab["error"], tab["mean"]):
            hits[n].append(abs(mean - truth) <= 2 * err)
    rate = {n: np.mean(h) for n, h in hits.items()}
    assert all(0.88 <= r <= 0.995 for r in rate.values()), rate  # one seed without the floor: ~16%; two: ~70%


def test_a_converged_leg_and_a_drifting_one():
    rng = np.random.default_rng(3)
    base = 0.10 + 0.005 * rng.standard_normal(6)
    same = 0.10 + 0.005 * rng.standard_normal(4)         # production x2: same physics, new noise
    drift = 0.14 + 0.005 * rng.standard_normal(4)        # wheel speed / 4: D/gamma-dot moved by 40%
    runs = pd.concat([_runs("band", "D_rr_over_rate", base), _runs("band long", "D_rr_over_rate", same),
                      _runs("band slow", "D_rr_over_rate", drift)])
    legs = {"production x2": ("band", "band long"), "wheel speed / 4": ("band", "band slow")}
    conv = convergence(summarise(runs), legs).set_index("leg")
    assert conv.loc["production x2", "verdict"] == "converged"
    assert conv.loc["wheel speed / 4", "verdict"] == "drifts"
    assert conv.loc["wheel speed / 4", "relative_change"] == pytest.approx(0.4, abs=0.1)
    assert conv.loc["production x2", "n_seeds_base"] == 6


def test_bad_run_tables_are_refused_by_name():
    with pytest.raises(ValueError, match="missing columns"):
        summarise(pd.DataFrame(dict(setting=["a"], quantity=["D_ratio"], value=[1.0])))
    with pytest.raises(ValueError, match="unknown quantities.*'D_zz'"):
        summarise(_runs("a", "D_zz", [1.0]))


def test_markdown_section_lists_every_row_and_reads_back(tmp_path):
    from postproc.fidelity import markdown, read_table

    runs = pd.concat([_runs("band", "D_rr_over_rate", [0.10, 0.11]), _runs("band", "chain_angle", [37.0, 38.0])])
    summary = summarise(runs)
    path = tmp_path / "fidelity.csv"
    path.write_text("# commit abc; python benchmarks/fidelity.py\n" + summary.to_csv(index=False))
    back = read_table(path)
    assert list(back["quantity"]) == ["D_rr_over_rate", "chain_angle"]
    text = markdown(back, source="fidelity.csv")
    assert "D_rr/γ̇ (one run, f = 1 mHz)" in text and "| band |" in text and "outside" in text


def test_the_report_reads_the_fidelity_table_and_its_convergence_legs(tmp_path):
    from postproc.report.cli import fidelity_section

    runs = pd.concat([_runs("band", "D_rr_over_rate", [0.10, 0.11]), _runs("band R_i 20 d", "D_rr_over_rate", [0.06, 0.07])])
    summary = summarise(runs)
    summary.to_csv(tmp_path / "fidelity.csv", index=False)
    convergence(summary, {"wheel radius": ("band", "band R_i 20 d")}).to_csv(tmp_path / "fidelity_convergence.csv",
                                                                              index=False)
    text = fidelity_section(tmp_path / "fidelity.csv")
    assert text.startswith("## Fidelity") and "| wheel radius | D_rr_over_rate |" in text and "drifts" in text
    assert fidelity_section(None) == ""
    with pytest.raises(FileNotFoundError, match="--fidelity"):
        fidelity_section(tmp_path / "nope.csv")


def _fidelity_script():
    from benchmark_scripts import load

    return load("fidelity")


def _rendered(d, production_s=1000.0, friction=0.5, ranks=2):
    import json

    d.mkdir()
    for f in ("in.prepare.lmp", "in.shear.lmp", "run.yaml"):
        (d / f).write_text(f"{f} of band\n")
    (d / "in.produce.lmp").write_text(f"production of {production_s} s\n")
    cfg = dict(protocol=dict(seed=2004, production_s=production_s), contact=dict(friction=friction),
               run=dict(ranks=ranks))
    (d / "scene.json").write_text(json.dumps(dict(config=cfg)))
    return d


def _finished_stages(F, d, ranks=2):
    import json

    for f in F.STATE_FILES:
        (d / f).write_text(json.dumps(dict(ranks=ranks)) if f.startswith("timing.") else f"{f} of {d.name}\n")


def test_reuse_state_copies_the_shear_only_when_nothing_before_the_production_differs(tmp_path):
    F = _fidelity_script()
    src = _rendered(tmp_path / "band")
    _finished_stages(F, src)
    same = _rendered(tmp_path / "x2", production_s=2000.0)  # differs only after the shear
    assert F.reuse_state(same, src) == ""
    assert all((same / f).read_bytes() == (src / f).read_bytes() for f in F.STATE_FILES)
    assert (same / F.STATE_MARK).read_text().strip() == str(src)
    assert "own" in F.reuse_state(same, src)  # a run that has its stages keeps them
    other = _rendered(tmp_path / "mu", production_s=2000.0, friction=0.8)  # same decks (faked), other config
    assert "configs differ" in F.reuse_state(other, src)
    deck = _rendered(tmp_path / "deck", production_s=2000.0)
    (deck / "in.shear.lmp").write_text("a different shear\n")
    assert "differs" in F.reuse_state(deck, src)
    ranks = _rendered(tmp_path / "r4", production_s=2000.0)
    _finished_stages(F, src, ranks=4)
    assert "ranks" in F.reuse_state(ranks, src)
    (src / "steady.restart").unlink()  # a shear that was rejected leaves no steady.restart
    assert "steady.restart" in F.reuse_state(_rendered(tmp_path / "rej", production_s=2000.0), src)
    for d in (other, deck, ranks):
        assert not any((d / f).exists() for f in F.STATE_FILES)


def test_plan_prices_a_copied_shear_as_its_production_only(tmp_path):
    F = _fidelity_script()
    todo = [("band", 1), ("band production x2", 1), ("band production x2", 5)]
    tab = F.plan(tmp_path, todo).set_index(["setting", "seed"])
    band, copied, own = (tab.loc[k] for k in todo)
    assert copied["state"] == "copied from band" and own["state"] == "own" and band["state"] == "own"
    assert own["wall_min"] > band["wall_min"]  # the same prepare and shear, twice the production
    # own - band is one production; the copied run is its two productions, no prepare and no shear
    assert copied["wall_min"] == pytest.approx(2 * (own["wall_min"] - band["wall_min"]), rel=1e-3)  # plan rounds to ms
    runs = tmp_path / "runs"
    (F.run_dir(runs, "band", 5) / "report").mkdir(parents=True)
    (F.run_dir(runs, "band", 5) / "report" / "numbers.csv").write_text("quantity\n")  # band seed 5 finished
    from inputs.render import render_decks

    decks = render_decks(F.scene_for("band production x2", 5))
    for st in ("prepare", "shear"):  # band seed 5 made with the decks production x2 renders
        (F.run_dir(runs, "band", 5) / f"in.{st}.lmp").write_text(decks[st])
    again = F.plan(runs, [("band production x2", 5)]).set_index(["setting", "seed"]).loc[("band production x2", 5)]
    assert again["state"] == "copied from band" and again["wall_min"] == pytest.approx(copied["wall_min"])
    (F.run_dir(runs, "band", 5) / "in.shear.lmp").write_text(decks["shear"].replace("run ", "run 1"))
    older = F.plan(runs, [("band production x2", 5)]).set_index(["setting", "seed"]).loc[("band production x2", 5)]
    assert older["state"] == "own"  # band seed 5's shear deck is another code's: nothing to copy
    (F.run_dir(runs, "band", 5) / "in.shear.lmp").write_text(decks["shear"])
    assert copied["cpu_h"] == pytest.approx(2 * (own["cpu_h"] - band["cpu_h"]), rel=1e-3)
    # band after production x2 in todo: nothing to copy from when production x2 runs, so it is priced in full
    first = F.plan(tmp_path, [("band production x2", 1), ("band", 1)]).set_index(["setting", "seed"])
    assert first.loc[("band production x2", 1), "state"] == "own"
    assert first.loc[("band production x2", 1), "wall_min"] == pytest.approx(own["wall_min"])
    # a finished run says what happened to it: its own shear (no STATE_MARK) although band seed 5 has finished
    x2 = F.run_dir(runs, "band production x2", 5)
    (x2 / "report").mkdir(parents=True)
    (x2 / "report" / "numbers.csv").write_text("quantity\n")
    done = F.plan(runs, [("band production x2", 5)]).set_index(["setting", "seed"]).loc[("band production x2", 5)]
    assert done["done"] and done["state"] == "own"
    (x2 / F.STATE_MARK).write_text("band-s5\n")
    assert F.plan(runs, [("band production x2", 5)])["state"].iloc[0] == "copied from band"


def test_every_leg_compares_two_known_settings():
    F = _fidelity_script()
    assert F.LEGS and all(len(pair) == 2 and set(pair) <= set(F.SETTINGS) for pair in F.LEGS.values()), F.LEGS
    assert len({F.run_dir(F.ROOT, s, 1) for s in F.SETTINGS}) == len(F.SETTINGS)  # one run dir per setting


def test_scatter_groups_follow_the_wheel_radius():
    F = _fidelity_script()
    assert set(F.SCATTER_GROUPS) == set(F.SETTINGS)
    for setting in F.SETTINGS:
        radius = F.scene_for(setting, 1).config["geometry"]["wheel_radius"]
        assert F.SCATTER_GROUPS[setting] == f"R_i {radius} d", setting


def test_every_setting_is_a_valid_band_scene_that_changes_what_it_names():
    F = _fidelity_script()
    base = F.scene_for("band", 1).config
    for setting, sets in F.SETTINGS.items():
        cfg = F.scene_for(setting, 1).config  # validated on load: a bad key or value raises here
        named = {tuple(item.split("=")[0].split(".")): float(item.split("=")[1]) for item in filter(None, sets.split(","))}
        for (section, key), value in named.items():
            assert cfg[section][key] == value != base[section].get(key), (setting, section, key)
        changed = {(sec, k) for sec in cfg if isinstance(cfg[sec], dict) for k in cfg[sec] if cfg[sec][k] != base[sec].get(k)}
        assert changed == set(named), (setting, changed)


def test_runs_without_a_directory_are_carried_over_from_the_earlier_table(tmp_path):
    F = _fidelity_script()
    heads = pd.DataFrame(dict(setting="band", seed=777, quantity=["vtheta_decay", "D_ratio"], value=[0.6, 3.0],
                              se=0.01))
    diags = pd.DataFrame([dict(setting="band", seed=777, I_wheel=0.02, pressure=60.0, table_commit="new")])
    old = pd.DataFrame(dict(setting=["band"] * 4 + ["band wheel /2"] * 2, seed=[2004, 2004, 777, 777, 2004, 2004],
                            quantity=["vtheta_decay", "D_ratio"] * 3, value=[0.5, 4.0, 0.1, 0.1, 0.55, 3.5],
                            se=0.02, I_wheel=[0.019] * 4 + [0.01] * 2, pressure=50.0))
    table = tmp_path / "fidelity_runs.csv"
    table.write_text("# commit abc1234; python benchmarks/fidelity.py\n" + old.to_csv(index=False))
    h, g = F.carry_over(heads, diags, table)
    # band seed 777 is on disk: its rows replace the table's (0.1); seed 2004 and the wheel /2 run are carried
    assert sorted(zip(h["setting"], h["seed"], h["value"])) == sorted(
        [("band", 777, 0.6), ("band", 777, 3.0), ("band", 2004, 0.5), ("band", 2004, 4.0),
         ("band wheel /2", 2004, 0.55), ("band wheel /2", 2004, 3.5)])
    assert list(zip(g["setting"], g["seed"], g["table_commit"])) == [
        ("band", 2004, "abc1234"), ("band", 777, "new"), ("band wheel /2", 2004, "abc1234")]  # SETTINGS, SEEDS order
    assert list(h["seed"][:4]) == [2004, 2004, 777, 777]
    s = summarise(h, g).set_index(["setting", "quantity"])
    assert s.loc[("band", "vtheta_decay"), "mean"] == pytest.approx(0.55) and s.loc[("band", "D_ratio"), "n_seeds"] == 2
    h0, g0 = F.carry_over(heads, diags, None)  # --no-carry: the directories only
    assert h0.equals(heads) and g0.equals(diags)
    h1, _ = F.carry_over(pd.DataFrame(), pd.DataFrame(), table)  # nothing on disk: the table as it was
    assert len(h1) == len(old)


def test_run_diagnostics_reads_the_state_and_the_lammps_wall_time(tmp_path):
    import json

    from postproc.fidelity_runs import run_diagnostics

    scene = dict(config=dict(contact=dict(kn=5000.0), grains=dict(density=1.0)),
                 derived=dict(paper_seconds_per_sim_time=1.0))
    (tmp_path / "scene.json").write_text(json.dumps(scene))
    shear = dict(wall_s=600.0, pressure=50.0, inertial_number_wheel=0.02, revolutions=1.25,
                 steady_state=dict(steady=True, trend=dict(flat=True)))
    (tmp_path / "timing.shear.json").write_text(json.dumps(shear))
    g = run_diagnostics(tmp_path)
    assert g["kappa"] == pytest.approx(100.0) and g["revolutions"] == 1.25 and g["trend_flat"] is True
    assert np.isnan(g["wall_min"])  # the prepare and production timings are missing
    for st, wall in (("prepare", 60.0), ("produce", 540.0)):
        (tmp_path / f"timing.{st}.json").write_text(json.dumps(dict(wall_s=wall)))
    assert run_diagnostics(tmp_path)["wall_min"] == pytest.approx(20.0)
    (tmp_path / "timing.produce.json").unlink()  # killed: its record is the resume's, the whole production's
    (tmp_path / "timing.resume.json").write_text(json.dumps(dict(wall_s=660.0)))
    assert run_diagnostics(tmp_path)["wall_min"] == pytest.approx(22.0)
    (tmp_path / "state_from.txt").write_text("band-s1\n")  # prepare and shear copied: its own production only
    assert run_diagnostics(tmp_path)["wall_min"] == pytest.approx(11.0)


def test_plan_shows_what_the_earlier_tables_runs_of_a_setting_took(tmp_path):
    F = _fidelity_script()
    table = tmp_path / "fidelity_runs.csv"
    table.write_text("# commit abc\nsetting,seed,quantity,value,se,wall_min\nband,1,D_ratio,3,0.1,40\n"
                     "band,2,D_ratio,3,0.1,50\n")
    tab = F.plan(tmp_path, [("band", 3), ("band wheel /2", 3)], table=table).set_index("setting")
    assert tab.loc["band", "measured_min"] == pytest.approx(45.0) and np.isnan(tab.loc["band wheel /2", "measured_min"])


def test_make_skips_the_runs_the_earlier_table_holds(tmp_path, monkeypatch):
    F = _fidelity_script()
    table = tmp_path / "fidelity_runs.csv"
    table.write_text("# commit abc\nsetting,seed,quantity,value,se,I_wheel\nband,2004,vtheta_decay,0.52,0.01,0.02\n")
    made = []
    monkeypatch.setattr(F, "make_run", lambda d, setting, seed, runs=None: made.append((setting, seed)))
    args = ["--only", "band", "--runs", str(tmp_path / "runs"), "--results", str(tmp_path / "res"), "--carry", str(table)]
    assert F.main(["--make", *args]) == 0  # nothing finished here: the tables are the carried run's
    assert made == [("band", seed) for seed in F.SEEDS["band"][1:]]
    assert (tmp_path / "res" / "fidelity.csv").is_file()
    made.clear()
    F.main(["--make", "--remake", *args])
    assert made == [("band", seed) for seed in F.SEEDS["band"]] and F.SEEDS["band"][:2] == [2004, 777]
    tab = F.plan(tmp_path / "runs", [("band", 2004), ("band", 777)], table=table).set_index("seed")
    assert tab.loc[2004, "tabled"] and not tab.loc[777, "tabled"]
    # band seed 2004 is skipped, so production x2 seed 2004 has no state to copy: priced in full
    x2 = F.plan(tmp_path / "runs", [("band", 2004), ("band production x2", 2004)], table=table).set_index("setting")
    assert x2.loc["band production x2", "state"] == "own"
    again = F.plan(tmp_path / "runs", [("band", 2004), ("band production x2", 2004)], table=table, remake=True)
    assert list(again["state"]) == ["own", "copied from band"] and not again["tabled"].any()


def test_plan_says_whether_a_runs_decks_are_the_ones_its_setting_renders_now(tmp_path):
    from inputs.render import render_decks
    from postproc.fidelity_runs import deck_digest, run_diagnostics

    F = _fidelity_script()
    runs = tmp_path / "runs"
    d = F.run_dir(runs, "band", 5)
    (d / "report").mkdir(parents=True)
    (d / "report" / "numbers.csv").write_text("quantity\n")
    decks = render_decks(F.scene_for("band", 5))
    for st, text in decks.items():
        (d / f"in.{st}.lmp").write_text(text)
    assert F.plan(runs, [("band", 5)])["current"].iloc[0] == "yes"
    (d / "in.produce.lmp").write_text(decks["produce"] + "# an older production deck\n")
    assert F.plan(runs, [("band", 5)])["current"].iloc[0] == "no"
    assert deck_digest(decks) != deck_digest(render_decks(F.scene_for("band", 6)))  # the seed is in the decks
    # a run known only from the earlier table: its tabled digest, or nothing to say without one
    digest = deck_digest(render_decks(F.scene_for("band", 7)))
    table = tmp_path / "fidelity_runs.csv"
    table.write_text(f"# commit abc\nsetting,seed,quantity,value,se,decks\nband,7,D_ratio,3,0.1,{digest}\n"
                     "band,8,D_ratio,3,0.1,0123456789ab\nband,9,D_ratio,3,0.1,\n")
    tab = F.plan(runs, [("band", 7), ("band", 8), ("band", 9)], table=table).set_index("seed")
    assert list(tab["current"]) == ["yes", "no", ""]
    import json  # run_diagnostics carries the digest into the per-run table
    (d / "scene.json").write_text(json.dumps(dict(config=dict(contact=dict(kn=5000.0), grains=dict(density=1.0)),
                                                  derived=dict(paper_seconds_per_sim_time=1.0))))
    (d / "timing.shear.json").write_text(json.dumps(dict(pressure=50.0, inertial_number_wheel=0.02, revolutions=1.0,
                                                         steady_state=dict(steady=True))))
    assert run_diagnostics(d)["decks"] == deck_digest({**decks, "produce": decks["produce"] + "# an older production deck\n"})


def test_digests_and_commits_that_look_like_numbers_survive_the_table_round_trip(tmp_path):
    F = _fidelity_script()
    old = pd.DataFrame(dict(setting="band", seed=[1, 2, 3], quantity="D_ratio", value=3.0, se=0.1,
                            decks=["123456789012", "12e456789012", ""], table_commit=["1234567", "1e23456", "abc1234"]))
    table = tmp_path / "fidelity_runs.csv"
    table.write_text("# commit abc1234\n" + old.to_csv(index=False))
    _, g = F.carry_over(pd.DataFrame(), pd.DataFrame(), table)
    out = tmp_path / "again.csv"
    F.write_csv(g, out, "# commit abc1234\n")  # as main writes fidelity_runs.csv (float_format %.6g)
    back = F.read_runs_table(out)
    assert list(back["decks"].fillna("")) == ["123456789012", "12e456789012", ""]
    assert list(back["table_commit"]) == ["1234567", "1e23456", "abc1234"]


def _short_rev(F, ref: str) -> str:
    """`git rev-parse --short ref` in the project's clone; skips the test when the clone lacks ref's parent."""
    import subprocess

    if subprocess.run(["git", "rev-parse", "--verify", "--quiet", f"{ref}^"], cwd=F.ROOT,
                      capture_output=True).returncode:
        pytest.skip(f"the clone lacks the history of {ref}")
    return subprocess.run(["git", "rev-parse", "--short", ref], cwd=F.ROOT, capture_output=True,
                          text=True).stdout.strip()


def test_carried_rows_of_a_changed_estimator_are_dropped(tmp_path):
    F = _fidelity_script()
    change = F.ESTIMATOR_CHANGED["chain_angle"]
    before, head = _short_rev(F, f"{change}^"), _short_rev(F, "HEAD")
    old = pd.DataFrame(dict(setting="band", seed=[1, 1, 2, 3], quantity=["chain_angle", "D_ratio", "chain_angle",
                                                                         "chain_angle"],
                            value=[27.0, 4.0, 43.0, 30.0], se=0.1, table_commit=[before, before, head, "0000000"]))
    table = tmp_path / "fidelity_runs.csv"
    table.write_text("# commit abc\n" + old.to_csv(index=False))
    h, _ = F.carry_over(pd.DataFrame(), pd.DataFrame(), table)
    # seed 1's chain angle predates the change, seed 3's commit is unknown: both dropped; its D_ratio stays
    assert sorted(zip(h["seed"], h["quantity"])) == [(1, "D_ratio"), (2, "chain_angle")]


def test_carried_rows_of_a_changed_error_keep_their_value_and_lose_their_error(tmp_path):
    F = _fidelity_script()
    change = F.ERROR_CHANGED["chain_angle"]
    before, head = _short_rev(F, f"{change}^"), _short_rev(F, "HEAD")
    at = _short_rev(F, change)
    old = pd.DataFrame(dict(setting="band", seed=[1, 1, 2, 3], quantity=["chain_angle", "vtheta_decay", "chain_angle",
                                                                         "chain_angle"],
                            value=[43.0, 4.0, 41.0, 42.0], se=0.1, table_commit=[before, before, head, at]))
    table = tmp_path / "fidelity_runs.csv"
    table.write_text("# commit abc\n" + old.to_csv(index=False))
    h, _ = F.carry_over(pd.DataFrame(), pd.DataFrame(), table)
    got = {(s, q): (v, e) for s, q, v, e in zip(h["seed"], h["quantity"], h["value"], h["se"])}
    assert got[(1, "chain_angle")][0] == 43.0 and np.isnan(got[(1, "chain_angle")][1])  # tabled before: no error
    assert got[(1, "vtheta_decay")] == (4.0, 0.1) and got[(2, "chain_angle")] == (41.0, 0.1)
    assert got[(3, "chain_angle")] == (42.0, 0.1)  # tabled at the change itself: measured with it


def test_every_headline_label_is_a_row_the_report_writes():
    """run_headlines finds a headline by the report's row label; a renamed row would turn its column silently NaN.
    The golden report (tests/golden) has every row but the chain angle (its synthetic run has no contacts)."""
    from pathlib import Path

    from postproc.fidelity import HEADLINES

    golden = pd.read_csv(Path(__file__).resolve().parent / "golden" / "report" / "numbers.csv")
    missing = {h.key for h in HEADLINES if h.label not in set(golden["quantity"])}
    assert missing == {"chain_angle"}


def test_every_headline_figures_title_and_labels_stay_inside_the_figure():
    """The titles are the longest text (label, paper value, role); a line past the right edge is lost in the PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from postproc.fidelity import HEADLINES

    F = _fidelity_script()
    tab = pd.DataFrame(dict(setting=["band grain friction 0.6, base friction 0.6", "band"], n_seeds=[1, 4],
                            mean=[0.1, 0.2], error=[0.01, np.nan], verdict=["agrees", "outside"]))
    for h in HEADLINES:
        fig = F.headline_figure(h, tab.assign(quantity=h.key))
        fig.canvas.draw()
        r = fig.canvas.get_renderer()
        box = fig.bbox
        ax = fig.axes[0]
        texts = [ax.title, ax.xaxis.label, *ax.get_yticklabels()]
        for t in texts:
            e = t.get_window_extent(r)
            assert box.x0 - 0.5 <= e.x0 and e.x1 <= box.x1 + 0.5, (h.key, t.get_text(), e, box)
        plt.close(fig)
    # a sign headline (D_rt: values ~1e-5 d^2/s, the paper's entry only a sign) is drawn at the values' scale
    sign = next(h for h in HEADLINES if h.kind == "sign")
    small = tab.assign(quantity=sign.key, mean=[-3e-5, 1e-6], error=[1e-5, 1e-5])
    fig = F.headline_figure(sign, small)
    lo, hi = fig.axes[0].get_xlim()
    assert 5e-5 <= hi <= 1e-4 and lo == -hi
    plt.close(fig)


def test_a_run_directorys_analysis_or_report_made_before_a_change_is_made_again(tmp_path, monkeypatch):
    """collect would read an analysis or report made before an ERROR_CHANGED commit as if measured at HEAD."""
    F = _fidelity_script()
    change = F.ERROR_CHANGED["chain_angle"]
    before, head = _short_rev(F, f"{change}^"), _short_rev(F, "HEAD")
    (tmp_path / "analysis").mkdir()
    (tmp_path / "report").mkdir()
    assert F.made_at(tmp_path, "analysis") == "" == F.made_at(tmp_path, "report")  # no stamp: made again
    assert "chain_angle" in F.changed_since("") and "D_rt_far" in F.changed_since("")
    (tmp_path / "analysis" / "analysis.json").write_text(json.dumps(dict(commit=before)))
    (tmp_path / "report" / "report.md").write_text(f"Generated 2026-12-25 by `couette report` (commit {head}) from")
    assert F.made_at(tmp_path, "analysis") == before and F.made_at(tmp_path, "report") == head
    assert "chain_angle" in F.changed_since(before) and F.changed_since(head) == []
    assert "chain_angle" in F.changed_since(head + "-dirty")  # made by uncommitted code: made again
    # a stage made by a commit this clone does not know (newer code than a campaign's clone): kept, not made again
    for stamp in ("0123abc", "0123abc-dirty"):
        (tmp_path / "analysis" / "analysis.json").write_text(json.dumps(dict(commit=stamp)))
        (tmp_path / "report" / "report.md").write_text(f"Generated by `couette report` (commit {stamp}) from")
        assert F.stale_since(tmp_path, "analysis") == [] == F.stale_since(tmp_path, "report"), stamp
    (tmp_path / "analysis" / "analysis.json").write_text(json.dumps(dict(commit=before)))
    (tmp_path / "report" / "report.md").write_text(f"Generated by `couette report` (commit {head}-dirty) from")
    assert "chain_angle" in F.stale_since(tmp_path, "analysis") and "chain_angle" in F.stale_since(tmp_path, "report")
    (tmp_path / "report" / "report.md").write_text(f"Generated by `couette report` (commit {head}) from")
    monkeypatch.setattr(F, "ERROR_CHANGED", {"D_ratio": "0000000"})  # a change this clone does not know
    assert F.changed_since(head) == ["D_ratio"]
    # a quantity in both tables: its estimator's change counts even when its error's change is older
    monkeypatch.setattr(F, "ESTIMATOR_CHANGED", {"D_rt_far": "0000000"})
    monkeypatch.setattr(F, "ERROR_CHANGED", {"D_rt_far": change})
    assert F.changed_since(head) == ["D_rt_far"]
