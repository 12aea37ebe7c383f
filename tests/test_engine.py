"""The LAMMPS runner: contact-model variants run, LAMMPS errors surface with LAMMPS's own line,
early stops with exit code 0 and lost grains are failures, MPI ranks give the same scene."""
import json

import pytest

from inputs.build import write_run_dir
from inputs.runner.errors import CheckFailed, LammpsError
from inputs.runner.launch import run_stage
from inputs.runner.stage import run_checked_stage
from inputs.scene import Scene, load_config

QUICK = {"protocol": {"grow_steps": 3000, "relax_steps": 1000, "shear_revolutions": 0.004,
                      "steady_chunk_revolutions": 0.002, "steady_tolerance": 1.0, "production_s": 2.0},
         "output": {"contact_dt_s": 1.0, "restart_dt_s": 0.0, "frame_dt_s": 1.0}}


def _quick(tmp_path, **contact):
    over = json.loads(json.dumps(QUICK))
    over["contact"] = contact
    scene = Scene(load_config("tiny", overrides=over))
    write_run_dir(scene, tmp_path)
    return scene


@pytest.mark.parametrize("contact", [
    {"pair_style": "classic"},
    {"model": "hertz", "kn": 200000.0},
    {"base_friction": 0.3, "gravity": 1.0},
    {"rolling_friction": 0.1},
], ids=["classic-gran-hooke-history", "hertz", "base-friction", "rolling-resistance"])
@pytest.mark.lammps
def test_contact_variants_run(tmp_path, contact):
    scene = _quick(tmp_path, **contact)
    for stage in ("prepare", "shear", "produce"):
        record = run_checked_stage(scene, tmp_path, stage, echo=False)
        assert record["atoms"] == scene.n_atoms
    assert (tmp_path / "traj.dcd").stat().st_size > 0


@pytest.mark.lammps
def test_lammps_error_line_surfaces(tmp_path):
    _quick(tmp_path)
    with pytest.raises(LammpsError, match=r"ERROR.*prepared\.restart"):
        run_stage(tmp_path, "shear", echo=False)  # no prepared.restart yet: LAMMPS's own ERROR line


@pytest.mark.lammps
def test_early_stop_with_exit_zero_is_a_failure(tmp_path):
    scene = _quick(tmp_path)
    deck = tmp_path / "in.prepare.lmp"
    # a run that LAMMPS ends early and cleanly, as `fix halt ... error soft` does
    deck.write_text(deck.read_text().replace("fix             damp flow viscous",
                                             "fix             stop all halt 500 v_nflow > 0 error soft\nfix             damp flow viscous"))
    with pytest.raises(LammpsError, match="stopped at step"):
        run_stage(tmp_path, "prepare", expect_steps=scene.stage_end_step("prepare"), echo=False)


@pytest.mark.lammps
def test_lost_grains_are_a_failure_even_when_lammps_exits_zero(tmp_path):
    scene = _quick(tmp_path)
    deck = tmp_path / "in.prepare.lmp"
    # let LAMMPS ignore lost atoms and throw one grain out of the box
    text = deck.read_text().replace("norm no lost error", "norm no lost ignore")
    run = "run             {}".format(scene.config["protocol"]["grow_steps"])
    grain = scene.n_wheel + scene.n_ring + 1  # the first flowing grain (teeth come first)
    text = text.replace(run, f"set             atom {grain} vx 1000.0\n{run}", 1)
    deck.write_text(text)
    with pytest.raises(CheckFailed, match="lost grains"):
        run_stage(tmp_path, "prepare", expect_steps=scene.stage_end_step("prepare"),
                  expect_atoms=scene.n_atoms, echo=False)


@pytest.mark.lammps
def test_two_mpi_ranks_run_the_same_deck(tmp_path):
    scene = _quick(tmp_path)
    record = run_checked_stage(scene, tmp_path, "prepare", ranks=2, echo=False)
    assert record["atoms"] == scene.n_atoms
    assert "2 by 1 by 1 MPI processor grid" in (tmp_path / "log.prepare.lammps").read_text()


def test_progress_lines_give_percent_and_eta():
    import time

    from inputs.runner.launch import Progress
    p = Progress("produce", 1000, time.perf_counter())
    assert p.update("Step Atoms KinEng") is None  # header
    assert p.update("   0   610  0.1") is None  # the first step sets the origin
    note = p.update("   500   610  0.1")
    assert note.startswith("couette: produce step 500/1000 (50%)") and "ETA" in note
    assert p.update("   520   610  0.1") is None  # at most one line per 10%


def test_progress_survives_a_reset_timestep_after_a_restart():
    """LIGGGHTS' produce deck runs 0 steps at the restart's step (546120), then resets the clock to 0:
    progress must follow the new clock, not print 224% and then nothing."""
    import time

    from inputs.runner.launch import Progress
    p = Progress("produce", 1000, time.perf_counter())
    assert p.update(" 546120  610  0.1") is None
    assert p.update(" 546120  610  0.1") is None  # beyond the stage's total: the old clock
    assert p.update("      0  610  0.1") is None  # reset_timestep 0: new origin
    note = p.update("    300  610  0.1")
    assert note is not None and note.startswith("couette: produce step 300/1000 (30%)"), note


@pytest.mark.lammps
def test_time_step_too_large_is_detected_and_explained(tmp_path):
    scene = _quick(tmp_path)
    deck = tmp_path / "in.prepare.lmp"
    # 0.5 t_c: stable enough not to lose grains at once, unstable enough to heat the packing
    deck.write_text(deck.read_text().replace(f"timestep        {scene.dt}", f"timestep        {0.5 * scene.contact_time}"))
    with pytest.raises(CheckFailed, match="blew up: the time step is probably too large"):
        run_stage(tmp_path, "prepare", expect_steps=scene.stage_end_step("prepare"), echo=False)


@pytest.mark.lammps
def test_packing_too_dense_or_too_loose_is_refused(tmp_path):
    over = json.loads(json.dumps(QUICK))
    over["grains"] = {"area_fraction": 0.9}
    dense = Scene(load_config("tiny", overrides=over))
    write_run_dir(dense, tmp_path / "dense")
    with pytest.raises(CheckFailed, match="far above jamming"):  # a physics check, not a machine failure
        run_checked_stage(dense, tmp_path / "dense", "prepare", echo=False)
    over["grains"] = {"area_fraction": 0.55}
    loose = Scene(load_config("tiny", overrides=over))
    write_run_dir(loose, tmp_path / "loose")
    record = run_checked_stage(loose, tmp_path / "loose", "prepare", echo=False)
    assert record["packing"]["contacts_per_grain"] < 1.0
    with pytest.raises(CheckFailed, match="too loose to shear|inertial number"):
        run_checked_stage(loose, tmp_path / "loose", "shear", echo=False)
    # the rejected state is kept, but not under the name that says "sheared and accepted"
    assert not (tmp_path / "loose" / "steady.restart").exists()
    assert (tmp_path / "loose" / "steady.rejected.restart").stat().st_size > 0


@pytest.mark.lammps
def test_same_seed_same_preparation(tmp_path):
    runs = []
    for k in range(2):
        scene = _quick(tmp_path / f"s{k}")
        run_checked_stage(scene, tmp_path / f"s{k}", "prepare", echo=False)
        runs.append((tmp_path / f"s{k}" / "system.data").read_text())
    assert runs[0] == runs[1]  # one rank, same seed: bit-identical packing
    over = json.loads(json.dumps(QUICK))
    over["protocol"]["seed"] = 999
    other = Scene(load_config("tiny", overrides=over))
    write_run_dir(other, tmp_path / "s2")
    run_checked_stage(other, tmp_path / "s2", "prepare", echo=False)
    assert (tmp_path / "s2" / "system.data").read_text() != runs[0]


@pytest.mark.lammps
@pytest.mark.parametrize("require", [True, False])
def test_not_steady_fails_or_warns_as_configured(tmp_path, require, capsys):
    over = json.loads(json.dumps(QUICK))
    over["protocol"].update({"steady_tolerance": 1e-9, "max_shear_revolutions": 0.008, "require_steady": require})
    scene = Scene(load_config("tiny", overrides=over))
    write_run_dir(scene, tmp_path)
    run_checked_stage(scene, tmp_path, "prepare", echo=False)
    if require:
        with pytest.raises(LammpsError, match="not steady"):
            run_checked_stage(scene, tmp_path, "shear", echo=False)
    else:
        record = run_checked_stage(scene, tmp_path, "shear", echo=False)
        assert record["steady_state"]["steady"] is False and record["steady_state"]["step"] == scene.shear_max_steps
        assert "not steady" in capsys.readouterr().out


FAKE_ENGINE = r'''
import sys, pathlib
marker = pathlib.Path("attempts")
n = int(marker.read_text()) + 1 if marker.exists() else 1
marker.write_text(str(n))
if n <= int(sys.argv[1]):  # the first N starts die in MPI start-up, as mpich + UCX did under srun
    print("Abort(1091087) on node 0: Fatal error in internal_Init: Other MPI error, error stack:")
    print("MPIR_Init_thread(48)......: UCX ERROR invalid bandwidth")
    sys.exit(15)
print("LAMMPS (fake engine)")
if sys.argv[2] == "error":
    print("ERROR: Invalid fix style (src/modify.cpp:906)")
    sys.exit(1)
log = sys.argv[sys.argv.index("-log") + 1]
import os
pathlib.Path("omp").write_text(os.environ.get("OMP_NUM_THREADS", "unset"))
pathlib.Path(log).write_text("LAMMPS (fake engine)\nTotal wall time: 0:00:00\n")
'''


@pytest.mark.parametrize("failures, mode, attempts, ok", [
    (1, "run", 2, True),     # one failed start, then the run
    (2, "run", 3, True),     # two failed starts, then the run
    (3, "run", 3, False),    # never starts: the MPI line is the error, after 3 attempts
    (0, "error", 1, False),  # an engine error after its banner is not retried
])
def test_mpi_startup_failures_are_retried_but_engine_errors_are_not(tmp_path, monkeypatch, failures, mode, attempts, ok):
    import sys

    from inputs.runner import launch as engine

    script = tmp_path / "fake_lmp.py"
    script.write_text(FAKE_ENGINE)
    (tmp_path / "in.produce.lmp").write_text("# fake deck\n")
    monkeypatch.setattr(engine, "lammps_command", lambda *a, **k: [sys.executable, str(script), str(failures), mode])
    monkeypatch.setattr(engine.time, "sleep", lambda s: None)
    monkeypatch.setenv("OMP_NUM_THREADS", "2")  # what Snakemake sets for a 2-thread rule
    if ok:
        res = run_stage(tmp_path, "produce", echo=False)
        assert res["stage"] == "produce" and (tmp_path / "log.produce.lammps").read_text().startswith("LAMMPS (fake engine)")
        assert (tmp_path / "omp").read_text() == "1"  # one thread per MPI rank, whatever the caller had
    else:
        with pytest.raises(LammpsError, match="UCX ERROR invalid bandwidth" if mode == "run" else "Invalid fix style"):
            run_stage(tmp_path, "produce", echo=False)
    assert int((tmp_path / "attempts").read_text()) == attempts


def test_mpi_startup_failure_needs_both_an_init_error_and_no_banner():
    from inputs.runner.logs import mpi_startup_failed

    assert mpi_startup_failed("Fatal error in PMPI_Init: Other MPI error\n")
    assert not mpi_startup_failed("LAMMPS (22 Jul 2025)\nFatal error in PMPI_Init\n")
    assert not mpi_startup_failed("ERROR: Unknown command: frobnicate\n")


@pytest.mark.lammps
def test_softer_grains_are_a_faster_wheel_in_disguise(tmp_path):
    """Hooke contacts with dt a fixed fraction of t_c: kn/4 doubles t_c, which is the same dimensionless run as
    the wheel at twice the speed (V t_c / d equal). Factors of 2 and 4 are exact in binary, so the two
    trajectories must agree to the last stored bit: a check of the contact time, dt, and the clock mapping
    (frames at the same paper seconds)."""
    import numpy as np

    from postproc import io as pio

    runs = {}
    for name, over in (("soft", {"contact": {"kn": 2500.0}}), ("fast", {"drive": {"wheel_speed": 0.3}})):
        cfg = json.loads(json.dumps(QUICK))
        for k, v in over.items():
            cfg.setdefault(k, {}).update(v)
        scene = Scene(load_config("tiny", overrides=cfg))
        d = tmp_path / name
        write_run_dir(scene, d)
        for stage in ("prepare", "shear", "produce"):
            run_checked_stage(scene, d, stage, echo=False)
        runs[name] = (scene, pio.read_tracks(str(d / "traj.dcd"), str(d / "system.data"), center=(0.0, 0.0),
                                             wheel_radius=scene.config["geometry"]["wheel_radius"], frame_dt=1.0))
    (s1, a), (s2, b) = runs["soft"], runs["fast"]
    assert s1.dt == 2 * s2.dt and s1.production_steps == s2.production_steps
    assert a.n_frames == b.n_frames >= 3
    np.testing.assert_array_equal(a.r, b.r)
    np.testing.assert_array_equal(a.theta, b.theta)
    assert np.abs(a.theta[-1] - a.theta[0]).max() > 0  # grains moved


LOG = """LAMMPS (29 Aug 2024)
   Step          Time          Atoms
         0   0                  610
       100   1                  610
Loop time of 2.5 on 2 procs for 100 steps with 610 atoms

Performance: 1.0 tau/day
80.0% CPU use with 2 MPI tasks x 1 OpenMP threads
   Step          Time          Atoms
       100   1                  610
       300   3                  608
Loop time of 1.5 on 2 procs for 200 steps with 608 atoms

50.0% CPU use with 2 MPI tasks x 1 OpenMP threads
Total wall time: 0:00:04
"""


def test_log_parser_counts_steps_atoms_and_cpu_seconds():
    from inputs.runner.logs import loop_totals, parse_log

    info = parse_log(LOG)
    assert info["last_step"] == 300 and info["atoms"] == {610, 608} and info["finished"]
    assert info["loops"] == [(2.5, 100, 610), (1.5, 200, 608)]
    assert info["cpu_s"] == pytest.approx(2.5 * 2 * 0.8 + 1.5 * 2 * 0.5)  # loop s x procs x % CPU use
    tot = loop_totals(LOG)
    assert tot["steps"] == 300 and tot["n_atoms"] == 608 and tot["loop_s"] == pytest.approx(4.0)
    assert tot["atom_steps_per_s"] == pytest.approx((100 * 610 + 200 * 608) / 4.0)
    assert loop_totals("no loops here")["atom_steps_per_s"] is None


def test_a_run_stopped_in_shear_goes_on_from_its_prepared_packing(tmp_path, monkeypatch):
    """--resume-if-stopped skips complete stages (record + outputs) and runs the rest; a stage that left outputs
    but no record is still refused, and without the flag a complete stage is refused too."""
    from inputs.rundir import RunDir
    from inputs.runner import sequence

    run = tmp_path / "run"
    write_run_dir(Scene(load_config("tiny")), run)
    rd = RunDir(run)
    ran = []

    def fake_stage(scene, path, stage, **kw):
        for f in rd.stage_outputs()[stage]:
            (rd.path / f).write_text("x")
        ran.append(stage)
        return {"stage": stage}

    monkeypatch.setattr(sequence, "run_checked_stage", fake_stage)
    list(sequence.run_stages(run, stage="prepare", echo=False))
    with pytest.raises(FileExistsError, match="stage prepare already wrote"):
        list(sequence.run_stages(run, echo=False))
    list(sequence.run_stages(run, resume_if_stopped=True, echo=False))
    assert ran == ["prepare", "shear", "produce"]
    rd.timing_file("produce").unlink()  # outputs without a record: a stage that did not finish cleanly
    with pytest.raises(FileExistsError, match="stage produce already wrote"):
        list(sequence.run_stages(run, resume_if_stopped=True, echo=False))
