"""The workflow on SLURM: the profiles' resources in a dry run, and the tiny preset through a real
one-node SLURM cluster on loopback (munged, slurmctld, slurmd started here, stopped by PID).

The cluster test needs root and Debian's slurmctld, slurmd, slurm-client and munge (installed with
apt-get when missing; about 10 s); it takes minutes, most of it LAMMPS and the executor's status
polling. It writes /etc/slurm/slurm.conf (SLURM's clients inside a job read only that file) and
removes it again, holding a lock so that two test sessions never share the file.
"""
from __future__ import annotations

import fcntl
import math
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from slurm.cluster import SlurmCluster, ensure_installed, why_unusable
from snakemake_dry import dry_run

from inputs.plan import make_plan
from inputs.scene import Scene, load_config

REPO = Path(__file__).resolve().parents[1]
SLURM_PROFILE = REPO / "workflow" / "profiles" / "slurm"
DEFAULT_PROFILE = REPO / "workflow" / "profiles" / "default"
LAMMPS_RULES = ("prepare", "shear", "produce")
RULES = ("render", *LAMMPS_RULES, "analyze")
SUBMITTED_RULES = (*RULES, "model", "report")  # the default target's jobs on SLURM (`all` is local)
TABLES = ("profile", "msd", "diffusivity", "diffusivity_gk", "angles", "phi_min")
LOCK = Path("/run/lock/couette-slurm-test.lock") if Path("/run/lock").is_dir() else Path("/tmp/couette-slurm-test.lock")

slurm_plugin = pytest.importorskip(
    "snakemake_executor_plugin_slurm",
    reason="snakemake-executor-plugin-slurm is not installed (pip install 'snakemake-executor-plugin-slurm>=2.8,<3')",
)


def _env(env_extra: dict | None = None) -> dict:
    env = {k: v for k, v in os.environ.items()
           if not k.startswith(("SLURM_", "SBATCH_", "SRUN_", "COUETTE_SLURM_"))}
    env["PATH"] = f"{Path(sys.prefix) / 'bin'}:{env.get('PATH', '')}"
    env.update(env_extra or {})
    return env


def _snakemake(workdir: Path, *args: str, env_extra: dict | None = None, timeout: float = 300):
    """A real snakemake process (jobs run)."""
    exe = Path(sys.prefix) / "bin" / "snakemake"
    cmd = [str(exe if exe.exists() else shutil.which("snakemake")), "-s", str(REPO / "Snakefile"),
           "--directory", str(workdir), *args]
    return subprocess.run(cmd, capture_output=True, text=True, env=_env(env_extra), timeout=timeout, cwd=workdir)


def _dry(workdir: Path, *args: str, env_extra: dict | None = None):
    """A dry run (``-n``) in this process (tests/snakemake_dry.py)."""
    return dry_run(["-s", str(REPO / "Snakefile"), "--directory", str(workdir), "-n", *args], cwd=workdir,
                   env=_env(env_extra))


def _job_blocks(text: str) -> dict[str, dict]:
    """rule name -> {'resources': {k: v}, 'shell': command} from snakemake's job listing."""
    jobs = {}
    for block in re.split(r"\n(?=\[[^\]]+\]\nrule |rule )", text):
        m = re.search(r"^rule (\w+):", block, re.M)
        if not m:
            continue
        res = re.search(r"^\s+resources: (.*)$", block, re.M)
        shell = re.search(r"^Shell command: (.*)$", block, re.M)
        pairs = dict(kv.split("=", 1) for kv in res.group(1).split(", ")) if res else {}
        jobs[m.group(1)] = {"resources": pairs, "shell": shell.group(1) if shell else ""}
    return jobs


# -- the profiles, dry runs (no cluster) ---------------------------------------------------------

def test_slurm_profile_dry_run_paper_requests_64_srun_tasks(tmp_path):
    proc = _dry(tmp_path, "--profile", str(SLURM_PROFILE), "--config", "runs=[paper]")
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out[-4000:]
    jobs = _job_blocks(out)
    assert set(RULES) <= set(jobs), sorted(jobs)
    # each LAMMPS job's runtime is its plan's wall time x the config's safety factor (3), at least 10 minutes
    plan = make_plan(Scene(load_config("paper")))
    runtimes = {st: str(max(10, math.ceil(plan["wall_s"][st] * 3.0 / 60))) for st in LAMMPS_RULES}
    assert int(runtimes["shear"]) > int(runtimes["produce"]) >= 10, runtimes
    for rule in LAMMPS_RULES:
        res = jobs[rule]["resources"]
        assert res["tasks"] == "64" and res["mpi"] == "srun" and res["cpus_per_task"] == "1", (rule, res)
        assert res["runtime"] == runtimes[rule] and res["mem_mb_per_cpu"] == "1000", (rule, res)
        assert "--ranks 64 --launcher srun" in jobs[rule]["shell"], jobs[rule]["shell"]
    assert jobs["render"]["resources"]["runtime"] == "10"
    assert jobs["analyze"]["resources"]["runtime"] == "240"
    # no partition or account unless the environment names them
    assert not any(k.startswith("slurm_") for j in jobs.values() for k in j["resources"]), jobs
    print("paper preset on SLURM (dry run):")
    for rule in RULES:
        print(f"  {rule}: " + ", ".join(f"{k}={v}" for k, v in jobs[rule]["resources"].items()
                                         if k in ("tasks", "mpi", "cpus_per_task", "runtime", "mem_mb_per_cpu")))


def test_slurm_profile_takes_partition_and_account_from_environment(tmp_path):
    proc = _dry(tmp_path, "--profile", str(SLURM_PROFILE), "--config", "runs=[tiny]",
                      env_extra={"COUETTE_SLURM_PARTITION": "short", "COUETTE_SLURM_ACCOUNT": "proj42"})
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out[-4000:]
    jobs = _job_blocks(out)
    for rule in RULES:
        res = jobs[rule]["resources"]
        assert res["slurm_partition"] == "short" and res["slurm_account"] == "proj42", (rule, res)
    # a 1-rank preset still asks for 2 tasks: the executor refuses an MPI job of 1 task
    for rule in LAMMPS_RULES:
        assert jobs[rule]["resources"]["tasks"] == "2", jobs[rule]
        assert "--ranks 2 --launcher srun" in jobs[rule]["shell"]


def test_slurm_profile_keeps_liggghts_twins_on_one_task_without_srun(tmp_path):
    proc = _dry(tmp_path, "--profile", str(SLURM_PROFILE), "--config", "runs=[tiny]", "cross_engine=[tiny]")
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out[-4000:]
    jobs = _job_blocks(out)
    for rule in LAMMPS_RULES:  # the LAMMPS run: srun, >= 2 tasks
        assert jobs[rule]["resources"]["mpi"] == "srun" and jobs[rule]["resources"]["tasks"] == "2", jobs[rule]
        liggghts = jobs[f"{rule}_liggghts"]  # its LIGGGHTS twin: one rank, no srun (LIGGGHTS refuses > 1 here)
        assert liggghts["resources"]["tasks"] == "1" and liggghts["resources"]["mpi"] == "mpirun", liggghts
        assert "results/tiny-liggghts" in liggghts["shell"] and "--ranks 1 " in liggghts["shell"], liggghts["shell"]


def test_default_profile_runs_locally_with_mpirun(tmp_path):
    proc = _dry(tmp_path, "--workflow-profile", str(DEFAULT_PROFILE), "--config", "runs=[small]")
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out[-4000:]
    jobs = _job_blocks(out)
    for rule in LAMMPS_RULES:
        assert jobs[rule]["resources"]["tasks"] == "2" and jobs[rule]["resources"]["mpi"] == "mpirun", jobs[rule]
        assert "--ranks 2 --launcher mpirun" in jobs[rule]["shell"]
    assert "SLURM" not in out and not any(k.startswith("slurm_") for j in jobs.values() for k in j["resources"])


# -- the tiny preset on a real SLURM -------------------------------------------------------------

@pytest.fixture(scope="module")
def slurm_cluster(tmp_path_factory):
    # COUETTE_SLURM_TEST=1 (CI sets it) asks for the real run: then a machine that cannot host the cluster fails
    skip = pytest.fail if os.environ.get("COUETTE_SLURM_TEST") == "1" else pytest.skip
    why = why_unusable()
    if why:
        skip(why)
    ensure_installed()
    LOCK.parent.mkdir(parents=True, exist_ok=True)
    lock = open(LOCK, "w")
    deadline = time.monotonic() + 600
    while True:
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
            break
        except BlockingIOError:
            if time.monotonic() > deadline:
                lock.close()
                skip(f"another test session's SLURM cluster has held {LOCK} for 10 minutes")
            time.sleep(2)
    cluster = SlurmCluster(tmp_path_factory.mktemp("slurm"))
    try:
        cluster.start()
        yield cluster
    finally:
        cluster.stop()
        fcntl.flock(lock, fcntl.LOCK_UN)
        lock.close()


@pytest.mark.lammps
@pytest.mark.skipif(os.environ.get("COUETTE_SLURM_TEST") != "1",
                    reason="the real one-node SLURM run is opt-in for users (it installs Debian's slurm-wlm and munge "
                           "and runs daemons as root; 2 min on an idle machine, up to 20 min loaded); CI runs it: "
                           "COUETTE_SLURM_TEST=1 pytest tests/test_slurm.py")
def test_tiny_preset_runs_through_slurm(slurm_cluster, tmp_path):
    cluster = slurm_cluster
    t0 = time.monotonic()
    proc = _snakemake(
        tmp_path, "--profile", str(SLURM_PROFILE), "--config", "runs=[tiny]",
        # no accounting daemon here: squeue answers the status queries (MinJobAge = 3600 s)
        "--slurm-status-command", "squeue",
        # poll soon after each submission (the executor's defaults suit a real queue)
        "--slurm-init-seconds-before-status-checks", "2", "--seconds-between-status-checks", "3",
        "--slurm-keep-successful-logs",
        # mpich's UCX netmod fails MPI_Init now and then under srun (rank 1: "UCX ERROR failed
        # to unpack address, invalid bandwidth 0.00", cf. pmodels/mpich#7417; a rerun of the
        # same step passes): snakemake resubmits a failed job
        "--retries", os.environ.get("COUETTE_SLURM_TEST_RETRIES", "3"),
        env_extra={"COUETTE_SLURM_PARTITION": cluster.partition},
        timeout=float(os.environ.get("COUETTE_SLURM_TEST_TIMEOUT", 1800)),
    )
    wall = time.monotonic() - t0
    out = proc.stdout + proc.stderr
    print(f"snakemake --executor slurm, tiny preset: {wall:.0f} s wall, exit {proc.returncode}")
    rule_logs = "\n".join(f"==> {p} <==\n" + p.read_text(errors="replace")[-2000:]
                          for p in sorted((tmp_path / "results" / "tiny" / "logs").glob("*.log")))
    assert proc.returncode == 0, out[-6000:] + "\n" + rule_logs + "\n" + cluster.logs()

    # every rule of the default target (all but `all`) went out with sbatch: snakemake's job ids are SLURM's.
    # A rule's block names its snakemake jobid; submissions may come after later blocks (model and report go
    # out together), so they are matched by that jobid, not by position
    job_rule = {}
    for block in re.split(r"\n(?=\[[^\]]+\]\n(?:local)?rule )", out):
        rule = re.search(r"^rule (\w+):", block, re.M)
        job = re.search(r"^\s+jobid: (\d+)$", block, re.M)
        if rule and job:
            job_rule[job.group(1)] = rule.group(1)
    submitted = {job_rule[j]: sid for j, sid in re.findall(r"Job (\d+) has been submitted with SLURM jobid (\d+)", out)
                 if j in job_rule}
    assert set(submitted) == set(SUBMITTED_RULES), (submitted, out[-4000:])

    # slurmctld took and finished each of them, exit 0
    ctld = cluster.ctld_log.read_text(errors="replace")
    for rule, jobid in submitted.items():
        assert f"_slurm_rpc_submit_batch_job: JobId={jobid} " in ctld, (rule, jobid)
        assert f"_job_complete: JobId={jobid} WEXITSTATUS 0" in ctld, (rule, jobid, ctld[-3000:])
    states = {j["id"]: j["state"] for j in cluster.jobs()}
    assert all(states.get(j) == "COMPLETED" for j in submitted.values()), states

    # the profile's requests reached sbatch: 2 tasks of 1 CPU for LAMMPS, on the partition asked for
    for rule in LAMMPS_RULES:
        show = cluster.run(["scontrol", "show", "job", submitted[rule]]).stdout
        assert re.search(r"\bNumTasks=2\b", show) and re.search(r"CPUs/Task=1\b", show), show
        assert f"Partition={cluster.partition}" in show and f"Comment=rule_{rule}_wildcards_tiny" in show, show

    # inside each LAMMPS job `srun` started a job step, and it was one MPI job of 2 ranks
    slurmd = cluster.slurmd_log.read_text(errors="replace")
    run = tmp_path / "results" / "tiny"
    for rule in LAMMPS_RULES:
        assert re.search(rf"launch task StepId={submitted[rule]}\.0 ", slurmd), (rule, slurmd[-3000:])
        log = (run / f"log.{rule}.lammps").read_text()
        assert "2 by 1 by 1 MPI processor grid" in log, rule
        assert re.search(r"^Loop time of [0-9.eE+-]+ on 2 procs", log, re.M), rule
        assert f"--stage {rule} --ranks 2 --launcher srun" in out, rule

    # and the analysis tables came back
    for table in TABLES:
        df = pd.read_csv(run / "analysis" / f"{table}.csv")
        assert len(df) > 0, table
    profile = pd.read_csv(run / "analysis" / "profile.csv")
    assert {"r_lo", "v_theta"} <= set(profile.columns)
