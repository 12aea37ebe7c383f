"""Issue 20 on real LAMMPS (tiny preset): the run-directory lock, repeated kills during a resume, the
kinetic-energy guard whatever output.thermo_every is, and a run directory whose path holds ' ', '#' and '$'."""
import json
import os
import re
import shutil
import signal
import struct
import subprocess
import sys
import time
import warnings

import MDAnalysis as mda
import numpy as np
import pytest

from inputs.runner.dcd import dcd_frames
from inputs.scene import Scene, validate

COUETTE = [sys.executable, "-m", "postproc.cli"]


def _couette(*args, **kw):
    return subprocess.run(COUETTE + [str(a) for a in args], capture_output=True, text=True, **kw)


def _frames(path):
    try:
        return dcd_frames(path)
    except Exception:  # not there yet, or its header half-written
        return 0


def _scene(run):
    return Scene(validate(json.loads((run / "scene.json").read_text())["config"]))


def _sheared(tiny_run, run, *sets):
    """A tiny run directory rendered with `sets`, holding tiny_run's prepared and sheared states (their
    decks do not depend on the output settings changed here)."""
    out = _couette("render", "--preset", "tiny", *[a for s in sets for a in ("--set", s)], "--out", run)
    assert out.returncode == 0, out.stderr
    for name in ("system.data", "prepared.restart", "steady.restart"):
        shutil.copy(tiny_run / name, run / name)
    return _scene(run)


def _positions(run, name="traj.dcd"):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        u = mda.Universe(str(run / "system.data"), str(run / name), atom_style="id type diameter density x y z")
        return u.trajectory.timeseries(order="fac")[:, :, :2].astype(np.float64), u.atoms.types.astype(int)


def _start(run, *args):
    return subprocess.Popen(COUETTE + ["run", str(run), "--quiet", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)


def _kill_when(proc, cond, timeout=900):
    deadline = time.time() + timeout
    while time.time() < deadline and proc.poll() is None and not cond():
        time.sleep(0.02)
    assert proc.poll() is None, "the run ended before it could be killed: " + proc.stderr.read()
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()


@pytest.mark.lammps
def test_a_second_run_on_a_directory_in_use_is_refused_with_the_first_runs_pid(tiny_run, tmp_path):
    run = tmp_path / "run"
    scene = _sheared(tiny_run, run)
    first = _start(run, "--stage", "produce")
    deadline = time.time() + 600
    while time.time() < deadline and first.poll() is None and _frames(run / "traj.partial.dcd") < 2:
        time.sleep(0.02)
    t0 = time.time()
    second = _couette("run", run, "--stage", "produce", "--force", "--quiet")
    assert time.time() - t0 < 20  # refused at once, not after a LAMMPS run
    assert second.returncode == 2
    assert f"in use by another couette run (pid {first.pid}" in second.stderr, second.stderr
    out, err = first.communicate(timeout=900)
    assert first.returncode == 0, err
    assert "produce done" in out
    assert dcd_frames(run / "traj.dcd") == scene.production_frames + 1  # the first run's trajectory is whole
    from postproc.guards import check_dcd  # and its header agrees with its bytes (no second writer's frames)

    assert check_dcd(str(run / "traj.dcd"), scene.n_atoms) == scene.production_frames + 1
    assert not (run / "run.lock").exists()  # removed when the run ended
    # a lock left by a dead process does not block: the file stays, its flock died with its owner
    (run / "run.lock").write_text("999999\n")
    again = _couette("run", run, "--stage", "produce", "--force", "--quiet")
    assert again.returncode == 0, again.stderr


@pytest.mark.lammps
def test_resume_survives_repeated_kills_in_a_path_with_space_hash_and_dollar(tiny_run, tmp_path):
    run = tmp_path / "run a#b$c"
    scene = _sheared(tiny_run, run, "output.restart_dt_s=5", "output.contact_dt_s=5")
    every = scene.restart_every // scene.frame_every  # frames between restarts
    assert every == 5 and scene.production_frames == 40
    partial, tail = run / "traj.partial.dcd", run / "traj.resume.dcd"
    proc = _start(run, "--stage", "produce")
    _kill_when(proc, lambda: _frames(partial) >= every + 2)
    for k in range(4):  # the first kill lands early (during the fold of the tail or LAMMPS's start), then three
        proc, t0 = _start(run, "--resume"), time.time()  # kills each after the resumed run wrote a new restart
        fresh = lambda: tail.exists() and tail.stat().st_mtime > t0 and _frames(tail) >= every + 2  # noqa: B023, E731
        _kill_when(proc, (lambda: time.time() > t0 + 0.3) if k == 0 else fresh)  # noqa: B023
    assert not (run / "traj.dcd").exists()
    out = _couette("run", run, "--stage", "produce", "--resume-if-stopped", "--quiet")
    assert out.returncode == 0, out.stdout + out.stderr
    record = json.loads((run / "timing.resume.json").read_text())
    assert record["resumed_at_step"] >= 4 * scene.restart_every  # each kill came after one more restart
    assert not tail.exists() and not partial.exists()

    full, types = _positions(tiny_run)
    resumed, _ = _positions(run)
    assert resumed.shape == full.shape  # every frame once: none lost, none duplicated
    np.testing.assert_allclose(resumed[:every], full[:every], atol=1e-5)  # before the first restart: the same run
    flow = types <= 2
    steps = np.linalg.norm(np.diff(resumed[:, flow], axis=0), axis=2)
    full_steps = np.linalg.norm(np.diff(full[:, flow], axis=0), axis=2)
    assert steps.max() < 2 * full_steps.max()  # no jump at any of the four splices
    lines = (run / "contacts.dump").read_text().splitlines()
    steps_c = [int(lines[i + 1]) for i, l in enumerate(lines) if l.startswith("ITEM: TIMESTEP")]
    assert steps_c == list(range(0, scene.production_steps + 1, scene.contact_every))  # in order, none twice
    torque = [int(l.split()[0]) for l in (run / "torque_produce.dat").read_text().splitlines() if not l.startswith("#")]
    te = scene.config["output"]["thermo_every"]
    assert torque[0] <= te and torque == list(range(torque[0], scene.production_steps + 1, te))  # none lost or twice


@pytest.mark.lammps
def test_kinetic_energy_guard_fires_whatever_thermo_every_is(tmp_path):
    run = tmp_path / "ke"
    out = _couette("render", "--preset", "tiny", "--set", "output.thermo_every=100000000", "--out", run)
    assert out.returncode == 0, out.stderr
    scene = _scene(run)
    deck = run / "in.prepare.lmp"
    # 0.3 t_c heats the packing without losing grains (with the guard sampled at thermo_every, as before, the
    # stage ends with exit 0): the guard must halt it on its own cadence, not at the (never) next thermo line
    deck.write_text(deck.read_text().replace(f"timestep        {scene.dt}", f"timestep        {0.3 * scene.contact_time}"))
    out = _couette("run", run, "--stage", "prepare", "--quiet")
    assert out.returncode == 2
    assert re.search(r"Fix halt condition for fix-id stability met on step \d+", out.stderr), out.stderr
    assert not (run / "prepared.restart").exists()


# ---- an interrupt during the fold of a resume's tail, at every point (synthetic files, no LAMMPS) ----

def _write_dcd(path, frames, first_step, every):
    """A LAMMPS-layout DCD (no cell) of frames (n, natoms) whose coordinates are all the frame's value."""
    n, natoms = frames.shape
    icntrl = [n, first_step, every, first_step + every * (n - 1)] + [0] * 16
    icntrl[19] = 24
    with open(path, "wb") as f:
        f.write(struct.pack("<i4s20ii", 84, b"CORD", *icntrl, 84))
        f.write(struct.pack("<ii80si", 84, 1, b"synthetic".ljust(80), 84))
        f.write(struct.pack("<3i", 4, natoms, 4))
        for fr in frames:
            for _ in range(3):
                f.write(struct.pack(f"<i{natoms}fi", 4 * natoms, *fr, 4 * natoms))


def _read_dcd_values(path, natoms=3):
    raw = path.read_bytes()
    header = 92 + 4 + 84 + 4 + 12
    frame = 3 * (8 + 4 * natoms)
    n = (len(raw) - header) // frame
    return [struct.unpack("<f", raw[header + k * frame + 4:header + k * frame + 8])[0] for k in range(n)]


def _dump(steps, tag):
    return "".join(f"ITEM: TIMESTEP\n{s}\nITEM: NUMBER OF ENTRIES\n1\nITEM: BOX BOUNDS ff ff pp\n0 1\n0 1\n0 1\n"
                   f"ITEM: ENTRIES index c1 c2\n1 {tag} {s}\n" for s in steps)


def _interrupted_state(run):
    every = 10
    _write_dcd(run / "traj.partial.dcd", np.tile(np.arange(12.0)[:, None], (1, 3)), 0, every)  # 0..11, cut at 12
    _write_dcd(run / "traj.resume.dcd", np.tile(np.arange(10.0, 17.0)[:, None] + 0.5, (1, 3)), 100, every)
    (run / "contacts.dump").write_text(_dump(range(0, 120, 20), "old"))
    (run / "contacts.resume.dump").write_text(_dump(range(100, 170, 20), "new") + "ITEM: TIMESTEP\n180\nITEM: NUM")
    (run / "torque_produce.dat").write_text("# header\n" + "".join(f"{s} 1 old\n" for s in range(0, 120, 20)) + "12")
    (run / "torque_resume.dat").write_text("# header\n" + "".join(f"{s} 1 new\n" for s in range(100, 170, 20)))
    return every


def _state(run):
    return (_read_dcd_values(run / "traj.partial.dcd"), (run / "contacts.dump").read_text(),
            (run / "torque_produce.dat").read_text(), sorted(p.name for p in run.iterdir()))


def test_an_interrupt_at_any_point_of_the_fold_is_repaired_by_the_next(tmp_path, monkeypatch):
    from inputs.runner import resume_merge

    ref = tmp_path / "ref"
    ref.mkdir()
    every = _interrupted_state(ref)
    resume_merge.fold_resume_tails(ref, every)
    frames, contacts, torque, names = _state(ref)
    assert frames == [float(k) for k in range(10)] + [k + 0.5 for k in range(10, 17)]  # none lost, none twice
    assert contacts == _dump(range(0, 100, 20), "old") + _dump(range(100, 170, 20), "new")
    assert torque == "# header\n" + "".join(f"{s} 1 old\n" for s in range(0, 100, 20)) + \
        "".join(f"{s} 1 new\n" for s in range(100, 170, 20))
    assert not [n for n in names if "resume" in n or n.endswith(".tmp")]

    real_replace, real_unlink = os.replace, type(ref).unlink
    for stop_at in range(1, 12):  # the n-th replace or unlink of the fold is where the kill lands
        run = tmp_path / f"stop{stop_at}"
        run.mkdir()
        _interrupted_state(run)
        calls = {"n": 0}

        def hit():
            calls["n"] += 1  # noqa: B023
            if calls["n"] == stop_at:  # noqa: B023
                raise KeyboardInterrupt

        monkeypatch.setattr(resume_merge.os, "replace", lambda a, b: (hit(), real_replace(a, b)))
        monkeypatch.setattr(type(run), "unlink", lambda p, missing_ok=False: (hit(), real_unlink(p, missing_ok=missing_ok)))
        try:
            resume_merge.fold_resume_tails(run, every)
        except KeyboardInterrupt:
            pass
        monkeypatch.undo()
        resume_merge.fold_resume_tails(run, every)  # the next resume's fold
        got = _state(run)
        assert got[:3] == (frames, contacts, torque), f"interrupted at step {stop_at}"
        assert [n for n in got[3] if not n.endswith(".tmp")] == names


def _engine_pids(run):
    """Processes whose working directory is `run` (the engine: mpirun and its ranks)."""
    pids = []
    for p in os.listdir("/proc"):
        if p.isdigit():
            try:
                if os.readlink(f"/proc/{p}/cwd") == str(run):
                    pids.append(int(p))
            except OSError:
                pass
    return pids


@pytest.mark.lammps
def test_sigterm_to_couette_run_alone_stops_its_engine_and_frees_the_directory(tiny_run, tmp_path):
    run = tmp_path / "run"
    _sheared(tiny_run, run)
    proc = _start(run, "--stage", "produce")
    deadline = time.time() + 600
    while time.time() < deadline and proc.poll() is None and _frames(run / "traj.partial.dcd") < 2:
        time.sleep(0.02)
    assert proc.poll() is None and _engine_pids(run), "the engine was not running"
    os.kill(proc.pid, signal.SIGTERM)  # the parent only, as a scheduler or `kill PID` does
    assert proc.wait(timeout=60) == 128 + signal.SIGTERM
    deadline = time.time() + 40
    while time.time() < deadline and _engine_pids(run):
        time.sleep(0.1)
    assert not _engine_pids(run), "LAMMPS ran on after couette run was stopped"
    again = _couette("run", run, "--stage", "produce", "--resume-if-stopped", "--quiet")  # the lock is free
    assert again.returncode == 0, again.stderr
    assert (run / "traj.dcd").exists()
