"""A shear stopped inside its LAMMPS deck resumes from its last chunk restart (inputs.runner.shear_resume): a real
tiny shear killed part-way, then `--resume-if-stopped`; the resume deck past the minimum; folding an interrupted
resume's records; the state held during extra chunks standing for a finished deck."""
from __future__ import annotations

import math
import os
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from inputs.build import write_run_dir
from inputs.render import render_shear_resume_deck
from inputs.rundir import SHEAR_RESTARTS, RunDir
from inputs.runner import shear_resume, stage
from inputs.runner.extend import HELD_RESTART
from inputs.runner.launch import lammps_library
from inputs.runner.logs import loop_totals, steady_state, stopped_part_s
from inputs.runner.resume import restart_step
from inputs.runner.sequence import run_stages
from inputs.runner.stage import run_checked_stage
from inputs.scene import WHEEL_TYPE, Scene, load_config


def _steps(path):
    return [int(line.split()[0]) for line in path.read_text().splitlines() if line.strip() and not line.startswith("#")]


def _wheel_angle(restart, reference):
    """The wheel's rotation (rad, counter-clockwise) from `reference` to `restart`: the mean angle of its atoms."""
    pos = {}
    for name, path in (("ref", reference), ("now", restart)):
        lmp = lammps_library("-log", "none", "-screen", "none")
        here = os.getcwd()
        try:
            os.chdir(path.parent)
            lmp.command(f"read_restart {path.name}")
            ids, types, x = (np.array(lmp.numpy.extract_atom(k)) for k in ("id", "type", "x"))
            wheel = types == WHEEL_TYPE
            pos[name] = dict(zip(ids[wheel].tolist(), x[wheel, :2]))
        finally:
            os.chdir(here)
            lmp.close()
    keys = sorted(pos["ref"])
    a, b = (np.array([pos[n][k] for k in keys]) for n in ("ref", "now"))
    turn = np.arctan2(b[:, 1], b[:, 0]) - np.arctan2(a[:, 1], a[:, 0])
    return float(np.angle(np.exp(1j * turn).mean()))


@pytest.mark.lammps
def test_a_shear_killed_inside_its_deck_resumes_from_its_last_chunk(tiny_run, tmp_path):
    """Killed (SIGKILL to the whole session, as a machine stop does) after its second chunk restart, tiny's shear
    resumes from a chunk restart before its minimum: the chunk means and trace rows go on without a gap or a
    repeat (rows written after the restart are dropped), the verdict and steady.restart agree, the wheel has turned
    2 pi steps dt / period from the prepared packing, and the chunk means stay within tiny's run-to-run spread
    of an unbroken shear's."""
    run = tmp_path / "run"
    scene = Scene(load_config("tiny"))
    write_run_dir(scene, run)
    RunDir(run).write_timing("prepare", run_checked_stage(scene, run, "prepare", echo=False))
    chunk, trace = scene.steady_chunk_steps, scene.trace_steps
    proc = subprocess.Popen([sys.executable, "-c", "from postproc.cli import main; main()", "run", str(run),
                             "--stage", "shear", "--quiet"], start_new_session=True, stdout=subprocess.DEVNULL)
    t0 = time.monotonic()
    while not (run / SHEAR_RESTARTS[1]).exists() and proc.poll() is None and time.monotonic() - t0 < 120:
        time.sleep(0.01)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not (run / "steady.restart").exists() and shear_resume.can_resume_shear(run)
    for f in ("torque_shear.dat", "shear_trace.dat"):  # what a stopped deck wrote after its last restart
        with (run / f).open("a") as fh:
            fh.write(f"{scene.shear_max_steps} -1 1\n")

    [record] = list(run_stages(run, stage="shear", resume_if_stopped=True, echo=False))
    at = record["resumed_at_step"]
    assert at in (chunk, 2 * chunk) and at < scene.shear_min_steps and record["stage"] == "shear"
    assert RunDir(run).timing("shear") == record and (run / shear_resume.SHEAR_STOPPED_LOG).is_file()
    end = record["steady_state"]["step"]
    assert restart_step(run / "steady.restart") == end >= scene.shear_min_steps
    assert record["steps"] == end  # the whole shear's steps: the stopped deck's up to the restart, then the resumed part's
    # the stopped deck died inside `run MIN upto` (no Loop line): its S steps count at the resumed deck's speed
    resumed = loop_totals((run / "log.shear.lammps").read_text())
    assert record["stopped_part_s"] == pytest.approx(at * scene.n_atoms / resumed["atom_steps_per_s"])
    assert record["wall_s"] - record["stopped_part_s"] > 0
    if record["extra_chunks"] == 0:
        assert record["atom_steps_per_s"] == pytest.approx(resumed["atom_steps_per_s"])
        # the runner stopped after the resumed deck, before the record: finishing from the logs counts the same
        (run / "timing.shear.json").unlink()
        [again] = list(run_stages(run, stage="shear", resume_if_stopped=True, echo=False))
        assert again["steps"] == end and again["resumed_at_step"] == at
        assert again["stopped_part_s"] == pytest.approx(record["stopped_part_s"])
    assert _steps(run / "torque_shear.dat") == list(range(chunk, end + 1, chunk))
    assert _steps(run / "shear_trace.dat") == list(range(trace, end + 1, trace))
    assert steady_state((run / "log.shear.lammps").read_text())["step"] == end
    turned = _wheel_angle(run / "steady.restart", run / "prepared.restart")
    expected = 2 * math.pi * end * scene.dt / scene.wheel_period
    assert abs(math.remainder(turned - expected, 2 * math.pi)) < 1e-6, (turned, expected)
    # the physics goes on: the resumed chunks' mean torque and pressure have the sign and the size of the unbroken
    # fixture shear's (a round-off apart at the restart, the two shears decorrelate within a few chunks)
    ref = np.array([line.split() for line in (tiny_run / "torque_shear.dat").read_text().splitlines()
                    if line[:1].isdigit()], dtype=float)
    new = np.array([line.split() for line in (run / "torque_shear.dat").read_text().splitlines()
                    if line[:1].isdigit()], dtype=float)
    for col, lo, hi in ((1, 0.5, 2.0), (2, 0.7, 1.4)):
        size = np.abs(ref[:, col])
        resumed = new[new[:, 0] > at, col]
        assert (np.sign(resumed) == np.sign(ref[0, col])).all(), (col, resumed, ref[:, col])
        assert (lo * size.min() < np.abs(resumed)).all() and (np.abs(resumed) < hi * size.max()).all(), (col, resumed)


def test_a_resume_past_the_minimum_compares_the_chunk_that_ended_there_and_runs_only_the_chunks_left():
    scene = Scene(load_config("band"))
    chunk, low = scene.steady_chunk_steps, scene.shear_min_steps
    deck = render_shear_resume_deck(scene, "shear.a.restart", low + 2 * chunk, -2.5e5, 61.5)
    assert "read_restart    shear.a.restart" in deck and "reset_timestep" not in deck
    assert "variable        tprev equal -250000.0" in deck and "variable        pprev equal 61.5" in deck
    assert f"variable        c loop {scene.shear_max_chunks - 2}\n" in deck and f"run             {low} upto" not in deck
    assert "file torque_shear.resume.dat" in deck and "file shear_trace.resume.dat" in deck
    early = render_shear_resume_deck(scene, "shear.b.restart", chunk, 0.0, 0.0)
    assert f"run             {low} upto" in early and "variable        tprev equal $(f_torque_chunk[1])" in early
    assert "if \"$(abs(v_tnow-v_tprev))" not in deck.split("label           steady_loop")[0]  # no test at low+2C: no before
    due = render_shear_resume_deck(scene, "shear.a.restart", low + 2 * chunk, -2.5e5, 61.5, (-2.6e5, 62.0))
    head = due.split("label           steady_loop")[0]
    assert "variable        tprev equal -260000.0" in head and "jump SELF steady_reached" in head
    assert f"restart         {chunk} shear.b.restart shear.a.restart" in due  # spares the one resumed from
    assert f"restart         {chunk} shear.a.restart shear.b.restart" in early
    at_max = render_shear_resume_deck(scene, "shear.b.restart", scene.shear_max_steps, -2.5e5, 61.5, (-2.6e5, 62.0))
    assert "label           steady_loop" not in at_max and "COUETTE NOT STEADY" in at_max
    assert "jump SELF steady_reached" in at_max  # the last chunk is still judged
    with pytest.raises(ValueError, match="resume_from"):
        render_shear_resume_deck(scene, "../steady.restart", chunk, 0.0, 0.0)


def test_an_interrupted_resumes_records_fold_in_once_and_a_cut_row_is_dropped(tmp_path):
    head = "# Time-averaged data\n# TimeStep c_torque v_press\n"
    (tmp_path / "torque_shear.dat").write_text(head + "100 -5 3\n200 -6 3.1\n")
    (tmp_path / "torque_shear.resume.dat").write_text(head + "200 -6 3.1\n300 -7 3.2\n400 -7")
    shear_resume.fold_resumed_records(tmp_path)
    assert _steps(tmp_path / "torque_shear.dat") == [100, 200, 300]
    assert not (tmp_path / "torque_shear.resume.dat").exists()
    shear_resume.fold_resumed_records(tmp_path)  # nothing left to fold
    assert _steps(tmp_path / "torque_shear.dat") == [100, 200, 300]


def test_the_state_held_during_extra_chunks_stands_for_a_finished_deck_only_at_its_verdict(tmp_path, monkeypatch):
    (tmp_path / "scene.json").write_text("{}")
    (tmp_path / "log.shear.lammps").write_text("COUETTE STEADY at step 700: chunk-mean torque -5 vs -5.1, "
                                               "pressure 3 vs 3\nTotal wall time: 0:00:07\n")
    (tmp_path / HELD_RESTART).write_text("state\n")
    for held_step, expected in ((700, True), (525, False)):
        monkeypatch.setattr(stage, "restart_step", lambda path, s=held_step: s)
        assert stage.shear_deck_finished(tmp_path) is expected
    (tmp_path / "steady.restart").write_text("state\n")
    assert stage.shear_deck_finished(tmp_path)  # the plain case: the deck's own steady.restart


@pytest.mark.lammps
@pytest.mark.parametrize("due_test", ["passes", "fails"])
def test_a_shear_stopped_past_its_minimum_makes_the_test_it_was_due_then_goes_on(tiny_run, tmp_path, due_test):
    """Stopped at its verdict's chunk restart before the verdict (tiny: past the minimum's first chunk): the resumed
    deck first makes the chunk test the stopped deck was due to make there, from torque_shear.dat's rows. Passing,
    the verdict is reached where the unbroken shear reached it, with no step run; failing (the earlier chunk's
    torque tripled), the deck shears on, comparing its first chunk with the one that ended there, and the
    records go on on the shear's clock. Through the workflow's flags, --force --resume-if-stopped."""
    run = tmp_path / "run"
    shutil.copytree(tiny_run, run)
    scene = Scene(load_config("tiny"))
    chunk, trace = scene.steady_chunk_steps, scene.trace_steps
    stop = steady_state((run / "log.shear.lammps").read_text())["step"]
    assert stop > scene.shear_min_steps and restart_step(run / SHEAR_RESTARTS[stop // chunk % 2 - 1]) == stop
    for f in ("steady.restart", "timing.shear.json", "timing.produce.json"):
        (run / f).unlink()
    log = (run / "log.shear.lammps").read_text()
    (run / "log.shear.lammps").write_text(log[:log.index("COUETTE ")])  # killed before its verdict
    if due_test == "fails":
        rows = (run / "torque_shear.dat").read_text().splitlines(keepends=True)
        (run / "torque_shear.dat").write_text("".join(
            f"{r.split()[0]} {3 * float(r.split()[1])} {r.split()[2]}\n" if r.split()[0] == str(stop - chunk) else r
            for r in rows))
    [record] = list(run_stages(run, stage="shear", force=True, resume_if_stopped=True, echo=False))
    assert record["resumed_at_step"] == stop
    deck = (run / "in.shear_resume.lmp").read_text()
    assert "run             0 post no" in deck and f"run             {scene.shear_min_steps} upto" not in deck
    end = record["steady_state"]["step"]
    if due_test == "passes":
        assert end == stop and record["steady_state"]["steady"] and record["steps"] == stop  # none run again
        # every run of the stopped deck ended at or before the restart: its share is their Loop times, exactly
        assert record["stopped_part_s"] == pytest.approx(loop_totals(log[:log.index("COUETTE ")])["loop_s"])
        assert record["steady_state"]["pressure"] > 0  # the verdict line carries the chunk's pressure, not 0
    else:
        assert end > stop and (end - stop) % chunk == 0 and end <= scene.shear_max_steps
    assert _steps(run / "torque_shear.dat") == list(range(chunk, end + 1, chunk))
    assert _steps(run / "shear_trace.dat") == list(range(trace, end + 1, trace))
    assert restart_step(run / "steady.restart") == end


def test_the_stopped_part_counts_its_loop_times_then_the_cut_run_at_the_given_speed():
    """Runs that ended by the restart count with their Loop time; steps past them (a run the stop cut short) count
    at the given rate; a restart inside the first run counts only at the rate."""
    loop = "Loop time of {} on 2 procs for {} steps with 100 atoms\n"
    text = "run 1000 upto\n" + loop.format(10.0, 1000) + "run 500\n" + loop.format(6.0, 500) + "run 500\n"
    assert stopped_part_s(text, 1500, 100, 1e4) == pytest.approx(16.0)
    assert stopped_part_s(text, 2000, 100, 1e4) == pytest.approx(16.0 + 500 * 100 / 1e4)
    assert stopped_part_s(text, 500, 100, 1e4) == pytest.approx(500 * 100 / 1e4)
    assert stopped_part_s(text, 1200, 100, None) == pytest.approx(10.0)


def test_a_stopped_shear_that_cannot_resume_is_sheared_again(tmp_path, monkeypatch):
    """A chunk restart off the scene's chunk grid (another deck's) or a missing chunk mean: the shear runs again
    from the packing, with a warning, instead of failing every time it is asked to resume."""
    scene = Scene(load_config("tiny"))
    (tmp_path / "torque_shear.dat").write_text("# h\n# TimeStep c_torque v_press\n")
    calls = []
    monkeypatch.setattr(shear_resume, "run_checked_stage", lambda sc, path, st, **k: calls.append(st) or {"stage": st})
    for step in (scene.steady_chunk_steps + 10, scene.shear_min_steps + scene.steady_chunk_steps):
        monkeypatch.setattr(shear_resume, "latest_restart", lambda path, names, s=step: ("shear.a.restart", s))
        monkeypatch.setattr(shear_resume, "run_stage", lambda *a, **k: pytest.fail("no resume deck should run"))
        assert shear_resume.resume_shear(scene, tmp_path, echo=False) == {"stage": "shear"}
    assert calls == ["shear", "shear"]


def test_finishing_from_the_held_state_cuts_rows_an_interrupted_chunk_appended(tmp_path, monkeypatch):
    """Killed inside the append of an extra chunk's records: the log and the held state are at the verdict (700),
    torque_shear.dat already has the chunk's row (1050); finishing cuts it, so the rerun chunk is not compared with
    itself, and the wall time sums every deck's."""
    head = "# Time-averaged data\n# TimeStep c_torque v_press\n"
    (tmp_path / "scene.json").write_text("{}")
    (tmp_path / "log.shear.lammps").write_text(
        "Loop time of 5.0 on 1 procs for 700 steps with 622 atoms\nTotal wall time: 0:00:06\n"
        "COUETTE STEADY at step 700: chunk-mean torque -5 vs -5.1, pressure 3 vs 3\n"
        "Loop time of 2.0 on 1 procs for 350 steps with 622 atoms\nTotal wall time: 0:00:03\n")
    (tmp_path / "torque_shear.dat").write_text(head + "350 -5.1 3\n700 -5 3\n1050 -5 3\n")
    (tmp_path / "shear_trace.dat").write_text(head + "".join(f"{s} -5 3\n" for s in range(70, 1051, 70)))
    (tmp_path / HELD_RESTART).write_text("state at 700\n")
    (tmp_path / "torque_shear.more.dat").write_text(head)
    monkeypatch.setattr(stage, "restart_step", lambda path: 700)
    seen = {}
    monkeypatch.setattr(stage, "extend_and_check", lambda scene, rd, result, record, *a: seen.update(record) or record)
    record = stage.finish_shear(Scene(load_config("tiny")), tmp_path, echo=False)
    assert _steps(tmp_path / "torque_shear.dat") == [350, 700] and _steps(tmp_path / "shear_trace.dat")[-1] == 700
    assert (tmp_path / "steady.restart").read_text() == "state at 700\n" and not (tmp_path / HELD_RESTART).exists()
    assert not (tmp_path / "torque_shear.more.dat").exists()
    assert record["wall_s"] == 9.0 and record["steps"] == 1050


def test_chunk_restarts_older_than_the_packing_or_the_deck_are_not_resumed(tiny_run, tmp_path):
    """Chunk restarts older than prepared.restart or in.shear.lmp are not resumed from: they belong to another
    packing or deck."""
    run = tmp_path / "run"
    shutil.copytree(tiny_run, run)
    for f in ("steady.restart", "timing.shear.json"):
        (run / f).unlink()
    log = (run / "log.shear.lammps").read_text()
    (run / "log.shear.lammps").write_text(log[:log.index("Total wall time")])
    assert shear_resume.can_resume_shear(run)
    later = max((run / f).stat().st_mtime for f in SHEAR_RESTARTS) + 10
    for f in ("prepared.restart", "in.shear.lmp"):  # prepared, or rendered, again after those restarts
        os.utime(run / f, (later, later))
        assert not shear_resume.can_resume_shear(run), f
        os.utime(run / f, (later - 20, later - 20))
    assert shear_resume.can_resume_shear(run)
