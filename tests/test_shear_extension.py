"""The shear goes on a chunk at a time while the trend test finds a drift (inputs.runner.extend), in real LAMMPS
from tiny's sheared state, and stops when the trend is flat or no chunk fits under the maximum."""
from __future__ import annotations

import shutil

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
    assert len(new_trace) > len(trace) and (new_trace[1:, 0] > new_trace[:-1, 0]).all()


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
