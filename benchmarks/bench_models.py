"""Speed against error: the paper's random walk (vs walkers) and the moment solver (vs grid).

Problem: the paper's walk fields (exponential v, V0 = 0.28 d/s, c1 = 0.48, c2 = 0.66, tau = 1 s),
walkers starting uniformly in 0-6 d (bins of 1 d), lags 5, 10, ..., 60 s. Error: RMS relative
error of msd_rr, msd_tt ("current" and "initial" flow removal) against a fine solver reference
(h = 0.0125 d, dt = 1/16 s; itself converged to ~1e-5). The walk's error is its Monte-Carlo error
plus its time-step bias (dt = tau/substeps). CPU seconds from time.process_time (best of `repeat`
for the fast solver runs). Prints a table; never asserts on time.

Run: /work/venv/bin/python benchmarks/bench_models.py [--quick]
"""
from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from postproc.models.fields import paper_walk_fields
from postproc.models.moment_solver import solve_moments
from postproc.models.random_walk import random_walk

R0, BW, TMAX, RMAX = (0.0, 6.0), 1.0, 60, 20.0  # r_max: outer wall, far beyond the 60 s spread
LAGS = np.arange(5, TMAX + 1, 5)
QUANT = [("current", "msd_rr"), ("current", "msd_tt"), ("initial", "msd_tt")]


def _vector(df):
    d = df[df.lag.isin(LAGS)].sort_values(["flow_removal", "r_lo", "lag"])
    return np.concatenate([d[d.flow_removal == m][c].to_numpy() for m, c in QUANT])


def _err(df, ref):
    x = _vector(df)
    return float(np.sqrt(np.mean((x / ref - 1) ** 2)))


def _solver(f, h, sub, repeat=3):
    best, df = np.inf, None
    for _ in range(repeat):
        df, cpu = solve_moments(f, r0_range=R0, bin_width=BW, t_max=TMAX, h=h, substeps=sub, r_max=RMAX,
                                return_timing=True)
        best = min(best, cpu)
    return df, best


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="skip the 1e6-walker run")
    args = ap.parse_args(argv)
    f = paper_walk_fields()
    ref_df, ref_cpu = _solver(f, 0.0125, 16, repeat=1)
    ref = _vector(ref_df)
    rows = []
    walkers = [1_000, 10_000, 100_000] + ([] if args.quick else [1_000_000])
    for sub in (8,):
        for n in walkers:
            df, cpu = random_walk(f, n_walkers=n, n_steps=TMAX, substeps=sub, r0_range=R0, bin_width=BW,
                                  lags=LAGS, seed=1, return_timing=True)
            rows.append(("walk", f"{n:.0e} walkers, dt=tau/{sub}", cpu, _err(df, ref)))
    df, cpu = random_walk(f, n_walkers=100_000, n_steps=TMAX, substeps=1, r0_range=R0, bin_width=BW,
                          lags=LAGS, seed=1, return_timing=True)
    rows.append(("walk", "1e+05 walkers, dt=tau (paper)", cpu, _err(df, ref)))
    for h, sub in ((0.5, 1), (0.25, 1), (0.25, 2), (0.125, 2), (0.125, 4), (0.0625, 4), (0.03125, 8)):
        df, cpu = _solver(f, h, sub)
        rows.append(("moments", f"h={h} d, dt=1/{sub} s ({int(RMAX / h)} cells)", cpu, _err(df, ref)))
    print(f"reference: moments h=0.0125 d, dt=1/16 s, {ref_cpu:.2f} CPU s; error = RMS relative error of "
          f"msd_rr, msd_tt (current, initial), bins 0-6 d, lags 5-60 s")
    print(f"{'method':8s} | {'walkers or grid':38s} | {'CPU s':>8s} | {'error':>9s}")
    print("-" * 74)
    for m, g, c, e in rows:
        print(f"{m:8s} | {g:38s} | {c:8.3f} | {e:9.2e}")
    walk_1e5 = next(r for r in rows if r[1].startswith("1e+05 walkers, dt=tau/8"))
    cheaper = [r for r in rows if r[0] == "moments" and r[3] <= walk_1e5[3]]
    if cheaper:
        best = min(cheaper, key=lambda r: r[2])
        print(f"\nsolver reaches the 1e5-walker walk's error ({walk_1e5[3]:.1e}) with {best[1]} in "
              f"{best[2]:.4f} CPU s: {walk_1e5[2] / max(best[2], 1e-9):.0f}x less time")
    return 0


if __name__ == "__main__":
    sys.exit(main())
