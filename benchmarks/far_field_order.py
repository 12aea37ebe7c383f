"""Does the far field creep where it is ordered or where it is not? Hexatic order against v_theta per grain.

    python benchmarks/far_field_order.py RUN_DIR [RUN_DIR ...] [--every 25] [--r-min 3] [--r-max 21] [--out FILE.md]

For each finished run (its run.yaml and trajectory), every --every'th frame of the production: each flowing grain's
bond-orientational order psi6 = mean over its neighbours k (centres within --cutoff d; a grain with fewer than
MIN_NEIGHBOURS is left out of that frame, since one or two bonds read as perfect order) of exp(6 i theta_jk), and
|psi6| averaged over those frames per grain; each grain's mean tangential velocity, its angular displacement over
the whole production times its mean radius, over the production's length. The profile falls ~0.5-0.7 /d, so
within a bin a grain further out is slower whatever its order: each grain's velocity is compared with the
profile at its own mean r (the mean velocity of the grains in its 0.25 d slice), q = v / v_profile(r). Per 2 d
bin of the grains' mean r: the fraction with mean |psi6| > 0.7 (the issue's "ordered" threshold), v_theta/V0
of the bin, mean q of the ordered and of the other grains with standard errors over grains (grains in one
patch move together, so these understate the error), and the rank correlation of |psi6| with q over the bin's
grains. Order that blocks the creep would show as q < 1 for ordered grains; a creep carried by disordered
boundaries between crystallites as q > 1 for the others. Prints a Markdown table (and writes it with --out,
headed by the commit and the command). Lengths in d, times in s of the paper's clock.
"""
from __future__ import annotations

import sys
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.spatial import cKDTree
from scipy.stats import spearmanr

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from _harness import publish_runs, runs_parser  # noqa: E402

from postproc.io import read_run_tracks  # noqa: E402

ORDERED = 0.7  # |psi6| above which a grain counts as ordered
MIN_NEIGHBOURS = 4  # fewer bonds than this give no psi6 in that frame
SLICE = 0.25  # d: the slices of mean r whose mean velocity is each grain's reference


def psi6_modulus(x: np.ndarray, y: np.ndarray, cutoff: float) -> np.ndarray:
    """|psi6| per grain of one frame (positions in d); NaN for a grain with fewer than MIN_NEIGHBOURS within cutoff (d)."""
    pairs = cKDTree(np.c_[x, y]).query_pairs(cutoff, output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    z = np.exp(6j * np.arctan2(y[j] - y[i], x[j] - x[i]))  # the bond seen from j is rotated by pi: same 6-fold phase
    n = len(x)
    s = np.bincount(i, z.real, n) + np.bincount(j, z.real, n) + 1j * (np.bincount(i, z.imag, n) + np.bincount(j, z.imag, n))
    k = np.bincount(i, minlength=n) + np.bincount(j, minlength=n)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.abs(s) / np.where(k >= MIN_NEIGHBOURS, k, np.nan)


def order_and_creep(run_dir: Path, every: int, cutoff: float, r_min: float, r_max: float) -> tuple[pd.DataFrame, str]:
    """Per 2 d bin of mean r: the ordered fraction, v_theta/V0, q of ordered and other grains, their rank correlation."""
    tracks, cfg = read_run_tracks(run_dir)
    v0 = float(cfg["wheel_speed_d_per_s"])
    R = tracks.wheel_radius + tracks.r  # frames x grains, d from the wheel's centre
    x, y = R * np.cos(tracks.theta), R * np.sin(tracks.theta)  # mirrored for a clockwise wheel: |psi6| is the same
    frames = np.arange(0, tracks.n_frames, every)
    with warnings.catch_warnings():  # a grain never with enough neighbours (next to a wall) stays NaN
        warnings.simplefilter("ignore", RuntimeWarning)
        psi = np.nanmean(np.stack([psi6_modulus(x[f], y[f], cutoff) for f in frames]), axis=0)
    span = (tracks.n_frames - 1) * tracks.frame_dt
    v = (tracks.theta[-1] - tracks.theta[0]) * np.nanmean(R, 0) / span  # theta: unwrapped, along the wheel's motion
    r = np.nanmean(tracks.r, 0)
    slices = np.floor(r / SLICE).astype(int)
    ok = np.isfinite(v) & (slices >= 0)
    ref = np.bincount(slices[ok], v[ok]) / np.maximum(np.bincount(slices[ok]), 1)  # mean v per slice of mean r
    with np.errstate(invalid="ignore", divide="ignore"):
        q = v / ref[np.clip(slices, 0, len(ref) - 1)]
    rows = []
    for lo in np.arange(r_min, r_max, 2.0):
        sel = (r >= lo) & (r < lo + 2.0) & np.isfinite(psi) & np.isfinite(q)
        if sel.sum() < 10:
            continue
        p, u = psi[sel], q[sel]
        o = p > ORDERED
        row = dict(r_lo=lo, grains=int(sel.sum()), ordered_fraction=float(o.mean()), mean_psi6=float(p.mean()),
                   v_over_V0=float(v[sel].mean() / v0))
        for name, m in (("ordered", o), ("other", ~o)):
            row[f"q_{name}"] = float(u[m].mean()) if m.sum() else np.nan
            row[f"q_{name}_se"] = float(u[m].std(ddof=1) / np.sqrt(m.sum())) if m.sum() > 1 else np.nan
        row["spearman_psi6_q"] = float(spearmanr(p, u).statistic)
        rows.append(row)
    head = (f"### {run_dir.name}: {tracks.n_grains} grains, {len(frames)} frames of {tracks.n_frames} for psi6 "
            f"(every {every}), v over {span:.0f} s")
    return pd.DataFrame(rows), head


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    ap = runs_parser(__doc__)
    ap.add_argument("--every", type=int, default=25, help="frames between psi6 samples (default 25)")
    ap.add_argument("--cutoff", type=float, default=1.3, help="neighbour distance, d (default 1.3: the first shell)")
    ap.add_argument("--r-min", type=float, default=3.0, help="smallest bin edge, d (default 3)")
    ap.add_argument("--r-max", type=float, default=21.0, help="largest bin edge, d (default 21)")
    args = ap.parse_args(argv)
    if args.every < 1 or args.cutoff <= 0 or args.r_max <= args.r_min:
        raise SystemExit("--every must be >= 1, --cutoff > 0 d and --r-max > --r-min")
    blocks = []
    for d in args.runs:
        tab, head = order_and_creep(d, args.every, args.cutoff, args.r_min, args.r_max)
        blocks.append(head + "\n\n" + tab.to_markdown(index=False, floatfmt=".3g") + "\n")
    publish_runs("Far-field order against creep", "far_field_order.py", argv, blocks, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
