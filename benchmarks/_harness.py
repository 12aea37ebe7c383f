"""The benchmarks' one harness: a scene with `section.key=value` overrides, one `run_variant` (render -> run the
stages with the runner's checks -> `couette analyze`), and CPU seconds from the runner's log parser.

Used by dem_speed_error.py, dem_from_state.py, physics_off.py and bench_cross_engine.py (run them as
`python benchmarks/NAME.py`: this folder is then on sys.path, and inputs/postproc come from the installed
project). Overrides are always strings `section.key=value` (inputs.scene.parse_set: the CLI's `--set`),
validated like the CLI's. A run that a physics check stops (inputs.runner.errors.CheckFailed: the stability
halt, lost grains, the inertial-number guard, a packing far above jamming) is a result, recorded in
RUN/stopped.json and not tried again; any other failure (no MPI, a crash, Ctrl-C) propagates.
Times: wall seconds per stage from the stage records; CPU seconds = sum over the engine's loops of
loop time x ranks x its '% CPU use' (LAMMPS's own accounting: other jobs and steal time do not count).
"""
from __future__ import annotations

import argparse
import copy
import json
import os
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pandas as pd

from inputs.build import write_run_dir
from inputs.rundir import STAGES, RunDir
from inputs.runner.errors import CheckFailed
from inputs.runner.logs import loop_totals
from inputs.runner.sequence import run_stages
from inputs.scene import RING_TYPE, WHEEL_TYPE, Scene, load_config, parse_set, validate
from postproc.provenance import head_commit
from postproc.run_scenes import config_differences

WALL_TYPES = (WHEEL_TYPE, RING_TYPE)  # atom types of the wheel's and the ring's glued teeth


# mid: between tiny (R_i = 8, 610 atoms) and small (R_i = 20, 3500 atoms): ~1000 atoms, 60 paper s of production,
# at area fraction 0.82, where this cell stays jammed under shear (P ~ 70-80, I ~ 0.017 on both engines). At the
# presets' 0.80 it unjams now and then (torque and pressure swing 10-100x, I at the steady verdict 0.07-0.3 on
# both engines, so the I <= 0.1 guard trips at random): run that with
#   --set grains.area_fraction=0.80 --set drive.max_inertial_number=0.5, and compare seeds with --scatter.
MID = {
    "name": "mid",
    "geometry": {"wheel_radius": 10.0, "ring_radius": 18.0},
    "grains": {"area_fraction": 0.82},
    # mid's numbers above were measured with pair granular at kn 1e4 (small's contact until 2026-12-14): kept
    "contact": {"pair_style": "granular", "kn": 10000.0},
    "protocol": {"grow_steps": 20000, "relax_steps": 10000, "shear_revolutions": 0.3, "steady_chunk_revolutions": 0.05,
                 "steady_tolerance": 0.15, "max_shear_revolutions": 1.5, "production_s": 60.0},
    "run": {"ranks": 1},
}
BENCH_SCENES = {"mid": ("small", MID), "small": ("small", {"run": {"ranks": 1}}), "tiny": ("tiny", {})}  # name -> (preset, base)


def merged(config: dict, sets: list[str] | tuple[str, ...] = ()) -> dict:
    """A copy of `config` with the `section.key=value` overrides applied (not validated)."""
    out = copy.deepcopy(config)
    for section, values in parse_set(list(sets)).items():
        out.setdefault(section, {}).update(values)
    return out


def scene_from(preset: str, sets: list[str] | tuple[str, ...] = (), base: dict | None = None) -> Scene:
    """The preset, then `base` (a partial config: a named benchmark scene), then the overrides; validated."""
    return Scene(load_config(preset, overrides=merged(base or {}, sets)))


def bench_scene(name: str, engine: str = "lammps", seed: int | None = None, sets: list[str] | None = None) -> Scene:
    """A named benchmark scene (BENCH_SCENES: mid, small on 1 rank, tiny) on `engine`, at `seed` (default: the
    preset's), with the overrides."""
    preset, base = BENCH_SCENES[name]
    extra = [f"run.engine={engine}"] + ([f"protocol.seed={seed}"] if seed is not None else [])
    return scene_from(preset, list(sets or []) + extra, base=base)


def scene_of_run(run_dir: Path, sets: list[str] | tuple[str, ...] = ()) -> Scene:
    """A finished run's scene (its scene.json config) with the overrides, validated."""
    return Scene(validate(merged(RunDir(run_dir).config(), sets)))


def scaled(config: dict, key: str, factor: float) -> str:
    """`section.key=value` setting key to `factor` times its value in `config` (e.g. kn/2 of a state's kn)."""
    section, name = key.split(".")
    return f"{key}={config[section][name] * factor!r}"


def run_dir_name(name: str) -> str:
    """A directory name for a variant; '*' and '/' map apart (kn*4 and kn/4 must not share a run)."""
    return "".join(c if c.isalnum() or c in "-_." else ("x" if c == "*" else "_") for c in name)


def mark_stopped(run: Path, exc: Exception, **info) -> None:
    """Record in RUN/stopped.json that a physics check stopped this run (a result, kept so that a rerun of the
    benchmark does not try it again)."""
    run.mkdir(parents=True, exist_ok=True)
    (run / "stopped.json").write_text(json.dumps({**info, "error": str(exc)}) + "\n")


def stopped(run: Path) -> str | None:
    """The message of the check that stopped RUN (mark_stopped), None if none did."""
    f = Path(run) / "stopped.json"
    return json.loads(f.read_text())["error"] if f.exists() else None


def timings(run: Path) -> dict[str, dict]:
    """A run's stage records by stage (RunDir.timings), a resumed production's (timing.resume.json, the whole
    production's: inputs.runner.resume) as "produce"."""
    out = RunDir(run).timings()
    resumed = out.pop("resume", None)
    if resumed is not None and "produce" not in out:
        out["produce"] = {**resumed, "stage": "produce"}
    return out


def stage_cpu_seconds(run: Path, stage: str = "produce") -> float:
    """CPU seconds of one stage's engine loops (0 if the stage has no log). For a resumed stage: its resumed
    part's loops (log.<stage>.lammps; a production's log.resume.lammps) plus the stopped part's share up to the
    restart (its record's stopped_part_s loop seconds, at the resumed part's CPU seconds per loop second)."""
    record = timings(run).get(stage, {})
    log = RunDir(run).log("resume" if stage == "produce" and "resumed_from" in record else stage)
    if not log.exists():
        return 0.0
    tot = loop_totals(log.read_text(errors="replace"))
    per_loop_s = tot["cpu_s"] / tot["loop_s"] if tot["loop_s"] > 0 else 0.0
    return tot["cpu_s"] + float(record.get("stopped_part_s", 0.0)) * per_loop_s


def cpu_seconds(run: Path, stages=STAGES) -> float:
    """CPU seconds of all the engine loops of a run's stages."""
    return sum(stage_cpu_seconds(run, stage) for stage in stages)


def analyze(run: Path, n_boot: int | None = None) -> None:
    """`couette analyze --config RUN/run.yaml --out RUN/analysis` in a subprocess (variants may run in threads);
    RuntimeError with its output when it fails."""
    cmd = [sys.executable, "-m", "postproc.cli", "analyze", "--config", str(RunDir(run).run_file),
           "--out", str(Path(run) / "analysis")] + (["--n-boot", str(n_boot)] if n_boot else [])
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"couette analyze failed on {run}:\n{proc.stdout[-2000:]}{proc.stderr[-2000:]}")


def analysed(run: Path) -> bool:
    return (Path(run) / "analysis" / "diffusivity.csv").exists()


def result(run: Path) -> dict:
    """A finished run's numbers: run, stopped (None), cpu_s (all stages), timing (stage records by stage),
    profile and diffusivity (the analysis tables, or None before analysis)."""
    run = Path(run)
    a = run / "analysis"
    return {"run": run, "stopped": None, "cpu_s": cpu_seconds(run), "timing": timings(run),
            "profile": pd.read_csv(a / "profile.csv") if (a / "profile.csv").exists() else None,
            "diffusivity": pd.read_csv(a / "diffusivity.csv") if analysed(run) else None}


def _check_same_scene(run: Path, scene: Scene) -> None:
    diff = config_differences(RunDir(run).config(), scene.config)
    if diff:
        raise SystemExit(f"{run}: made with another scene ({', '.join(diff)} differ); give a new output "
                         "directory or remove it")


def _stage_done(rd: RunDir, stage: str) -> bool:
    """Whether `stage` finished: its record (a resumed production's is timing.resume.json) and all its outputs."""
    record = timings(rd.path).get(stage)
    return record is not None and all((rd.path / f).exists() for f in rd.stage_outputs()[stage])


SHEAR_DRIVE = "fix             drive_shear wheel move rotate"


def reshear_drive(deck: Path) -> None:
    """Give a re-shear deck's wheel drive its own fix ID (drive_reshear). The state's restart holds the shear's
    drive_shear, and LAMMPS restores a fix move of the same ID with its original positions and time origin, so
    after `reset_timestep 0` the wheel would jump back to where the state's shear started: the teeth nearly
    line up again, the backing row does not. A new ID starts the rotation from the state's wheel, as
    production's drive_produce does."""
    text = deck.read_text()
    if text.count(SHEAR_DRIVE) != 1:
        raise ValueError(f"{deck}: expected one '{SHEAR_DRIVE}' line")
    deck.write_text(text.replace(SHEAR_DRIVE, SHEAR_DRIVE.replace("drive_shear", "drive_reshear")))


def run_variant(scene: Scene, run: Path, stages=STAGES, state: Path | None = None, analysis: bool = True,
                n_boot: int | None = None, reuse: bool = True, **info) -> dict:
    """Render `scene` into `run`, run `stages` (each checked, its record written as timing.<stage>.json), analyse;
    return result(run), or {"run", "stopped": message} when a physics check stopped it.

    state: a finished run whose system.data and steady.restart this one starts from (as prepared.restart when
    `stages` include shear, a re-shear; else as steady.restart). reuse: keep an analysed or stopped run, and
    stages already finished (their outputs and record exist), after checking that the scene is the same; on
    LAMMPS a stage that stopped part-way (a session's end, a kill) goes on from its last restart, as `couette run
    --resume-if-stopped` does (a re-shear's shear too: its resume deck starts a fresh drive_shear from the
    restart's wheel). reuse=False renders and runs everything afresh. `info` goes into stopped.json.
    """
    run, rd = Path(run), RunDir(run)
    if reuse and rd.has_scene():
        _check_same_scene(run, scene)
        if stopped(run):
            return {"run": run, "stopped": stopped(run)}
        if analysed(run) or not analysis and all(_stage_done(rd, s) for s in stages):
            return result(run)
    fresh = not (reuse and rd.has_scene())
    if fresh:
        if (run / "stopped.json").exists():
            (run / "stopped.json").unlink()
        write_run_dir(scene, run, force=True)
        for st in (*STAGES, "resume"):  # an earlier render's records would pass its stages off as this one's
            rd.timing_file(st).unlink(missing_ok=True)
        if state is not None:
            shutil.copy2(Path(state) / "system.data", rd.data_file)
            shutil.copy2(Path(state) / "steady.restart", run / ("prepared.restart" if "shear" in stages else "steady.restart"))
            if "shear" in stages:
                reshear_drive(run / "in.shear.lmp")
    # the runner resumes a stopped LAMMPS stage; a fresh render's leftovers, and those of a stage after one that
    # runs here, belong to another state and are run over instead
    resumable = scene.config["run"]["engine"] == "lammps" and not fresh
    try:
        for stage in stages:
            if not fresh and _stage_done(rd, stage):
                continue
            # force: a stage that stopped left outputs; resume_if_stopped goes on from its last restart instead
            for _ in run_stages(run, stage=stage, ranks=scene.config["run"]["ranks"], force=True,
                                resume_if_stopped=resumable, echo=False):
                pass  # run_stages writes each stage's record (timing.resume.json for a resumed production)
            resumable = False  # a later stage's leftovers predate the state this stage just made
    except CheckFailed as exc:
        mark_stopped(run, exc, **info)
        return {"run": run, "stopped": str(exc)}
    if analysis:
        analyze(run, n_boot)
    return result(run)


def publish(title: str, command: str, table: str, load: float, out: Path | None = None) -> str:
    """A result table as Markdown: `title`, the command that made it, the load average when it started and the
    table; printed, and written to `out` when given. Returns the text."""
    text = (f"# {title}\n\nMade with\n\n    {command}\n\nLoad average at the start: {load:.1f} on "
            f"{os.cpu_count()} cores.\n\n{table}\n")
    print(text)
    if out:
        Path(out).write_text(text)
    return text


def publish_runs(title: str, script: str, argv: list[str], blocks: list[str], out: Path | None = None) -> str:
    """Per-run Markdown blocks under `title`, headed by the commit and the command (`python benchmarks/SCRIPT ARGV`)
    that made them; printed, and written to `out` when given. Returns the text."""
    text = (f"# {title} (commit {head_commit()})\n\n    python benchmarks/{script} {shlex.join(argv)}\n\n"
            + "\n".join(blocks))
    print(text)
    if out:
        Path(out).write_text(text)
    return text


def runs_parser(doc: str) -> argparse.ArgumentParser:
    """A parser for a benchmark that reads finished run directories: RUN_DIR ... and --out FILE.md (its
    description: the first line of `doc`)."""
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("runs", nargs="+", type=Path, metavar="RUN_DIR")
    ap.add_argument("--out", type=Path, help="also write the table here (Markdown)")
    return ap
