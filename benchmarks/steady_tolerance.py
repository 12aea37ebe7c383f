"""What the shear's trend test would say at other tolerances, from finished runs' shear traces.

    python benchmarks/steady_tolerance.py RUN_DIR [RUN_DIR ...] [--tolerances 0 0.02 0.05] [--results FILE.md]

Why: the trend test (inputs.steadiness.trend) calls torque or pressure flat when its fitted change over the last
half revolution is within 2 standard errors of zero *or* below protocol.steady_tolerance of its mean (band:
0.05). The second clause accepts a slow, significant drift. This table shows, per run, the fitted change of each
quantity over the window (relative to its mean, with its 1-sigma error and the change in sigmas), and the verdict
at each tolerance (0 is the noise-only test). It reads only shear_trace.dat and scene.json: no LAMMPS.

Prints a Markdown table and writes it to --results when given. A benchmark, not a test.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

from _harness import publish

from inputs.scene import Scene, validate
from inputs.steadiness import shear_trend


def verdicts(run: Path, tolerances: list[float]) -> dict:
    """One table row: the run's trend at each tolerance (relative changes dimensionless, windows in revolutions)."""
    scene = Scene(validate(json.loads((run / "scene.json").read_text())["config"]))
    per_rev = scene.wheel_period / scene.dt
    base = shear_trend(run, per_rev, 0.0)
    row = {"run": str(run),
           "window_rev": round(base.get("window_revolutions", float("nan")), 3), "points": base["n_points"]}
    for q in ("pressure", "torque"):
        if q in base:
            rel, err = base[q]["relative_change"], base[q]["change_err"] / abs(base[q]["mean"])
            row[q] = f"{100 * rel:+.1f}% ± {100 * err:.1f}% ({rel / err:+.1f}σ)"
    for tol in tolerances:
        row[f"flat at {tol:g}"] = shear_trend(run, per_rev, tol)["flat"]
    return row


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("runs", type=Path, nargs="+", help="finished run directories (shear_trace.dat, scene.json)")
    p.add_argument("--tolerances", type=float, nargs="+", default=[0.0, 0.02, 0.05])
    p.add_argument("--results", type=Path, default=None)
    args = p.parse_args(argv)
    rows = [verdicts(r, args.tolerances) for r in args.runs]
    cols = list(rows[0])
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    lines += ["| " + " | ".join(str(r.get(c, "")) for c in cols) + " |" for r in rows]
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                            cwd=Path(__file__).parent).stdout.strip()
    cmd = "python benchmarks/steady_tolerance.py " + " ".join(sys.argv[1:] if argv is None else argv)
    publish(f"The shear's trend test at other tolerances (commit {commit})", cmd, "\n".join(lines),
            os.getloadavg()[0], args.results)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
