"""Local decay rates of v_theta(r) in radial windows, against the paper's fits: where the simulated profile
departs from the experiment's.

    python benchmarks/local_decay.py RUN_DIR [RUN_DIR ...] [--results FILE.md]

Why: the paper fits 0 <= r < 7.5 d with an exponential (decay rate 0.521 /d, constant) and a gaussian
(0.284 r + 0.0534 r^2: local rate 0.284 + 0.107 r /d, rising outward), and reports a tail v ~ exp(-1.25 r) from
slower frame rates (Fig. 3B). A tail steeper than the core means the lab's profile steepens outward; the gaussian's
local rate reaches 1.25 /d at r = 9.0 d. The report's single tail fit (r >= 3 d, every resolvable bin out to the
ring) cannot say where a run's profile departs from that. Here each window's rate is a least-squares line through
ln v of the run's bins inside it that are above Eq. 9's lower limit (analysis/profile.csv, bins with r_lo >= 0),
then the mean and its standard error over the runs given. Eq. 9's upper limit (0.1 d per frame) is a camera's
tracking limit that simulated positions do not have, so the bins next to the wheel count here; the report's fits
follow the paper and leave them out.

Prints a Markdown table and writes it to --results when given. A benchmark, not a test; reads finished runs only.
"""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import numpy as np
import pandas as pd
from _harness import publish

WINDOWS = ((0.0, 3.0), (3.0, 6.0), (6.0, 9.0), (9.0, 12.0), (12.0, 16.0), (16.0, 20.0))  # d
PAPER_EXP = 0.521  # 1/d, Fig. 2's exponential over r < 7.5 d
PAPER_GAUSS = (0.284, 0.0534)  # Fig. 2's gaussian: v ~ exp(-b r - c r^2)
PAPER_TAIL = 1.25  # 1/d, Fig. 3B


def window_rates(profile: pd.DataFrame, windows=WINDOWS) -> list[float]:
    """Decay rate (1/d) of v_theta in each window [lo, hi) of r_mid: minus the slope of ln v over the window's bins
    with r_lo >= 0 and v above Eq. 9's lower limit (v_min_resolvable); NaN with fewer than 3 such bins.

    Parameters
    ----------
    profile : pandas.DataFrame
        A run's analysis/profile.csv (r_lo, r_mid, v_theta, v_min_resolvable).
    windows : sequence of (float, float)
        Radial windows, d.

    Returns
    -------
    list of float
        One rate per window, 1/d.
    """
    r, v = profile["r_mid"].to_numpy(), profile["v_theta"].to_numpy()
    ok = (profile["r_lo"].to_numpy() >= 0) & np.isfinite(v) & (v > profile["v_min_resolvable"].to_numpy())
    rates = []
    for lo, hi in windows:
        m = ok & (r >= lo) & (r < hi)
        rates.append(float(-np.polyfit(r[m], np.log(v[m]), 1)[0]) if m.sum() >= 3 else np.nan)
    return rates


def table(runs: list[Path]) -> str:
    """The Markdown table: per window, each run's rate, their mean ± standard error, the paper's gaussian's local
    rate at the window's middle and the ratio of the mean to it."""
    rates = np.array([window_rates(pd.read_csv(d / "analysis" / "profile.csv")) for d in runs])
    b, c = PAPER_GAUSS
    cols = ["window (d)", *[d.name for d in runs], "mean ± s.e.", "paper gaussian's local rate", "mean / gaussian's"]
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for k, (lo, hi) in enumerate(WINDOWS):
        x = rates[:, k][np.isfinite(rates[:, k])]
        mean = x.mean() if x.size else np.nan
        err = x.std(ddof=1) / np.sqrt(x.size) if x.size > 1 else np.nan
        g = b + 2 * c * (lo + hi) / 2
        lines.append(f"| {lo:g}–{hi:g} | " + " | ".join(f"{y:.2f}" for y in rates[:, k])
                     + f" | {mean:.2f} ± {err:.2f} | {g:.2f} | {mean / g:.2f} |")
    return "\n".join(lines) + (f"\n\nThe paper: exponential {PAPER_EXP} /d over r < 7.5 d, tail {PAPER_TAIL} /d "
                               f"(Fig. 3B); the gaussian's local rate is {b} + {2 * c:.4f} r /d.")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("runs", type=Path, nargs="+", help="finished run directories (analysis/profile.csv)")
    p.add_argument("--results", type=Path, default=None)
    args = p.parse_args(argv)
    cmd = "python benchmarks/local_decay.py " + " ".join(sys.argv[1:] if argv is None else argv)
    publish("Local decay rates of v_theta(r) against the paper's fits", cmd, table(args.runs), os.getloadavg()[0],
            args.results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
