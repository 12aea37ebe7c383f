"""Fidelity to the experiment: make (or reuse) seed ensembles of `band` and its convergence legs, then
tabulate every headline number beside the paper (postproc.fidelity) and draw one figure per headline.

    python benchmarks/fidelity.py --plan                 # the runs, their steps and predicted CPU, nothing run
    python benchmarks/fidelity.py --make --only band     # run what is missing (in order), then tabulate
    python benchmarks/fidelity.py                         # tabulate the finished runs only

Runs live in --runs (default benchmarks/out/fidelity/<setting>-s<seed>/, never committed); the tables go to
--results (default benchmarks/results/): fidelity_runs.csv (one row per run and headline, with the run's
state diagnostics), fidelity.csv (per setting: mean over seeds, error of the mean, verdict against the paper),
fidelity_convergence.csv (per leg: change from the base setting and whether it is within noise),
fidelity_seed_scatter.csv (per quantity: the seed scatter pooled over settings, which floors every setting's
error, against the runs' median own error) and fidelity_<quantity>.png. Each CSV's first line is a comment with the commit and the command that made it.
Runs of the committed fidelity_runs.csv that have no directory in --runs are carried over (--carry, column
table_commit), so tabulating on a machine that lacks earlier run directories keeps their rows, and --make does not
make them again (--remake does).
"""
from __future__ import annotations

import argparse
import json
import re
import shlex
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pandas as pd

from inputs.rundir import RunDir
from inputs.scene import Scene, load_config, parse_set
from postproc.fidelity import HEADLINES, convergence, scatter_group, seed_scatter, summarise
from postproc.fidelity_runs import deck_digest, run_deck_digest, run_rows
from postproc.provenance import head_commit

ROOT = Path(__file__).resolve().parents[1]
PRESET = "band"  # every setting is the band preset with these overrides (section.key=value, comma-separated)
# band ships base friction 0.3, calibrated on v_theta(r); "band base friction 0" is the uncalibrated setting
_SETTINGS_TABLE = """
band:
band R_i 20 d: geometry.wheel_radius=20.0,geometry.ring_radius=44.0
band production x2: protocol.production_s=2000.0
band ring +12 d: geometry.ring_radius=80.6
band wheel /2: drive.wheel_speed=0.075
band wheel /4: drive.wheel_speed=0.0375
band base friction 0: contact.base_friction=0.0
band base friction 0, R_i 20 d: contact.base_friction=0.0,geometry.wheel_radius=20.0,geometry.ring_radius=44.0
band grain friction 0.8: contact.friction=0.8
band base friction 0.6: contact.base_friction=0.6
band grain friction 0.8, base friction 0.6: contact.friction=0.8,contact.base_friction=0.6
band grain friction 0.6, base friction 0.6: contact.friction=0.6,contact.base_friction=0.6
band area fraction 0.85: grains.area_fraction=0.85
band area fraction 0.87: grains.area_fraction=0.87
band area fraction 0.84: grains.area_fraction=0.84
band area fraction 0.845: grains.area_fraction=0.845
band tooth gap 0: walls.tooth_gap=0.0
band tooth gap 0, area fraction 0.837: walls.tooth_gap=0.0,grains.area_fraction=0.837
band size spread 0.15: grains.size_spread=0.15
"""
SETTINGS = {name.strip(): sets.strip() for name, sets in
            (line.split(":", 1) for line in _SETTINGS_TABLE.strip().splitlines())}
# convergence legs: leg name -> (base setting, the setting that varies one thing from it)
_LEGS_TABLE = """
wheel radius 44.6 -> 20 d: band | band R_i 20 d
production x2: band | band production x2
annulus width 24 -> 36 d: band | band ring +12 d
wheel speed /2 (I /2): band | band wheel /2
wheel speed /4 (I /4): band | band wheel /4
base friction 0.3 -> 0 (calibration): band | band base friction 0
wheel radius 44.6 -> 20 d, base friction 0: band base friction 0 | band base friction 0, R_i 20 d
grain friction 0.5 -> 0.8 (calibration): band | band grain friction 0.8
base friction 0.3 -> 0.6 (calibration): band | band base friction 0.6
base friction 0.3 -> 0.6 at grain friction 0.8 (calibration): band grain friction 0.8 | band grain friction 0.8, base friction 0.6
grain friction 0.5 -> 0.6 at base friction 0.6 (calibration): band base friction 0.6 | band grain friction 0.6, base friction 0.6
area fraction 0.86 -> 0.85 (calibration): band | band area fraction 0.85
area fraction 0.86 -> 0.87 (calibration): band | band area fraction 0.87
area fraction 0.86 -> 0.84 (calibration): band | band area fraction 0.84
area fraction 0.86 -> 0.845 (calibration): band | band area fraction 0.845
tooth gap 0.9 -> 0 d (calibration): band | band tooth gap 0
tooth gap 0.9 -> 0 d at band's pressure (area fraction 0.837): band | band tooth gap 0, area fraction 0.837
size spread 0 -> 0.15 (calibration, the small grains' order): band | band size spread 0.15
"""
# the seed scatter that floors a setting's error is pooled over the settings of one wheel radius (a smaller wheel
# has fewer grains per bin and scatters more: R_i 20 d's two seeds differ ~10x more in D_rr/gamma-dot per bin than
# band's five)
SCATTER_GROUPS = {name: next((f"R_i {x.split('=')[1]} d" for x in sets.split(",") if x.startswith("geometry.wheel_radius=")),
                             "R_i 44.6 d") for name, sets in SETTINGS.items()}
LEGS = {leg.strip(): tuple(s.strip() for s in pair.split("|")) for leg, pair in
        (line.split(": ", 1) for line in _LEGS_TABLE.strip().splitlines())}
SEEDS = {"band": [2004, 777, 31, 4242, 1234, 99, 5150, 8128, 6161, 7272], "default": [2004, 777],
         # band's 6th to 8th: D_rt's sign is undecided at 5 (a 2-sigma sign at the pooled scatter needs ~10); 9th,
         # 10th: the four carried seeds' D_rt predates the 0.125 d flow removal (f1f3447) and is dropped
         "band production x2": [2004, 31],  # 31: a band seed whose run directory (its state) is at hand
         "band area fraction 0.85": [2004, 777, 31, 4242],  # fits the profile as band does; D_tt verdict differs
         # touching teeth leave no notches, so 0.86 packs denser (P 121-123); 0.837 is meant to give band's P
         "band tooth gap 0, area fraction 0.837": [2004]}
# settings that differ from another only after the shear (same prepare and shear decks): a finished run of the
# other setting with the same seed gives them its prepare and shear stages, copied when the decks are
# byte-identical (LAMMPS on the same ranks repeats a run to the bit), so only the production runs
SHARES_STATE_WITH = {"band production x2": "band"}
STATE_FILES = ("prepared.restart", "system.data", "log.prepare.lammps", "timing.prepare.json",
               "steady.restart", "log.shear.lammps", "shear_trace.dat", "torque_shear.dat", "timing.shear.json")
AFTER_SHEAR = {"protocol": ("production_s",)}  # config keys that only the production reads
STATE_MARK = "state_from.txt"  # written into a run whose prepare and shear were copied (names the source)


def _before_shear(d: Path) -> dict:
    """A rendered run's config (keys added since it was rendered filled in, RunDir.config) without the AFTER_SHEAR
    keys: what the prepare and shear stages see."""
    cfg = RunDir(d).config()
    for section, keys in AFTER_SHEAR.items():
        for k in keys:
            cfg.get(section, {}).pop(k, None)
    return cfg


def run_dir(runs: Path, setting: str, seed: int) -> Path:
    return runs / f"{setting.replace(' ', '_').replace('/', 'div').replace('+', 'p').replace(',', '')}-s{seed}"


def overrides(setting: str, seed: int) -> list[str]:
    """The setting's --set items plus its seed."""
    return [*filter(None, SETTINGS[setting].split(",")), f"protocol.seed={seed}"]


def scene_for(setting: str, seed: int) -> Scene:
    return Scene(load_config(PRESET, overrides=parse_set(overrides(setting, seed))))


def finished(d: Path) -> bool:
    return (d / "report" / "numbers.csv").is_file()


def _couette(*args: str, log: Path) -> None:
    cmd = [sys.executable, "-m", "postproc.cli", *args]
    with log.open("a") as fh:
        fh.write("$ " + shlex.join(cmd) + "\n")
        fh.flush()
        rc = subprocess.run(cmd, stdout=fh, stderr=subprocess.STDOUT, cwd=ROOT).returncode
    if rc != 0:
        tail = log.read_text(errors="replace").splitlines()[-5:]
        raise RuntimeError(f"{shlex.join(args[:2])} failed (rc {rc}); {log}:\n  " + "\n  ".join(tail))


def reuse_state(d: Path, src: Path) -> str:
    """Copy src's prepare and shear stages (STATE_FILES) into the rendered run d when both runs' prepare and
    shear decks and run.yaml are byte-identical, their configs equal but for AFTER_SHEAR, src's stages ran on
    d's ranks and d has neither stage yet; marks d (STATE_MARK). Returns "" when it copied, else why not."""
    files = ("in.prepare.lmp", "in.shear.lmp", "run.yaml", "scene.json")
    if not all((d / f).is_file() and (src / f).is_file() for f in files):
        return "a deck, run.yaml or scene.json is missing"
    if any((d / f).read_bytes() != (src / f).read_bytes() for f in files[:3]):
        return "the prepare or shear deck or run.yaml differs"
    if _before_shear(d) != _before_shear(src):
        return "the configs differ before the production"
    missing = [f for f in STATE_FILES if not (src / f).is_file()]
    if missing:
        return f"{src.name} lacks {', '.join(missing)}"
    ranks = RunDir(d).config()["run"]["ranks"]
    if any(json.loads((src / f"timing.{s}.json").read_text()).get("ranks") != ranks for s in ("prepare", "shear")):
        return f"{src.name}'s stages ran on other ranks than {ranks}"
    if any((d / f).exists() for f in ("prepared.restart", "steady.restart")):
        return "it has its own prepare or shear outputs"
    for f in STATE_FILES:
        shutil.copy2(src / f, d / f)
    (d / STATE_MARK).write_text(f"{src}\n")
    return ""


def make_run(d: Path, setting: str, seed: int, runs: Path | None = None) -> None:
    """Render (unless rendered), run every stage (resuming a stopped production), analyse, report one run;
    with `runs`, a setting of SHARES_STATE_WITH starts from the other setting's finished shear (reuse_state)."""
    log = d.parent / f"{d.name}.log"
    if not (d / "scene.json").is_file():
        set_args = [a for s in overrides(setting, seed) for a in ("--set", s)]
        _couette("render", "--preset", PRESET, *set_args, "--out", str(d), log=log)
    if runs is not None and setting in SHARES_STATE_WITH:
        src = run_dir(runs, SHARES_STATE_WITH[setting], seed)
        why = reuse_state(d, src) if finished(src) else f"{src.name} has not finished"
        with log.open("a") as fh:
            fh.write(f"# prepare and shear stages copied from {src} (decks byte-identical)\n" if not why else
                     f"# prepare and shear not copied from {src}: {why}\n")
    if not (d / "traj.dcd").is_file():
        _couette("run", str(d), "--quiet", "--resume-if-stopped", log=log)
    if not (d / "analysis" / "diffusivity.csv").is_file():
        _analyze(d, log)
    _report(d, log)


def _analyze(d: Path, log: Path) -> None:
    """`couette analyze` of one run into d/analysis."""
    _couette("analyze", "--config", str(d / "run.yaml"), "--out", str(d / "analysis"), log=log)


def _report(d: Path, log: Path) -> None:
    """`couette report` of one run into d/report (the profile figure only)."""
    _couette("report", str(d), "--out", str(d / "report"), "--no-walk", "--no-events", "--figures", "VvsR", log=log)


def made_at(d: Path, stage: str) -> str:
    """The commit that made a run's analysis (analysis/analysis.json's "commit") or report (report/report.md's
    "(commit ...)"); "" when it has no stamp (made before stamps were written)."""
    if stage == "analysis":
        f = d / "analysis" / "analysis.json"
        return str(json.loads(f.read_text()).get("commit", "")) if f.is_file() else ""
    f = d / "report" / "report.md"
    m = re.search(r"\(commit ([0-9a-f]{4,40}(?:-dirty)?)\)", f.read_text()) if f.is_file() else None
    return m.group(1) if m else ""


def changed_since(commit: str) -> list[str]:
    """The quantities whose estimator or error changed (ESTIMATOR_CHANGED, ERROR_CHANGED) after `commit`; every
    one for "" or a commit this clone does not know, so that an unstamped analysis or report is made again."""
    return sorted({q for changes in (ESTIMATOR_CHANGED, ERROR_CHANGED)  # a quantity may be in both, each its commit
                   for q, change in changes.items() if _before(commit, change)})


def stale_since(d: Path, stage: str) -> list[str]:
    """changed_since for a run's analysis or report (made_at), except that a stage stamped with a commit this
    clone does not know is kept (made by newer code, e.g. main's while this clone runs a campaign: an older clone
    must not overwrite it) and said so."""
    stamp = made_at(d, stage)
    if stamp and not _known(stamp.removesuffix("-dirty")):
        print(f"fidelity: {d.name}'s {stage} was made by commit {stamp}, unknown to this clone: kept", flush=True)
        return []
    return changed_since(stamp)


def _known(commit: str) -> bool:
    """Whether this clone has `commit`."""
    return subprocess.run(["git", "cat-file", "-e", f"{commit}^{{commit}}"], cwd=ROOT, capture_output=True).returncode == 0


def _same_state_decks(scene: Scene, src: Path) -> bool:
    """Whether src's prepare and shear decks are the ones `scene` renders (reuse_state's first test; a run made
    before a change to those decks cannot lend its state)."""
    from inputs.render import render_decks

    decks = render_decks(scene)
    return all((src / f"in.{st}.lmp").is_file() and (src / f"in.{st}.lmp").read_text() == decks[st]
               for st in ("prepare", "shear"))


def plan(runs: Path, todo: list[tuple[str, int]], table: Path | None = None, remake: bool = False) -> pd.DataFrame:
    """Each run's predicted cost from `couette plan`'s model (inputs.plan; shear at its maximum length),
    recalibrated on the timing files of every finished run in `runs` (not only those in todo, so that
    `--only X` with nothing of X finished still predicts from the band runs; runs whose prepare and shear were
    copied are left out) when there are any. A setting of SHARES_STATE_WITH costs its production only when the
    other setting's run of the same seed has finished or comes before it in todo (make_run is then expected to
    copy its prepare and shear: the finished run's prepare and shear decks are the ones the setting renders), in
    full otherwise;
    `state` says which, and for a finished run what happened (its STATE_MARK). With `table` (an earlier
    fidelity_runs.csv), column measured_min is the mean LAMMPS wall minutes its runs of the setting took (NaN when
    it has none), to check the model against when no run directory is here to recalibrate it, and `tabled` marks
    the runs it holds (main skips them unless `remake`); `current` is "yes" when a run's decks (its directory's, or
    the earlier table's digest, column decks) are the ones its setting renders now, "no" when it predates a deck
    change, "" when there is nothing to compare."""
    from inputs.plan import make_plan
    from inputs.throughput import calibrate, default_throughput

    done = sorted(d for d in runs.glob("*-s*") if d.is_dir() and finished(d) and not (d / STATE_MARK).exists())
    try:
        tp = calibrate(done) if done else default_throughput()
    except (ValueError, FileNotFoundError, KeyError):
        tp = default_throughput()
    held = tabled(table)  # read once
    old = read_runs_table(table) if table is not None and Path(table).is_file() else pd.DataFrame()
    digests = (dict(zip(zip(old["setting"], old["seed"].astype(int)), old["decks"].fillna("")))
               if "decks" in old.columns else {})
    rows = []
    for k, (setting, seed) in enumerate(todo):
        sc = scene_for(setting, seed)
        p = make_plan(sc, throughput=tp)
        src, d = SHARES_STATE_WITH.get(setting), run_dir(runs, setting, seed)
        if finished(d):
            copied = (d / STATE_MARK).exists()
        elif src is None:
            copied = False
        elif finished(run_dir(runs, src, seed)):
            copied = _same_state_decks(sc, run_dir(runs, src, seed))
        else:  # made before it in this --make (a run the table holds is skipped unless --remake)
            copied = (src, seed) in todo[:k] and (remake or (src, seed) not in held)
        stages = ("produce",) if copied else ("total",)
        rows.append(dict(setting=setting, seed=seed, atoms=sc.n_atoms, done=finished(d),
                         tabled=(setting, seed) in held and not remake,
                         current=_current(sc, d, digests.get((setting, seed), "")),
                         state=f"copied from {src}" if copied else "own",
                         cpu_h=sum(p["cpu_s"][st] for st in stages) / 3600,
                         wall_min=sum(p["wall_s"][st] for st in stages) / 60))
    tab = pd.DataFrame(rows)
    walls = old.groupby("setting")["wall_min"].mean() if "wall_min" in old.columns else pd.Series(dtype=float)
    tab["measured_min"] = tab["setting"].map(walls).astype(float)
    rest = tab[~tab["done"] & ~tab["tabled"]]
    print(f"fidelity: {len(tab)} runs, {int(tab['done'].sum())} finished here, {int((tab['tabled'] & ~tab['done']).sum())} "
          f"more in the earlier table; the rest (couette plan's model, "
          f"{tp.source}): {rest['wall_min'].sum():.0f} wall minutes on 2 ranks, {rest['cpu_h'].sum():.1f} CPU hours")
    print(tab.to_string(index=False, float_format=lambda v: f"{v:.1f}"))
    return tab


def _current(scene: Scene, d: Path, tabled_digest: str) -> str:
    """'yes' when the run's decks (its directory's, else the earlier table's digest) are the ones `scene` renders
    now, 'no' when they differ (the run predates a deck change), '' when neither is at hand."""
    from inputs.render import render_decks

    have = (run_deck_digest(d) if finished(d) else "") or tabled_digest
    return "" if not have else ("yes" if have == deck_digest(render_decks(scene)) else "no")


def read_runs_table(table: Path) -> pd.DataFrame:
    """An earlier per-run table (fidelity_runs.csv), its decks digests kept as text (an all-digit digest, or one
    like '12e4…', would otherwise be read as a number)."""
    return pd.read_csv(table, comment="#", dtype={"decks": str, "table_commit": str})


def tabled(table: Path | None) -> set[tuple[str, int]]:
    """The (setting, seed) runs an earlier per-run table (fidelity_runs.csv) holds; empty without one."""
    if table is None or not Path(table).is_file():
        return set()
    old = pd.read_csv(table, comment="#")
    return set(zip(old["setting"], old["seed"].astype(int))) if len(old) else set()


def collect(runs: Path, todo: list[tuple[str, int]]) -> tuple[pd.DataFrame, pd.DataFrame]:
    heads, diags = [], []
    for setting, seed in todo:
        d = run_dir(runs, setting, seed)
        if finished(d):
            log = d.parent / f"{d.name}.log"
            analysed = bool(stale_since(d, "analysis"))  # its CIs may have changed too
            if analysed:
                print(f"fidelity: {d.name}'s analysis predates an estimator change: making it again", flush=True)
                _analyze(d, log)
            later = stale_since(d, "report")
            if later or analysed:  # a report reads the analysis: made again after it
                print(f"fidelity: {d.name}'s report predates the change of {later or 'its analysis'}: making it "
                      "again", flush=True)
                _report(d, log)
            h, g = run_rows(d, setting, seed)
            heads.append(h)
            diags.append(g)
    return (pd.concat(heads, ignore_index=True) if heads else pd.DataFrame(),
            pd.DataFrame(diags))


def _header(argv: list[str]) -> str:
    return f"# commit {head_commit()}; python benchmarks/fidelity.py {shlex.join(argv)}\n"


HEAD_COLUMNS = ("setting", "seed", "quantity", "value", "se")


def carry_over(heads: pd.DataFrame, diags: pd.DataFrame, table: Path | None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Add to the runs collected on this machine (heads, diags as collect returns them) every run of an earlier
    per-run table (fidelity_runs.csv) that is not among them, so that tabulating on a machine that lacks some run
    directories keeps their measured rows instead of dropping them. A run found on disk replaces its rows in the
    table. Carried runs keep the commit of the table they came from (column table_commit; the table's header
    commit when it has no such column)."""
    if table is None or not Path(table).is_file():
        return heads, diags
    old = read_runs_table(table)
    if old.empty:
        return heads, diags
    if "table_commit" not in old.columns:
        first = Path(table).read_text().split("\n", 1)[0]
        old["table_commit"] = first.split(";")[0].removeprefix("# commit").strip() if first.startswith("#") else ""
    here = set(zip(heads.get("setting", []), heads.get("seed", [])))
    old = old[[(s, int(n)) not in here for s, n in zip(old["setting"], old["seed"])]]
    if old.empty:
        return heads, diags
    stale = _tabled_before(old, ESTIMATOR_CHANGED)
    if stale.any():
        print(f"fidelity: {int(stale.sum())} carried rows dropped: "
              f"{sorted(set(old.loc[stale, 'quantity']))} changed estimator since their table (ESTIMATOR_CHANGED)")
    no_error = _tabled_before(old, ERROR_CHANGED) & ~stale & old["se"].notna()  # once: a re-carried row has none
    if no_error.any():
        old = old.assign(se=old["se"].where(~no_error))
        print(f"fidelity: {int(no_error.sum())} carried rows keep their value, not their error: "
              f"{sorted(set(old.loc[no_error, 'quantity']))} changed error since their table (ERROR_CHANGED)")
    old_heads = old.loc[~stale, list(HEAD_COLUMNS)]
    old_diags = old.drop(columns=["quantity", "value", "se"]).drop_duplicates(["setting", "seed"])
    print(f"fidelity: {len(old_diags)} runs carried over from {table} (no run directory here)")
    return _in_order(pd.concat([heads, old_heads], ignore_index=True)), _in_order(pd.concat([diags, old_diags],
                                                                                           ignore_index=True))


# headline -> the commit that changed how it is measured; a carried row of it tabulated before that commit is
# dropped (its run directory is not here to measure it again)
ESTIMATOR_CHANGED = {"chain_angle": "cac6552",  # pooled inside the annulus (the ring-notch bin left out)
                     # over the diffusive bins only (tables.diffusive_band, 5e1be5b), then the flow removed through a
                     # 0.125 d profile (f1f3447: D_rt far -1.7e-5 d^2/s, flow_removal_resolution.md); the other
                     # diffusion headlines move < 0.5% with it (D_tt/shear per bin -0.3%), their carried rows kept
                     "phi_min_far": "f1f3447", "D_rt_far": "f1f3447"}


# headline -> the commit that changed how its run's own error (not its value) is measured; a carried row of it
# tabulated before that commit keeps its value and loses its error (NaN: the setting's error is then the pooled
# seed scatter's floor, postproc.fidelity)
ERROR_CHANGED = {"chain_angle": "90f2403",  # the bins' Birge ratio scales the pooled error (chain_diffusion)
                 # the bootstrap's units: lab sectors at each origin (e0a5f8f, bootstrap.origin_sectors; after sectors
                 # of each grain's first angle, 4972173), joint-resample means over bins and D = k shear-rate slopes
                 **{q: "e0a5f8f" for q in ("D_rr_binmean", "D_tt_binmean", "D_rt_far", "phi_min_far",
                                           "D_rr_over_rate", "D_tt_over_rate", "D_ratio")}}


def _tabled_before(old: pd.DataFrame, changes: dict[str, str]) -> pd.Series:
    """Per row of an earlier per-run table: whether its table_commit lacks its quantity's change (changes: quantity
    -> commit; _before)."""
    stale = pd.Series(False, index=old.index)
    for quantity, change in changes.items():
        rows = old["quantity"] == quantity
        for commit in set(old.loc[rows, "table_commit"].fillna("")):
            stale |= rows & (old["table_commit"].fillna("") == commit) & _before(commit, change)
    return stale


def _before(commit: str, change: str) -> bool:
    """Whether `commit` lacks `change` (change is not an ancestor of it, git merge-base --is-ancestor, so a side
    branch forked before the change lacks it too); True for "", a "-dirty" stamp or a commit this clone does not
    know."""
    return not commit or subprocess.run(["git", "merge-base", "--is-ancestor", change, commit], cwd=ROOT,
                                        capture_output=True).returncode != 0  # 1: lacks it; 128: unknown


def _in_order(df: pd.DataFrame) -> pd.DataFrame:
    """Rows in SETTINGS order, then seed order as SEEDS lists them (the order collect gives)."""
    rank = {s: k for k, s in enumerate(SETTINGS)}
    seed_rank = [SEEDS.get(s, SEEDS["default"]).index(n) if n in SEEDS.get(s, SEEDS["default"]) else 99
                 for s, n in zip(df["setting"], df["seed"])]
    key = pd.DataFrame({"s": df["setting"].map(rank).fillna(len(rank)), "n": seed_rank}, index=df.index)
    return df.loc[key.sort_values(["s", "n"], kind="stable").index].reset_index(drop=True)


def write_csv(df: pd.DataFrame, path: Path, header: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(header + df.to_csv(index=False, float_format="%.6g"))


def figures(summary: pd.DataFrame, out: Path) -> list[Path]:
    """One figure per headline (headline_figure), written to out/fidelity_<key>.png."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    for h in HEADLINES:
        tab = summary[summary["quantity"] == h.key]
        if tab.empty:
            continue
        fig = headline_figure(h, tab)
        path = out / f"fidelity_{h.key}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(path)
    return paths


def headline_figure(h, tab: pd.DataFrame):
    """The paper's value (band = its tolerance) and each setting's mean +- 2 sigma of one headline (tab: its
    summary rows), coloured by verdict."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8.0, 1.6 + 0.45 * len(tab)))
    if h.kind == "relative":
        ax.axvspan(h.paper * (1 - h.tolerance), h.paper * (1 + h.tolerance), color="0.85", label="paper ± tolerance")
        ax.axvline(h.paper, color="k", lw=1)
    elif h.kind == "angle":
        lo, hi = h.paper_range
        ax.axvspan(lo - h.tolerance, hi + h.tolerance, color="0.92", label=f"paper range ± {h.tolerance:g}°")
        ax.axvspan(lo, hi, color="0.8", label="paper range")
    else:
        ax.axvspan(-1e9, 0, color="0.88", label="paper: negative")
    y = np.arange(len(tab))
    colors = {"agrees": "tab:green", "outside": "tab:red", "undecided": "tab:orange"}
    for yi, (_, r) in zip(y, tab.iterrows()):
        ax.errorbar(r["mean"], yi, xerr=2 * r["error"] if np.isfinite(r["error"]) else 0, fmt="o",
                    color=colors.get(r["verdict"], "0.5"), capsize=3)
    ax.set_yticks(y, [f"{s} (n={n})" for s, n in zip(tab["setting"], tab["n_seeds"])])
    if h.kind == "sign":  # h.paper is only the sign (-1): the axis spans the values and their error bars
        m, e = tab["mean"].to_numpy(float), np.nan_to_num(tab["error"].to_numpy(float))
        reach = np.abs(np.concatenate([m - 2 * e, m + 2 * e]))
        span = np.nanmax(reach) if np.isfinite(reach).any() and np.nanmax(reach) > 0 else 1.0
        ax.set_xlim(-1.5 * span, 1.5 * span)
        ax.ticklabel_format(axis="x", style="sci", scilimits=(-3, 3))
    ax.set_ylim(-0.7, len(tab) - 0.3)
    # wrapped to the axes' width (the y labels take the left half of the figure)
    ax.set_title("\n".join(textwrap.wrap(h.label, 60) + textwrap.wrap(f"paper: {h.paper_text}; {h.role}", 60)),
                 fontsize=9)
    ax.set_xlabel("simulated mean over seeds ± 2σ\n(green: agrees, red: outside, orange: undecided)", fontsize=8)
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    return fig


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--make", action="store_true", help="run the missing runs first (in the order listed)")
    p.add_argument("--plan", action="store_true", help="print the runs and their predicted cost, run nothing")
    p.add_argument("--only", nargs="+", metavar="SETTING", choices=sorted(SETTINGS), help="these settings only")
    p.add_argument("--seeds", type=int, default=None, help="at most this many seeds per setting")
    p.add_argument("--runs", type=Path, default=ROOT / "benchmarks" / "out" / "fidelity")
    p.add_argument("--results", type=Path, default=ROOT / "benchmarks" / "results")
    p.add_argument("--carry", type=Path, default=ROOT / "benchmarks" / "results" / "fidelity_runs.csv",
                   help="an earlier per-run table whose runs without a directory in --runs are kept "
                        "(default: the committed one)")
    p.add_argument("--remake", action="store_true",
                   help="with --make, also make the runs the earlier table holds (their rows are then replaced)")
    p.add_argument("--no-carry", dest="carry", action="store_const", const=None,
                   help="tabulate the run directories only")
    args = p.parse_args(argv)
    settings = args.only or list(SETTINGS)
    todo = [(s, seed) for s in settings for seed in SEEDS.get(s, SEEDS["default"])[: args.seeds]]
    plan(args.runs, todo, table=args.carry, remake=args.remake)
    if args.plan:
        return 0
    if args.make:
        held = tabled(args.carry)
        for setting, seed in todo:
            d = run_dir(args.runs, setting, seed)
            if (setting, seed) in held and not args.remake:
                continue  # measured already: its rows are carried over (--remake makes it again)
            if not finished(d):
                print(f"fidelity: making {d.name}", flush=True)
                d.parent.mkdir(parents=True, exist_ok=True)
                make_run(d, setting, seed, runs=args.runs)
    # the tables cover every finished run of every setting, whatever --only and --seeds chose to make, so that a
    # partial --make never replaces the committed tables with a subset
    every = [(s, seed) for s in SETTINGS for seed in SEEDS.get(s, SEEDS["default"])]
    heads, diags = collect(args.runs, every)
    commit = head_commit()
    if not heads.empty:
        diags["table_commit"] = commit
    heads, diags = carry_over(heads, diags, args.carry)
    if heads.empty:
        print("fidelity: no finished run yet")
        return 1
    header = _header(argv)
    summary = summarise(heads, diags, groups=SCATTER_GROUPS)
    conv = convergence(summary, LEGS)
    per_run = heads.merge(diags, on=["setting", "seed"], how="left")
    write_csv(per_run, args.results / "fidelity_runs.csv", header)
    write_csv(summary, args.results / "fidelity.csv", header)
    write_csv(conv, args.results / "fidelity_convergence.csv", header)
    group = heads["setting"].map(lambda st: scatter_group(st, SCATTER_GROUPS)).rename("group")
    scatter = seed_scatter(heads, SCATTER_GROUPS).join(
        heads.groupby([group, heads["quantity"]])["se"].median().rename("median_run_se"))
    scatter["sd_over_run_se"] = scatter["sd"] / scatter["median_run_se"]
    write_csv(scatter.reset_index(), args.results / "fidelity_seed_scatter.csv", header)
    pd.set_option("display.width", 200)
    print(summary.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    if len(conv):
        print(conv.to_string(index=False, float_format=lambda v: f"{v:.3g}"))
    print(diags.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    for path in figures(summary, args.results):
        print(f"fidelity: wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
