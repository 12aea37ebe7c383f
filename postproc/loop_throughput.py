"""A run's loop throughput from its engine logs: atom-steps per second of wall time.

Read from the engines' own "Loop time of T on P procs for N steps with A atoms" lines in a stage's logs (LAMMPS
and LIGGGHTS both write log.<stage>.lammps): throughput = sum(N A) / sum(T), T in wall seconds. A stage resumed
after a stop has two logs (STAGE_LOGS): a resumed production's loops are in log.resume.lammps (its stopped deck's
log.produce.lammps has no finished production loop), a resumed shear's stopped deck is kept as
log.shear.stopped.lammps (its finished chunks are measured loops too). A rate, so loops a resume ran again count.
"""
from __future__ import annotations

from pathlib import Path

STAGES = ("prepare", "shear", "produce")
STAGE_LOGS = {"prepare": ("log.prepare.lammps",),
              "shear": ("log.shear.lammps", "log.shear.stopped.lammps"),
              "produce": ("log.produce.lammps", "log.resume.lammps")}


def throughput(run_dir, stages=STAGES) -> dict:
    """Loop throughput of a run's stages from their logs (STAGE_LOGS; the engines' "Loop time" lines).

    Parameters
    ----------
    run_dir : str or Path
        A run directory; absent logs are skipped.
    stages : sequence of str
        The stages whose logs are read (names of STAGE_LOGS, or any stage X: log.X.lammps).

    Returns
    -------
    dict
        atom_steps (sum N A), loop_s (wall s, sum T), steps (sum N), n_atoms (last loop's A), atom_steps_per_s
        (atom-steps per wall second; None without any loop) and stages (the stages with at least one log).
    """
    from inputs.runner.logs import parse_log

    steps = atom_steps = loop_s = 0.0
    atoms, found = 0, []
    for stage in stages:
        logs = [Path(run_dir) / name for name in STAGE_LOGS.get(stage, (f"log.{stage}.lammps",))]
        logs = [log for log in logs if log.exists()]
        if logs:
            found.append(stage)
        for log in logs:
            for t, n, a in parse_log(log.read_text(errors="replace"))["loops"]:
                steps += n
                atom_steps += n * a
                loop_s += t
                atoms = a
    return {"atom_steps": atom_steps, "loop_s": loop_s, "steps": int(steps), "n_atoms": atoms,
            "atom_steps_per_s": atom_steps / loop_s if loop_s > 0 else None, "stages": found}
