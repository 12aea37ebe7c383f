"""Is the far field's slow motion steady creep or a relaxation that dies out? v_theta(r)/V0 per time part.

    python benchmarks/far_field_drift.py RUN_DIR [RUN_DIR ...] [--parts 4] [--r-min 8] [--out FILE.md]

For each finished run (its run.yaml and trajectory), the production is cut into --parts equal time parts and
postproc.profile.velocity_profile is computed on each (1 d bins, every step binned by its midpoint r). Per bin with
r_lo >= --r-min: v_theta/V0 in each part (V0: the wheel speed from run.yaml), its standard error over grains, and
the least-squares trend of v_theta/V0 over the parts as a change per part relative to the mean, with its standard
error from the parts' scatter; and per part the paper's fits as the report makes them (postproc.profile_fit
.fit_profile on v_theta/V0 with Eq. 9's window as postproc.tables.resolvable applies it: the exponential decay
rate over 0 <= r < 7.5 d and the tail rate over r >= 3 d, 1/d), which separate a change of the profile's
shape from a change of its amplitude (the wheel's slip moves every bin together). Eq. 9's lower limit uses each
part's own frame count, so a part's tail is fitted over fewer (nearer) bins than the whole run's: compare the
parts with each other, not with the report's whole-run tail. A relaxation of the far field
shows as a falling far-field velocity and a rising tail rate; steady creep as trends within their errors. Prints a Markdown table (and writes it with --out, headed by the commit and
the command). Lengths in d, times in s of the paper's clock.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from _harness import publish_runs, runs_parser  # noqa: E402

from postproc.io import read_run_tracks  # noqa: E402
from postproc.profile import bin_edges, velocity_profile  # noqa: E402
from postproc.profile_fit import fit_profile  # noqa: E402
from postproc.tables import resolvable  # noqa: E402
from postproc.tracks import Tracks  # noqa: E402


def part_profiles(tracks: Tracks, parts: int, v0: float) -> tuple[pd.DataFrame, pd.DataFrame]:
    """v_theta/V0 and its standard error per 1 d bin in each of `parts` equal time parts (tidy: part, r_lo, ...),
    and each part's profile fits (part, exp_b, tail_b in 1/d, v_3 = v_theta/V0 in the bin 3 <= r < 4 d)."""
    edges = bin_edges(tracks.r, 1.0)
    T = tracks.n_frames
    cuts = np.linspace(0, T, parts + 1).astype(int)
    rows, fits = [], []
    for k, (a, b) in enumerate(zip(cuts[:-1], cuts[1:])):
        tr = Tracks(r=tracks.r[a:b], theta=tracks.theta[a:b], wheel_radius=tracks.wheel_radius,
                    frame_dt=tracks.frame_dt, ids=tracks.ids, diameter=tracks.diameter)
        prof = velocity_profile(tr, edges=edges)
        rows.append(pd.DataFrame(dict(part=k, r_lo=prof["r_lo"], v=prof["v_theta"] / v0,
                                      se=prof["v_theta_err"] / v0, resolvable=prof["resolvable"])))
        prof["resolvable"] = resolvable(prof, v0, tracks.frame_dt)  # Eq. 9 as the report applies it
        fit = fit_profile(prof, v0=v0)
        v3 = prof.loc[np.isclose(prof["r_lo"], 3.0), "v_theta"]
        fits.append(dict(part=k, exp_b=fit["exp_b"], tail_b=fit["tail_b"], n_tail=fit["n_tail"],
                         v_3=float(v3.iloc[0]) / v0 if len(v3) else np.nan))
    return pd.concat(rows, ignore_index=True), pd.DataFrame(fits)


def trends(tab: pd.DataFrame, r_min: float) -> pd.DataFrame:
    """Per bin with r_lo >= r_min: the mean of v/V0 over the parts and its fitted change per part, relative."""
    out = []
    for r_lo, g in tab[tab["r_lo"] >= r_min].groupby("r_lo"):
        g = g.sort_values("part")
        x, y = g["part"].to_numpy(float), g["v"].to_numpy(float)
        if len(x) < 3 or not np.isfinite(y).all():
            continue
        (slope, icpt), cov = np.polyfit(x, y, 1, cov=True)
        mean = float(y.mean())
        row = dict(r_lo=r_lo, mean_v_over_V0=mean, change_per_part=slope / mean,
                   change_se=float(np.sqrt(cov[0, 0])) / abs(mean))
        row.update({f"part{int(p)}": v for p, v in zip(x, y)})
        out.append(row)
    return pd.DataFrame(out)


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    ap = runs_parser(__doc__)
    ap.add_argument("--parts", type=int, default=4, help="equal time parts of the production (default 4)")
    ap.add_argument("--r-min", type=float, default=8.0, help="smallest r_lo shown, d (default 8)")
    args = ap.parse_args(argv)
    if args.parts < 3:
        raise SystemExit("--parts must be >= 3 (a trend needs three points)")
    blocks = []
    for d in args.runs:
        tracks, cfg = read_run_tracks(d)
        v0 = float(cfg["wheel_speed_d_per_s"])
        parts, fits = part_profiles(tracks, args.parts, v0)
        tab = trends(parts, args.r_min)
        span = tracks.n_frames * tracks.frame_dt
        blocks.append(f"### {d.name}: {tracks.n_grains} grains, {tracks.n_frames} frames ({span:.0f} s) in "
                      f"{args.parts} parts of {span / args.parts:.0f} s\n\n"
                      + fits.to_markdown(index=False, floatfmt=".3g") + "\n\n"
                      + tab.to_markdown(index=False, floatfmt=".3g") + "\n")
    publish_runs("Far-field drift per time part", "far_field_drift.py", argv, blocks, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
