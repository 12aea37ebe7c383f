"""Parallel scaling of one stage: 1 and 2 MPI ranks against OpenMP threads (LAMMPS's OPENMP package, `-sf omp -pk omp
T`), on a run directory's shear stage from its prepared packing.

    python benchmarks/scaling.py RUN_DIR [--cases 1x1 2x1 1x2] [--steps N] [--out benchmarks/results/scaling.md]

A case RxT is R MPI ranks x T OpenMP threads. Each runs RUN_DIR's in.shear.lmp in a copy of RUN_DIR (prepared.restart
and the decks only), and reports LAMMPS's loop wall seconds, its CPU seconds, atom-steps per wall second and the
parallel efficiency against 1x1 (rate / (R x T x rate of 1x1)). With --steps N every case runs the deck's set-up
and its first N steps of shear only (the same steps for every case; the steady-state loop is cut). Wall time is only meaningful on an idle machine:
the table states the load average when it was measured.
"""
from __future__ import annotations

import argparse
import os
import shutil
import subprocess
from pathlib import Path

import pandas as pd
from _harness import publish

from inputs.runner.launch import lammps_command
from inputs.runner.logs import loop_totals


def fixed_steps_deck(deck: str, steps: int) -> str:
    """The shear deck up to its first `run`, which becomes `run steps`; the steady-state loop after it is cut."""
    lines = deck.splitlines()
    first = next(i for i, line in enumerate(lines) if line.split()[:1] == ["run"])
    return "\n".join(lines[:first] + [f"run             {steps}"]) + "\n"


def run_case(run_dir: Path, work: Path, ranks: int, threads: int, steps: int | None = None) -> dict:
    case = work / f"{ranks}x{threads}"
    shutil.rmtree(case, ignore_errors=True)
    case.mkdir(parents=True)
    shutil.copy(run_dir / "prepared.restart", case / "prepared.restart")
    deck = (run_dir / "in.shear.lmp").read_text()
    (case / "in.shear.lmp").write_text(fixed_steps_deck(deck, steps) if steps else deck)
    cmd = lammps_command(ranks) + ["-in", "in.shear.lmp", "-log", "log.shear.lammps", "-screen", "none"]
    if threads > 1:
        cmd += ["-sf", "omp", "-pk", "omp", str(threads)]
    subprocess.run(cmd, cwd=case, check=True, env={**os.environ, "OMP_NUM_THREADS": str(threads)})
    tot = loop_totals((case / "log.shear.lammps").read_text())
    return {"case": f"{ranks}x{threads}", "ranks": ranks, "threads": threads, "atoms": tot["n_atoms"],
            "steps": tot["steps"], "loop_s": round(tot["loop_s"], 1), "cpu_s": round(tot["cpu_s"], 1),
            "M atom-steps/s": round(tot["atom_steps_per_s"] / 1e6, 2)}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run_dir", type=Path)
    p.add_argument("--cases", nargs="+", default=["1x1", "2x1", "1x2"])
    p.add_argument("--steps", type=int, help="run this many shear steps in every case (default: the whole deck)")
    p.add_argument("--work", type=Path, default=Path("benchmarks/out/scaling"))
    p.add_argument("--out", type=Path)
    args = p.parse_args(argv)
    load = os.getloadavg()[0]
    rows = [run_case(args.run_dir, args.work, *map(int, c.split("x")), args.steps) for c in args.cases]
    base = rows[0]["M atom-steps/s"]
    for r in rows:
        r["efficiency"] = round(r["M atom-steps/s"] / (r["ranks"] * r["threads"] * base), 2)
    table = pd.DataFrame(rows).to_markdown(index=False)
    command = (f"python benchmarks/scaling.py {args.run_dir} --cases {' '.join(args.cases)}"
               f"{f' --steps {args.steps}' if args.steps else ''}")
    publish("Scaling of the shear stage (benchmarks/scaling.py)", command, table, load, args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
