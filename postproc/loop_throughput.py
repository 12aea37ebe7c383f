"""A run's loop throughput from its engine logs: atom-steps per second of wall time.

Read from the engines' own "Loop time of T on P procs for N steps with A atoms" lines in log.<stage>.lammps (LAMMPS
and LIGGGHTS both write that name): throughput = sum(N A) / sum(T), T in wall seconds.
"""
from __future__ import annotations

from pathlib import Path

STAGES = ("prepare", "shear", "produce")


def throughput(run_dir, stages=STAGES) -> dict:
    """Loop throughput of a run's stages from log.<stage>.lammps (the engines' "Loop time" lines).

    Parameters
    ----------
    run_dir : str or Path
        A run directory; absent logs are skipped.
    stages : sequence of str
        The stages whose logs are read.

    Returns
    -------
    dict
        atom_steps (sum N A), loop_s (wall s, sum T), steps (sum N), n_atoms (last loop's A), atom_steps_per_s
        (atom-steps per wall second; None without any loop) and stages (the logs read).
    """
    from inputs.runner.logs import parse_log

    steps = atom_steps = loop_s = 0.0
    atoms, found = 0, []
    for stage in stages:
        log = Path(run_dir) / f"log.{stage}.lammps"
        if not log.exists():
            continue
        found.append(stage)
        for t, n, a in parse_log(log.read_text(errors="replace"))["loops"]:
            steps += n
            atom_steps += n * a
            loop_s += t
            atoms = a
    return {"atom_steps": atom_steps, "loop_s": loop_s, "steps": int(steps), "n_atoms": atoms,
            "atom_steps_per_s": atom_steps / loop_s if loop_s > 0 else None, "stages": found}
