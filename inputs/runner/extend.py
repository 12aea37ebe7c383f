"""The shear goes on, one chunk at a time, while the trend test finds torque or pressure drifting.

The shear deck (shear.in) stops at the first chunk whose mean torque and pressure agree with the previous chunk's.
Those two means lie a quarter revolution apart, so the test passes during a slow transient. In band, at 1.25
revolutions, it passed while the pressure still fell by 6% per half revolution. The trend test
(inputs.steadiness) fits a line to the last half revolution instead. While it finds a drift, or the chunk test
fails, and one more chunk fits under protocol.max_shear_revolutions, `extend_while_drifting` shears one chunk
more.

Each extra chunk runs in.shear_more.lmp (render.render_shear_more_deck) on the shear's own clock, and repeats the
chunk test against the last chunk. Its records are then appended to the shear's: log.shear.lammps,
torque_shear.dat and shear_trace.dat. The stage's outputs then read as if the deck had run those chunks itself.
LAMMPS only: a LIGGGHTS shear is judged as it ended.

While chunks run, the last good state is held as steady.shear.restart, which is not a stage output. A run stopped
then (killed, Ctrl-C) has no steady.restart; `couette run --resume-if-stopped` completes it from the held state
(stage.finish_shear) when that is at the log's last verdict, and else shears again from the prepared packing.
A shear whose deck averaged over other chunks than the scene's (rendered with other chunk settings) is judged
as it is, never extended. An extra chunk that LAMMPS fails (its error line is printed) ends the extension: the
last good state becomes steady.restart again and is judged as it is. A failed physics check (CheckFailed: a
blow-up, lost grains) is raised, with steady.restart back in place for the stage to reject.
"""
from __future__ import annotations

import os
import re
from pathlib import Path

from ..render import render_shear_more_deck
from ..scene import Scene
from ..steadiness import shear_trend, trend_words
from .errors import CheckFailed, LammpsError
from .launch import run_stage
from .logs import steady_state

MORE = "shear_more"  # the stage name: in.shear_more.lmp, log.shear_more.lammps
APPENDED = {"torque_shear.more.dat": "torque_shear.dat", "shear_trace.more.dat": "shear_trace.dat",
            f"log.{MORE}.lammps": "log.shear.lammps"}
MORE_RESTART = "steady.more.restart"  # an extra chunk's state, written by in.shear_more.lmp
HELD_RESTART = "steady.shear.restart"  # the last good state while chunks run; the deck reads it


def extend_while_drifting(scene: Scene, run_dir, result: dict, ranks: int = 1, launcher: str = "mpirun",
                          echo: bool = True) -> dict:
    """Shear one chunk more as often as the chunk test fails or the trend test finds a drift, up to the maximum.

    The maximum is scene.shear_max_steps: a chunk runs only if it ends there or before.

    Parameters
    ----------
    scene : Scene
        The run's validated scene (chunk length, maximum, tolerance, engine).
    run_dir : str or Path
        The run directory after its shear deck ran (log.shear.lammps, torque_shear.dat, shear_trace.dat,
        steady.restart).
    result : dict
        launch.run_stage's record of the shear deck (wall_s, steps, atoms, atom_steps_per_s).
    ranks, launcher, echo : int, str, bool
        As for launch.run_stage.

    Returns
    -------
    dict
        `result` with the extra chunks' wall seconds and steps added, atom_steps_per_s over all of them, and
        extra_chunks (how many ran; 0 when none was needed).

    Raises
    ------
    CheckFailed
        An extra chunk failed a physics check (blow-up, lost grains); steady.restart is then the last good state.
    """
    path = Path(run_dir)
    try:
        result = _extend(scene, path, result, ranks, launcher, echo)
    except CheckFailed:
        _release(path)
        raise
    _release(path)  # not on KeyboardInterrupt or SystemExit: a stopped run must not look sheared
    return result


def _release(path: Path) -> None:
    """The held state back as steady.restart (when chunks ran), leftovers of a failed chunk removed."""
    if (path / HELD_RESTART).exists():
        os.replace(path / HELD_RESTART, path / "steady.restart")
    for f in (*APPENDED, MORE_RESTART):
        (path / f).unlink(missing_ok=True)


def _extend(scene: Scene, path: Path, result: dict, ranks: int, launcher: str, echo: bool) -> dict:
    """extend_while_drifting's loop; an extra chunk that LAMMPS fails ends it (the last good state stands)."""
    tol = scene.config["protocol"]["steady_tolerance"]
    chunk = scene.steady_chunk_steps
    result = {**result, "extra_chunks": 0}
    while True:
        verdict = steady_state((path / "log.shear.lammps").read_text(errors="replace"))
        trend = shear_trend(path, scene.wheel_period / scene.dt, tol)
        if verdict["steady"] and trend["flat"] is not False:
            return result
        step = verdict["step"]
        if step + chunk > scene.shear_max_steps:
            return result
        if step % chunk or _deck_chunk(path) not in (None, chunk):
            print(f"couette run: warning: the shear's deck (in.shear.lmp) averages over other chunks than the "
                  f"scene's {chunk} steps (rendered with other settings): not extended")
            return result
        why = (f"torque or pressure still drifts ({trend_words(trend)})" if verdict["steady"]
               else "chunk means still differ")
        if scene.config["run"]["engine"] != "lammps":
            print(f"couette run: {why}; a LIGGGHTS shear is not extended")
            return result
        print(f"couette run: {why}; shearing one chunk more, to "
              f"{(step + chunk) * scene.dt / scene.wheel_period:.2f} revolutions", flush=True)
        _, torque, pressure = _last_row(path / "torque_shear.dat")
        (path / f"in.{MORE}.lmp").write_text(render_shear_more_deck(scene, torque, pressure))
        if not (path / HELD_RESTART).exists():
            os.replace(path / "steady.restart", path / HELD_RESTART)
        try:
            more = run_stage(path, MORE, ranks=ranks, launcher=launcher, expect_steps=step + chunk,
                             expect_atoms=scene.n_atoms, echo=echo, engine=scene.config["run"]["engine"])
        except CheckFailed:
            raise
        except LammpsError as exc:
            print(f"couette run: warning: the extra shear chunk failed ({exc}); the shear ends at step {step} "
                  f"and is judged as it is (log.{MORE}.lammps)")
            return result
        _append_records(path)
        result = _combined(result, more)


def truncate_rows(path: Path, step: int) -> None:
    """Keep a fix ave/time file's header and its complete rows up to `step` (a missing file is left missing).

    Parameters
    ----------
    path : Path
        torque_shear.dat or shear_trace.dat (rows: step, torque, pressure).
    step : int
        The last timestep kept.
    """
    if not path.is_file():
        return
    lines = path.read_text(errors="replace").splitlines(keepends=True)
    tmp = path.with_name(path.name + ".tmp")  # then one rename: a stop never leaves the records half written
    tmp.write_text("".join(line for line in lines if line.startswith("#") or (
        line.endswith("\n") and len(line.split()) == 3 and int(line.split()[0]) <= step)))
    os.replace(tmp, path)


def _deck_chunk(path: Path) -> int | None:
    """The chunk (steps) in.shear.lmp averages the torque over (its fix ave/time's Nfreq), None without a deck."""
    deck = path / "in.shear.lmp"
    found = re.search(r"fix\s+torque_chunk\s+all\s+ave/time\s+\d+\s+\d+\s+(\d+)", deck.read_text()) if deck.is_file() else None
    return int(found.group(1)) if found else None


def data_rows(path: Path) -> list[str]:
    """A fix ave/time file's data lines, with their newlines ([] when the file is missing).

    Parameters
    ----------
    path : Path
        torque_shear.dat, shear_trace.dat or a deck's .more/.resume twin (rows: step, torque, pressure).

    Returns
    -------
    list of str
        Its non-blank lines that are not '#' comments, in file order.
    """
    if not path.is_file():
        return []
    return [line for line in path.read_text(errors="replace").splitlines(keepends=True)
            if line.strip() and not line.startswith("#")]


def _last_row(path: Path) -> tuple[float, ...]:
    """The last data row of a fix ave/time file (step, torque, pressure)."""
    return tuple(float(v) for v in data_rows(path)[-1].split())


def _append_records(path: Path) -> None:
    """The extra chunk's records behind the shear's own, its restart as the held state."""
    for src, dst in APPENDED.items():
        text = (path / src).read_text(errors="replace")
        if src.endswith(".dat"):  # the data rows only: the shear's file has the header already
            text = "".join(line for line in text.splitlines(keepends=True) if not line.startswith("#"))
        with (path / dst).open("a") as fh:
            fh.write(text)
        (path / src).unlink()
    os.replace(path / MORE_RESTART, path / HELD_RESTART)


def _combined(result: dict, more: dict) -> dict:
    """The shear's record with one extra chunk's wall seconds and steps; atom_steps_per_s over both loops."""
    steps = result["steps"] + more["steps"]
    rates = (result.get("atom_steps_per_s"), more.get("atom_steps_per_s"))
    loop_s = (sum(s * result["atoms"] / r for s, r in zip((result["steps"], more["steps"]), rates))
              if all(rates) else None)
    return {**result, "wall_s": result["wall_s"] + more["wall_s"], "steps": steps,
            "atom_steps_per_s": steps * result["atoms"] / loop_s if loop_s else None,
            "extra_chunks": result["extra_chunks"] + 1}
