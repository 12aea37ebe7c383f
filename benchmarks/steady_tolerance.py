"""What the shear's trend test would say at other tolerances, from finished runs' shear traces.

    python benchmarks/steady_tolerance.py RUN_DIR [RUN_DIR ...] [--tolerances 0 0.02 0.05] [--results FILE.md]

Why: the trend test (inputs.steadiness.trend) calls torque or pressure flat when its fitted change over the last
half revolution is within 2 standard errors of zero *or* below protocol.steady_tolerance of its mean (band:
0.05). The second clause accepts a slow, significant drift. This table shows, per run, the fitted change of each
quantity over the window (relative to its mean, with its 1-sigma error and the change in sigmas), and the verdict
at each tolerance (0 is the noise-only test). It reads only shear_trace.dat and scene.json (the clock the run
recorded, derived wheel_period and dt, so older runs read as they ran): no LAMMPS.

Prints a Markdown table and writes it to --results when given. A benchmark, not a test.
"""
from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

from _harness import publish

from inputs.steadiness import shear_trend
from postproc.provenance import head_commit

ROOT = Path(__file__).resolve().parents[1]


def _change(q: dict) -> str:
    """'-1.2% ± 0.4% (-3.0σ)' for one quantity's trend entry: its change relative to its mean (negative when its
    magnitude falls, as trend's relative_change); '' when the mean is 0."""
    mean, err = q["mean"], q["change_err"]
    if mean == 0:
        return ""
    rel, rel_err = q["change"] / mean, err / abs(mean)
    sig = f" ({rel / rel_err:+.1f}σ)" if err > 0 else ""
    return f"{100 * rel:+.1f}% ± {100 * rel_err:.1f}%{sig}"


def verdicts(run: Path, tolerances: list[float]) -> dict:
    """One table row: the run's trend at each tolerance (relative changes dimensionless, windows in revolutions)."""
    derived = json.loads((Path(run) / "scene.json").read_text())["derived"]
    per_rev = derived["wheel_period"] / derived["dt"]
    base = shear_trend(run, per_rev, 0.0)
    row = {"run": _shown(Path(run)), "window_rev": round(base.get("window_revolutions", float("nan")), 3),
           "points": base["n_points"]}
    for q in ("pressure", "torque"):
        row[q] = _change(base[q]) if q in base else ""
    for tol in tolerances:
        row[f"flat at {tol:g}"] = shear_trend(run, per_rev, tol)["flat"]
    row["reason"] = base.get("reason", "")
    return row


def _shown(path: Path) -> str:
    """The run's path relative to the repository when it lies inside it (as the recorded command gives it)."""
    try:
        return str(path.resolve().relative_to(ROOT))
    except ValueError:
        return str(path)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("runs", type=Path, nargs="+", help="finished run directories (shear_trace.dat, scene.json)")
    p.add_argument("--tolerances", type=float, nargs="+", default=[0.0, 0.02, 0.05])
    p.add_argument("--results", type=Path, default=None)
    args = p.parse_args(argv)
    rows = [verdicts(r, args.tolerances) for r in args.runs]
    cols = list(dict.fromkeys(k for r in rows for k in r))
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    lines += ["| " + " | ".join(str(r.get(c, "")) for c in cols) + " |" for r in rows]
    commit = head_commit()
    # the command as run from the repository's root, whatever the working directory was
    shown = [_shown(r) for r in args.runs] + ["--tolerances", *map(str, args.tolerances)]
    if args.results:
        shown += ["--results", _shown(args.results)]
    cmd = "python benchmarks/steady_tolerance.py " + " ".join(shown)
    publish(f"The shear's trend test at other tolerances (commit {commit})", cmd, "\n".join(lines),
            os.getloadavg()[0], args.results)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
