"""Resume a shear stopped inside its LAMMPS deck from its last whole chunk.

The shear deck writes shear.a.restart / shear.b.restart alternately at every chunk boundary (steps that are
multiples of the chunk, and so of a trace row). A shear stopped part-way (killed, the machine stopped) resumes
from the newest readable one, at step S: torque_shear.dat and shear_trace.dat keep their rows up to S, and
in.shear_resume.lmp (render.render_shear_resume_deck) shears on from S on the same clock, through what is left of
the minimum and the chunks left under the maximum, with the same chunk test. Its records then replace the stopped
deck's: log.shear.lammps becomes the resumed deck's log (the stopped one is kept as log.shear.stopped.lammps) and
the resumed chunk means are appended, so the stage reads as one shear. It is then extended and checked as a fresh
shear is (stage.run_checked_stage). The stage record's wall_s and steps are the whole shear's: the resumed part's
plus the stopped deck's up to its restart (stopped_part_s, logs.with_stopped_part: its 'Loop time' lines for the
runs that ended there, and the steps of a run cut by the stop at the resumed part's speed), with resumed_from and
resumed_at_step; a resumed shear whose runner stopped after its deck is completed the same way (stage.finish_shear).

Each step can be interrupted in turn: the resumed deck writes the same restarts, and what an interrupted resume
wrote (torque_shear.resume.dat, shear_trace.resume.dat) is folded in first. LAMMPS only.
"""
from __future__ import annotations

import os
import shutil
from pathlib import Path

from ..render import render_shear_resume_deck
from ..rundir import SHEAR_RESTARTS, SHEAR_RESUMED, SHEAR_STOPPED_LOG, RunDir
from ..scene import Scene
from .errors import LammpsError
from .extend import data_rows, truncate_rows
from .launch import run_stage
from .logs import parse_log, with_stopped_part
from .restarts import latest_restart
from .stage import extend_and_check, reject_state, run_checked_stage, shear_state_current

STAGE = "shear_resume"  # in.shear_resume.lmp, log.shear_resume.lammps


def can_resume_shear(run_dir) -> bool:
    """Whether a shear stopped inside its deck left a chunk restart to go on from.

    Parameters
    ----------
    run_dir : str or Path
        The run directory.

    Returns
    -------
    bool
        True when the shear has no record and no steady.restart, its log has no end ('Total wall time') and a
        shear restart (rundir.SHEAR_RESTARTS) no older than prepared.restart and in.shear.lmp exists (one older
        belongs to an earlier packing or deck).
    """
    rd = RunDir(run_dir)
    log = rd.log("shear")
    fresh = [n for n in SHEAR_RESTARTS if shear_state_current(rd.path, n)]  # else another packing's or deck's
    return (rd.timing("shear") is None and not (rd.path / "steady.restart").exists() and log.is_file()
            and not parse_log(log.read_text(errors="replace"))["finished"] and bool(fresh))


def fold_resumed_records(run_dir) -> None:
    """Append what a resumed shear deck wrote (SHEAR_RESUMED) to the shear's own records, idempotently.

    Rows at or before the shear file's last step are skipped; a row cut short by a kill is dropped.

    Parameters
    ----------
    run_dir : str or Path
        The run directory.
    """
    path = Path(run_dir)
    for src, dst in SHEAR_RESUMED.items():
        if not (path / src).is_file():
            continue
        kept = data_rows(path / dst)
        last = int(kept[-1].split()[0]) if kept else -1
        new = [r for r in data_rows(path / src) if r.endswith("\n") and len(r.split()) == 3 and int(r.split()[0]) > last]
        with (path / dst).open("a") as fh:
            fh.write("".join(new))
        (path / src).unlink()


def _chunk_at(path: Path, step: int) -> tuple[float, float]:
    """The mean torque and pressure of the chunk that ended at `step` (torque_shear.dat's 6 digits).

    Raises LammpsError when no row is at `step`: the first chunk test after the resume would have nothing to
    compare with.
    """
    for row in data_rows(path):
        s, torque, pressure = row.split()
        if int(s) == step:
            return float(torque), float(pressure)
    raise LammpsError(f"{path} has no chunk mean at step {step}, where the shear resumes past its minimum")


def _resume_deck(scene: Scene, path: Path, name: str, step: int) -> str:
    """in.shear_resume.lmp's text from the restart `name` at `step`; LammpsError when the records cannot carry it
    (a step off the chunk grid: rendered with other settings; a chunk mean the first test needs is missing)."""
    chunk, low = scene.steady_chunk_steps, scene.shear_min_steps
    if step % chunk:
        raise LammpsError(f"{path / name} is at step {step}, not a whole number of {chunk}-step chunks")
    if step < low:
        return render_shear_resume_deck(scene, name, step)
    torque, pressure = _chunk_at(path / "torque_shear.dat", step)
    before = _chunk_at(path / "torque_shear.dat", step - chunk) if step > low else None
    return render_shear_resume_deck(scene, name, step, torque, pressure, before)


def resume_shear(scene: Scene, run_dir, ranks: int = 1, launcher: str = "mpirun", echo: bool = True) -> dict:
    """Continue a shear stopped inside its deck from its newest chunk restart, then extend and check it.

    Parameters
    ----------
    scene : Scene
        The run's validated scene (run.engine = lammps).
    run_dir : str or Path
        The run directory (can_resume_shear is true).
    ranks, launcher, echo : int, str, bool
        MPI ranks, launcher (mpirun or srun), echo the engine's screen output: as for launch.run_stage.

    Returns
    -------
    dict
        The shear stage's record, as stage.run_checked_stage returns it (wall_s and steps: the whole shear's,
        the stopped deck's share up to S as stopped_part_s), plus resumed_from (restart file name) and
        resumed_at_step (its step S).

    Raises
    ------
    LammpsError
        The resumed deck failed (its error line in the message); CheckFailed when the shear's checks reject it
        (as for a fresh shear). With no readable chunk restart, or records that cannot carry the resume, the shear
        runs again from the prepared packing instead (its record then has no resumed_at_step).
    """
    rd = RunDir(run_dir)
    if scene.config["run"]["engine"] != "lammps":
        raise ValueError(f"run.engine = {scene.config['run']['engine']}: a stopped shear resumes on lammps only")
    fold_resumed_records(rd.path)  # an interrupted resume's chunk means, before its restarts are used
    try:
        name, step = latest_restart(rd.path, SHEAR_RESTARTS)
        deck = _resume_deck(scene, rd.path, name, step)
    except LammpsError as exc:  # nothing to go on from: the shear starts again, as it did before it could resume
        print(f"couette run: warning: the stopped shear cannot resume ({exc}); shearing again from the packing")
        return run_checked_stage(scene, rd.path, "shear", ranks=ranks, launcher=launcher, echo=echo)
    for f in SHEAR_RESUMED.values():
        truncate_rows(rd.path / f, step)
    print(f"couette run: the shear stopped; resuming it from {name} at step {step} "
          f"({step * scene.dt / scene.wheel_period:.2f} revolutions)")
    (rd.path / f"in.{STAGE}.lmp").write_text(deck)
    stopped_log = rd.path / SHEAR_STOPPED_LOG if (rd.path / SHEAR_STOPPED_LOG).exists() else rd.log("shear")
    stopped_text = stopped_log.read_text(errors="replace")
    try:
        result = run_stage(rd.path, STAGE, ranks=ranks, launcher=launcher, expect_atoms=scene.n_atoms, echo=echo,
                           total_steps=scene.shear_max_steps)
    except LammpsError:
        reject_state(rd.path)
        raise
    if not (rd.path / SHEAR_STOPPED_LOG).exists():  # a copy, then one rename: log.shear.lammps is never missing
        shutil.copyfile(rd.log("shear"), rd.path / SHEAR_STOPPED_LOG)
    os.replace(rd.log(STAGE), rd.log("shear"))
    fold_resumed_records(rd.path)
    result["stage"] = "shear"
    result = with_stopped_part(result, stopped_text, step, scene.n_atoms)
    record = {"stage": "shear", "ranks": ranks, **{k: result[k] for k in ("wall_s", "steps", "atoms", "atom_steps_per_s")}}
    record = extend_and_check(scene, rd, result, record, ranks, launcher, echo)
    return {**record, "stopped_part_s": result["stopped_part_s"], "resumed_from": name, "resumed_at_step": step}
