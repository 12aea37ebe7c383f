"""Tables across runs: D/γ̇ per run and pooled (paper Fig. 9), and the rate-independence check.

Each run directory holds run.yaml, scene.json and analysis/diffusivity.csv (from `couette analyze`).
D in d²/s, γ̇ in 1/s, k = D/γ̇ in d². The check that justifies mapping the simulated clock onto the
paper's: if the flow is quasi-static, k does not depend on the simulated wheel speed, so runs that
differ only in speed give slopes that agree within their standard errors.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from inputs.rundir import RunDir

from .bootstrap import samples_from_table, stack_samples
from .paper import K_ALL
from .shear_scaling import fit_shear_scaling

PAPER_K = K_ALL  # paper Fig. 9: D = k γ̇ over all runs (d²)


def _run_info(run_dir: Path) -> dict:
    scene = RunDir(run_dir).scene()
    cfg = scene["config"]
    return {"run": str(run_dir), "wheel_speed_sim": cfg["drive"]["wheel_speed"],
            "paper_frequency_mhz": cfg["drive"]["paper_frequency_mhz"], "seed": cfg["protocol"]["seed"],
            "frame_dt_s": scene["derived"]["frame_dt_s"]}


def collect(run_dirs: list[str | Path]) -> pd.DataFrame:
    """All runs' diffusivity rows, tagged with the run's wheel speed, paper frequency, seed and frame interval.

    Parameters
    ----------
    run_dirs : list of str or Path
        Run directories, each holding scene.json and analysis/diffusivity.csv (from `couette analyze`).

    Returns
    -------
    pandas.DataFrame
        The rows of every run's diffusivity.csv (D in d^2/s, shear_rate in 1/s, r_lo/r_hi in d) plus the columns
        run, wheel_speed_sim (sim units), paper_frequency_mhz (mHz), seed and frame_dt_s (s).

    Raises
    ------
    FileNotFoundError
        When a run has no analysis/diffusivity.csv (or no scene.json).
    """
    frames = []
    for d in map(Path, run_dirs):
        table = d / "analysis" / "diffusivity.csv"
        if not table.is_file():
            raise FileNotFoundError(f"{table} does not exist; run `couette analyze --config {d}/run.yaml --out {d}/analysis`")
        df = pd.read_csv(table)
        for k, v in _run_info(d).items():
            df[k] = v
        frames.append(df)
    return pd.concat(frames, ignore_index=True)


def collect_samples(rows: pd.DataFrame) -> dict:
    """Each run's joint bootstrap resamples (analysis/diffusivity_boot.csv), aligned with its rows in `rows`.

    Parameters
    ----------
    rows : pandas.DataFrame
        The table of `collect` (its run column names the run directories).

    Returns
    -------
    dict
        run -> (n_boot, the run's rows, 3) D_rr, D_tt, D_rt in d^2/s, or None for a run analysed before the
        resamples were written.
    """
    out = {}
    for run, group in rows.groupby("run", sort=False):
        table = Path(run) / "analysis" / "diffusivity_boot.csv"
        out[run] = samples_from_table(pd.read_csv(table), group) if table.is_file() else None
    return out


def shear_scaling(rows: pd.DataFrame, r_min: float = 2.0, samples: dict | None = None) -> pd.DataFrame:
    """k = D/shear rate (d^2) through the origin per run and pooled over all runs, per component, beside the paper's.

    A run's k_err comes from its joint bootstrap resamples when `samples` has them, the pooled k_err from every
    run's resamples stacked (bootstrap.stack_samples: the runs are independent); otherwise from the residuals
    (shear_scaling.fit_shear_scaling).

    Parameters
    ----------
    rows : pandas.DataFrame
        Diffusivity rows of several runs, as returned by `collect`.
    r_min : float
        Use only bins with r_lo >= r_min (d).
    samples : dict or None
        run -> its resamples (collect_samples), or None.

    Returns
    -------
    pandas.DataFrame
        One row per (run, component) and one per component for run "all" (pooled): component, k (d^2), k_err (d^2,
        standard error), ratio_mean, ratio_median (d^2), n_bins, the run's wheel_speed_sim (sim units),
        paper_frequency_mhz (mHz), seed, frame_dt_s (s), run, and paper_k (d^2, paper Fig. 9).
    """
    out, parts, groups = [], [], []
    samples = samples or {}
    for run, group in rows.groupby("run", sort=False):
        parts.append(samples.get(run))
        groups.append(group)
        if parts[-1] is not None and np.shape(parts[-1])[1] != len(group):
            raise ValueError(f"shear_scaling: {run}'s resamples hold {np.shape(parts[-1])[1]} bins, its rows "
                             f"{len(group)}: pass the samples collect_samples made from these rows")
        fit = fit_shear_scaling(group, r_min=r_min, samples=parts[-1])
        for k, v in group.iloc[0][["wheel_speed_sim", "paper_frequency_mhz", "seed", "frame_dt_s"]].items():
            fit[k] = v
        fit["run"] = run
        out.append(fit)
    pooled = fit_shear_scaling(pd.concat(groups, ignore_index=True), r_min=r_min, samples=stack_samples(parts))
    pooled["run"] = "all"
    out.append(pooled)
    table = pd.concat(out, ignore_index=True)
    table["paper_k"] = table["component"].map(PAPER_K)
    return table


def rate_independence(scaling: pd.DataFrame, n_sigma: float = 2.0) -> pd.DataFrame:
    """Per component, whether the per-run slopes k agree: every run's k within n_sigma of the error-weighted mean.

    The pull of a run is |k - k_mean| / k_err; the runs are consistent if the largest pull is <= n_sigma.

    Parameters
    ----------
    scaling : pandas.DataFrame
        The table of `shear_scaling` (rows with run "all" are ignored).
    n_sigma : float
        Largest allowed pull, in standard errors.

    Returns
    -------
    pandas.DataFrame
        One row per component: component, n_runs, k_mean (d^2), chi2 (sum of squared pulls), max_pull,
        consistent (bool, or None with fewer than two usable runs), speeds (the runs' wheel_speed_sim, comma
        separated), reason (why it is undecided, else "").
    """
    rows = []
    per_run = scaling[scaling.run != "all"]
    for comp, g in per_run.groupby("component"):
        k, e = g["k"].to_numpy(float), g["k_err"].to_numpy(float)
        ok = np.isfinite(k) & np.isfinite(e) & (e > 0)
        if ok.sum() < 2:
            rows.append(dict(component=comp, n_runs=int(ok.sum()), k_mean=np.nan, chi2=np.nan, max_pull=np.nan,
                             consistent=None, reason="fewer than two runs with a finite slope and error"))
            continue
        w = 1 / e[ok] ** 2
        mean = np.sum(w * k[ok]) / w.sum()
        pull = np.abs(k[ok] - mean) / e[ok]
        rows.append(dict(component=comp, n_runs=int(ok.sum()), k_mean=mean, chi2=float(np.sum(pull ** 2)),
                         max_pull=float(pull.max()), consistent=bool(pull.max() <= n_sigma),
                         speeds=",".join(str(s) for s in g["wheel_speed_sim"][ok]), reason=""))
    return pd.DataFrame(rows)


def run_aggregate(args) -> int:
    """`couette aggregate`: write diffusivity_all.csv, shear_scaling.csv and rate_independence.csv into args.out.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed arguments: runs (run directories), r_min (d), out (output directory).

    Returns
    -------
    int
        0 when the three tables are written.
    """
    rows = collect(args.runs)
    seeds = rows.groupby("run", sort=False)["seed"].first()
    if seeds.duplicated().any():
        print(f"couette aggregate: runs share a packing (protocol.seed {sorted(set(seeds[seeds.duplicated()]))}): the "
              "pooled error treats them as independent and understates it")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows.to_csv(out / "diffusivity_all.csv", index=False)
    scaling = shear_scaling(rows, r_min=args.r_min, samples=collect_samples(rows))
    scaling.to_csv(out / "shear_scaling.csv", index=False)
    check = rate_independence(scaling)
    check.to_csv(out / "rate_independence.csv", index=False)
    pooled = scaling[scaling.run == "all"].set_index("component")
    print(f"couette aggregate: {len(args.runs)} runs; D/γ̇ pooled (r >= {args.r_min} d): "
          + ", ".join(f"{c} {pooled.loc[c, 'k']:.3g} ± {pooled.loc[c, 'k_err']:.2g} d² (paper {PAPER_K[c]})"
                      for c in ("rr", "tt") if c in pooled.index) + f"; tables in {out}")
    return 0


def add_parser(sub) -> None:
    """Add the `aggregate` sub-command to the `couette` parser.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The `couette` command's subparsers.
    """
    p = sub.add_parser("aggregate", help="D/γ̇ across runs (paper Fig. 9) and the rate-independence check")
    p.add_argument("runs", nargs="+", help="run directories holding analysis/diffusivity.csv")
    p.add_argument("--r-min", type=float, default=2.0, help="use bins with r >= this (d); the paper uses r > 2")
    p.add_argument("--out", required=True, help="output directory")
    p.set_defaults(func=run_aggregate)
