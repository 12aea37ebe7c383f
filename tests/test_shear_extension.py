"""The shear goes on a chunk at a time while the trend test finds a drift (inputs.runner.extend), in real LAMMPS
from tiny's sheared state, and stops when the trend is flat or no chunk fits under the maximum."""
from __future__ import annotations

import shutil

import numpy as np
import pytest

from inputs.rundir import RunDir
from inputs.runner import extend
from inputs.runner.logs import parse_log, steady_state
from inputs.runner.resume import restart_step
from inputs.scene import Scene, load_config, parse_set
from inputs.steadiness import read_trace


def _rows(path):
    return [line.split() for line in path.read_text().splitlines() if line.strip() and not line.startswith("#")]


def _drifting_once(monkeypatch):
    """shear_trend says 'drifting' on its first call, then what the real test says."""
    real, calls = extend.shear_trend, []

    def fake(*args):
        calls.append(args)
        return {"flat": False, "reason": "drift (test)", "n_points": 0} if len(calls) == 1 else real(*args)

    monkeypatch.setattr(extend, "shear_trend", fake)
    return calls


@pytest.mark.lammps
def test_a_drifting_shear_runs_one_chunk_more_on_its_own_clock(tiny_run, tmp_path, monkeypatch):
    run = tmp_path / "tiny"
    shutil.copytree(tiny_run, run)
    scene = Scene(load_config("tiny", overrides=parse_set(["protocol.max_shear_revolutions=5.0"])))
    before = steady_state((run / "log.shear.lammps").read_text())
    chunks, trace = _rows(run / "torque_shear.dat"), read_trace(run / "shear_trace.dat")
    calls = _drifting_once(monkeypatch)
    record = RunDir(run).timing("shear")
    out = extend.extend_while_drifting(scene, run, {k: record[k] for k in ("wall_s", "steps", "atoms",
                                                                           "atom_steps_per_s")}, echo=False)
    # one chunk for the drift, then more while tiny's noisy chunk means differ by more than its tolerance
    n, chunk = out["extra_chunks"], scene.steady_chunk_steps
    assert n >= 1 and out["steps"] == record["steps"] + n * chunk
    assert len(calls) == n + 1  # judged again after every extra chunk
    text = (run / "log.shear.lammps").read_text()
    after = steady_state(text)
    assert after["step"] == before["step"] + n * chunk == parse_log(text)["last_step"]
    assert after["steady"] or after["step"] + chunk > scene.shear_max_steps
    assert restart_step(run / "steady.restart") == after["step"]
    assert not any((run / f).exists() for f in (*extend.APPENDED, extend.MORE_RESTART))
    more = _rows(run / "torque_shear.dat")
    assert len(more) == len(chunks) + n and [int(r[0]) for r in more[-n:]] == [
        before["step"] + k * chunk for k in range(1, n + 1)]
    # the wheel turned on as before: the extra chunks' mean torques have the sign and the size of the shear's
    t_shear = [float(r[1]) for r in chunks[1:]]
    lo, hi = min(t_shear, key=abs), max(t_shear, key=abs)
    for r in more[-n:]:
        assert float(r[1]) * hi > 0 and 0.5 * abs(lo) < abs(float(r[1])) < 2 * abs(hi), (t_shear, r)
    new_trace = read_trace(run / "shear_trace.dat")
    # five trace rows per extra chunk, none lost at a chunk boundary
    assert len(new_trace) == len(trace) + 5 * n and (np.diff(new_trace[:, 0]) == scene.trace_steps).all()


def test_a_flat_shear_or_one_at_its_maximum_is_not_extended(tmp_path, monkeypatch):
    scene = Scene(load_config("tiny"))
    log = tmp_path / "log.shear.lammps"
    result = {"wall_s": 1.0, "steps": 10, "atoms": 5, "atom_steps_per_s": 1.0}
    monkeypatch.setattr(extend, "run_stage", lambda *a, **k: pytest.fail("no chunk should run"))
    log.write_text("COUETTE STEADY at step 100: chunk-mean torque -5 vs -5.1, pressure 3 vs 3\n")
    monkeypatch.setattr(extend, "shear_trend", lambda *a: {"flat": True})
    assert extend.extend_while_drifting(scene, tmp_path, result)["extra_chunks"] == 0
    monkeypatch.setattr(extend, "shear_trend", lambda *a: {"flat": None, "reason": "too short"})
    assert extend.extend_while_drifting(scene, tmp_path, result)["extra_chunks"] == 0  # too short to judge
    monkeypatch.setattr(extend, "shear_trend", lambda *a: {"flat": False, "reason": "drift"})
    log.write_text(f"COUETTE NOT STEADY after {scene.shear_max_steps} steps: ...\n")
    assert extend.extend_while_drifting(scene, tmp_path, result)["extra_chunks"] == 0  # the deck reached its maximum


def test_the_last_verdict_in_a_log_counts():
    text = ("COUETTE STEADY at step 100: chunk-mean torque -5 vs -5.1, pressure 3 vs 3\n"
            "COUETTE NOT STEADY after 200 steps: chunk-mean torque or pressure still changing\n"
            "COUETTE STEADY at step 300: chunk-mean torque -4 vs -4.1, pressure 2.5 vs 2.6\n")
    assert steady_state(text) == {"steady": True, "step": 300, "torque": -4.0, "torque_previous_chunk": -4.1,
                                  "pressure": 2.5}
    assert steady_state(text.rsplit("COUETTE STEADY", 1)[0]) == {"steady": False, "step": 200}


def _sheared_dir(tmp_path, scene):
    """A fake shear directory: its deck's verdict, chunk means, a trace and a state."""
    step = scene.shear_min_steps
    (tmp_path / "log.shear.lammps").write_text(
        f"COUETTE STEADY at step {step}: chunk-mean torque -5 vs -5.1, pressure 3 vs 3.05\nTotal wall time: 0:00:01\n")
    (tmp_path / "torque_shear.dat").write_text(f"# header\n# TimeStep c_torque v_press\n{step} -5 3\n")
    (tmp_path / "shear_trace.dat").write_text(f"# header\n# TimeStep c_torque v_press\n{step} -5 3\n")
    (tmp_path / "steady.restart").write_text("the deck's state\n")
    return {"wall_s": 10.0, "steps": step, "atoms": 5, "atom_steps_per_s": 1.0e6}


def test_a_failed_extra_chunk_leaves_the_last_good_state_and_a_stopped_one_none(tmp_path, monkeypatch):
    from inputs.runner.errors import CheckFailed, LammpsError

    scene = Scene(load_config("tiny", overrides=parse_set(["protocol.max_shear_revolutions=5.0"])))
    monkeypatch.setattr(extend, "shear_trend", lambda *a: {"flat": False, "reason": "drift"})
    for exc, raised in ((LammpsError("rank 1 crashed"), None), (CheckFailed("grains lost"), CheckFailed),
                        (KeyboardInterrupt(), KeyboardInterrupt)):
        d = tmp_path / type(exc).__name__
        d.mkdir()
        result = _sheared_dir(d, scene)

        def fail(path, stage, exc=exc, **kw):
            assert (path / extend.HELD_RESTART).exists() and not (path / "steady.restart").exists()
            (path / extend.MORE_RESTART).write_text("half a chunk\n")
            raise exc

        monkeypatch.setattr(extend, "run_stage", fail)
        if raised is None:  # LAMMPS failed: the shear ends where it was, judged as it is
            assert extend.extend_while_drifting(scene, d, result)["extra_chunks"] == 0
        else:
            with pytest.raises(raised):
                extend.extend_while_drifting(scene, d, result)
        assert not (d / extend.MORE_RESTART).exists() or raised is KeyboardInterrupt
        if raised is KeyboardInterrupt:  # stopped: no stage output, so --resume-if-stopped shears again
            assert not (d / "steady.restart").exists() and (d / extend.HELD_RESTART).exists()
        else:  # the deck's state is back (a CheckFailed's is then rejected by the stage)
            assert (d / "steady.restart").read_text() == "the deck's state\n"
            assert not (d / extend.HELD_RESTART).exists()
        assert _rows(d / "torque_shear.dat") == [[str(scene.shear_min_steps), "-5", "3"]]  # nothing appended


def test_extra_chunks_add_their_wall_time_and_steps_to_the_shears_record():
    a = {"wall_s": 10.0, "steps": 300, "atoms": 5, "atom_steps_per_s": 100.0, "extra_chunks": 0}
    b = {"wall_s": 4.0, "steps": 100, "atoms": 5, "atom_steps_per_s": 50.0}
    c = extend._combined(a, b)
    assert c["wall_s"] == 14.0 and c["steps"] == 400 and c["extra_chunks"] == 1
    assert c["atom_steps_per_s"] == pytest.approx(400 * 5 / (300 * 5 / 100.0 + 100 * 5 / 50.0))  # 80, not 75
    assert extend._combined(a, {**b, "atom_steps_per_s": None})["atom_steps_per_s"] is None


def test_the_extra_chunk_deck_reads_the_held_state_and_tests_against_the_last_chunk():
    from inputs.render import render_decks, render_shear_more_deck

    scene = Scene(load_config("band"))
    deck = render_shear_more_deck(scene, -285368.5, 78.9)
    assert "read_restart    steady.shear.restart" in deck and "reset_timestep" not in deck
    assert f"run             {scene.steady_chunk_steps}\n" in deck and "write_restart   steady.more.restart" in deck
    assert "abs(v_tnow-(-285368.5))" in deck and "abs(v_pnow-(78.9))" in deck
    assert "file torque_shear.more.dat" in deck and "file shear_trace.more.dat" in deck
    shear = render_decks(scene)["shear"]  # the same drive and records as the shear deck's
    drive = shear[shear.index("# ---- shear: the wheel"):shear.index("# a restart at every chunk boundary")]
    assert drive.replace("torque_shear.dat", "torque_shear.more.dat").replace(
        "shear_trace.dat", "shear_trace.more.dat") in deck
    with pytest.raises(ValueError):
        render_shear_more_deck(scene, float("nan"), 78.9)


def test_a_shear_whose_deck_finished_is_completed_from_its_log_on_resume(tiny_run, tmp_path):
    """The runner stopped after the shear deck's LAMMPS run (no timing.shear.json): --resume-if-stopped finishes
    the stage from log.shear.lammps (extension, checks, record) without running the deck again; a log that did
    not reach its end still refuses to be overwritten."""
    from inputs.runner.sequence import run_stages

    run = tmp_path / "run"
    shutil.copytree(tiny_run, run)
    rd = RunDir(run)
    before = rd.timing("shear")
    (run / "timing.shear.json").unlink()
    log = (run / "log.shear.lammps").read_text()
    [record] = list(run_stages(run, stage="shear", resume_if_stopped=True, echo=False))
    assert (run / "log.shear.lammps").read_text() == log  # the deck did not run again
    assert rd.timing("shear") == record
    for key in ("steps", "atoms", "extra_chunks", "pressure", "revolutions"):
        assert record[key] == pytest.approx(before[key]), key
    assert record["steady_state"]["steady"] == before["steady_state"]["steady"]
    (run / "timing.shear.json").unlink()
    (run / "log.shear.lammps").write_text(log.replace("Total wall time", "Total"))  # stopped inside the deck
    with pytest.raises(FileExistsError, match="stage shear already wrote"):
        list(run_stages(run, stage="shear", resume_if_stopped=True, echo=False))
