"""How the flow-removal profile's bin width moves the far-field D_rθ, φ_min and D/γ̇ of finished runs.

    python benchmarks/flow_removal_resolution.py RUN_DIR [RUN_DIR ...] [--widths 1 0.25 0.125] [--out FILE.md]

Each run's trajectory is analysed again (postproc.analyze.analyze, the measurement bins 1 d) with "current" flow
removal through an angular-velocity profile on --widths bins (AnalysisParameters.flow_bin_width), into a
temporary directory; the report's own rows (postproc.report.numbers) then give D_rθ far (MSD and cross-correlation,
the diffusive bins from 3 d), φ_min far, and D_rr/γ̇, D_θθ/γ̇ per bin (2 ≤ r < 7.5 d), each with its 95% CI from the
joint resamples. A profile through 1 d bin means, linearly interpolated, leaves a residual flow whose slope is a
spurious shear: it couples to the radial steps as a positive D_rθ (tests/test_flow_removal.py). The last block is
the change from the widest to each finer width, per run and its mean over runs ± the standard error (the same
trajectories: paired). Prints a Markdown table (written with --out, headed by the commit and the command).
D in d²/s, angles in degrees, lengths in d.
"""
from __future__ import annotations

import sys
import tempfile
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from _harness import publish_runs, runs_parser  # noqa: E402

from postproc.analyze import analyze  # noqa: E402
from postproc.io import read_run_tracks  # noqa: E402
from postproc.report import numbers as N  # noqa: E402
from postproc.report.numbers_beyond_d import _angle_rows  # noqa: E402
from postproc.report.runs import load_run  # noqa: E402

ROWS = {  # column name: the report's quantity
    "D_rθ far, MSD": "D_rθ away from the wheel (diffusive bins r ≥ 3 d, MSD)",
    "D_rθ far, cross-corr.": "D_rθ away from the wheel (diffusive bins r ≥ 3 d, cross-correlation)",
    "φ_min far": "φ_min away from the wheel (mean over the diffusive bins r ≥ 3 d)",
    "D_rr/γ̇ per bin": "D_rr/γ̇, mean over bins 2 ≤ r < 7.5 d",
    "D_θθ/γ̇ per bin": "D_θθ/γ̇, mean over bins 2 ≤ r < 7.5 d",
}


def rows_at(run_dir: Path, tracks, width: float) -> dict:
    """The ROWS quantities (value, CI) of one run analysed with flow_bin_width = width (d)."""
    with tempfile.TemporaryDirectory() as tmp:
        t = analyze(tracks, tmp, flow_bin_width=width)
    meta = load_run(run_dir).meta
    run = SimpleNamespace(diff=t["diffusivity"], gk=t["diffusivity_gk"], boot=t["diffusivity_boot"],
                          gk_boot=t["diffusivity_gk_boot"], phi_min=t["phi_min"], shear_fits=t["shear_fits"],
                          meta=meta, chains=None)
    got = {r["quantity"]: r for r in N._drt_rows([run]) + _angle_rows([run]) + N._shear_rows([run])}
    return {k: (float(got[q]["simulated_value"]), float(got[q]["ci_lo"]), float(got[q]["ci_hi"])) for k, q in ROWS.items()}


def main(argv=None) -> int:
    ap = runs_parser(__doc__)
    ap.add_argument("--widths", nargs="+", type=float, default=[1.0, 0.25, 0.125], help="flow_bin_width values, d")
    a = ap.parse_args(argv)
    recs = []
    for d in a.runs:
        tracks, _ = read_run_tracks(d)
        for w in a.widths:
            for k, (v, lo, hi) in rows_at(d, tracks, w).items():
                recs.append(dict(run=d.name, width=w, quantity=k, value=v, lo=lo, hi=hi))
            print(f"flow_removal_resolution: {d.name} at {w:g} d done", file=sys.stderr, flush=True)
    df = pd.DataFrame(recs)
    fmt = lambda v: f"{v:+.3g}" if abs(v) < 1e-2 or abs(v) >= 100 else f"{v:+.4f}"  # noqa: E731
    lines = ["| run | flow bins, d | " + " | ".join(ROWS) + " |", "|---|---|" + "---|" * len(ROWS)]
    for (run, w), g in df.groupby(["run", "width"], sort=False):
        g = g.set_index("quantity")
        lines.append(f"| {run} | {w:g} | " + " | ".join(f"{fmt(g.loc[k, 'value'])} [{fmt(g.loc[k, 'lo'])}, {fmt(g.loc[k, 'hi'])}]"
                                                         for k in ROWS) + " |")
    wide = df.pivot_table(index=["run", "quantity"], columns="width", values="value")
    base = max(a.widths)
    lines += ["", f"Change from {base:g} d bins (paired, same trajectories): per run, then the mean over runs ± its "
                  "standard error", "", "| flow bins, d | " + " | ".join(ROWS) + " |", "|---|" + "---|" * len(ROWS)]
    for w in sorted(set(a.widths) - {base}, reverse=True):
        cells = []
        for k in ROWS:
            delta = (wide[w] - wide[base]).xs(k, level="quantity")
            se = delta.std(ddof=1) / np.sqrt(len(delta)) if len(delta) > 1 else np.nan
            cells.append(f"{fmt(delta.mean())} ± {abs(se):.2g} (" + ", ".join(fmt(x) for x in delta) + ")")
        lines.append(f"| {w:g} | " + " | ".join(cells) + " |")
    publish_runs("Far-field D_rθ, φ_min and D/γ̇ against the flow-removal profile's bin width", Path(__file__).name,
                 sys.argv[1:] if argv is None else list(argv), ["\n".join(lines) + "\n"], a.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
