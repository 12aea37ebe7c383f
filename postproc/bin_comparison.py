"""Runs compared per r bin: z between two runs, the mean of a seed ensemble, paired relative differences.

Input: tables of postproc.run_bins.load (or run directories, which are loaded). Units: r in mean grain diameters
d from the wheel surface (bins keyed by r_lo); v in d/s and D_rr, D_tt in d^2/s on the paper's clock; every error
is 1 sigma. Two statistically independent runs (each engine packs its own grains from the same seed) give per bin

    z = (b - a) / sqrt(sigma_a^2 + sigma_b^2)        (dimensionless; a = LAMMPS, b = LIGGGHTS)

and runs that agree have |z| <= 1 in ~68% and |z| <= 2 in ~95% of the bins, mean z^2 ~ 1. Relative differences
(paired_relative) are fractions.
"""
from __future__ import annotations

import warnings

import numpy as np
import pandas as pd

from .run_bins import QUANTITIES, load
from .run_scenes import ENGINES


def compare(a, b, names=ENGINES) -> pd.DataFrame:
    """Per common r bin: both runs' values and 1-sigma errors, sigma = sqrt(err_a^2 + err_b^2) and z = (b - a)/sigma.

    Parameters
    ----------
    a, b : pandas.DataFrame or str or Path
        Tables from load(), or run directories.
    names : sequence of two str
        Column suffixes of a and b.

    Returns
    -------
    pandas.DataFrame
        Columns r_lo, r_hi (d), then per quantity q in v, Drr, Dtt: q_<name_a>, q_err_<name_a>, q_<name_b>,
        q_err_<name_b>, q_sigma (d/s or d^2/s), q_z (dimensionless; NaN where a value or an error is missing, or
        sigma = 0).

    Raises
    ------
    ValueError
        When the runs share no bin or their bin widths differ.
    """
    a = a if isinstance(a, pd.DataFrame) else load(a)
    b = b if isinstance(b, pd.DataFrame) else load(b)
    na, nb = names
    idx = a.index.intersection(b.index).sort_values()
    if not len(idx):
        raise ValueError("cross-engine: the two runs share no r bin (different geometry or bin width?)")
    if not np.allclose(a.loc[idx, "r_hi"], b.loc[idx, "r_hi"]):
        raise ValueError("cross-engine: the two runs' r bins differ in width; analyse both with the same --bin-width")
    t = pd.DataFrame({"r_lo": idx.to_numpy(float), "r_hi": a.loc[idx, "r_hi"].to_numpy(float)})
    for q in QUANTITIES:
        va, ea = a.loc[idx, q].to_numpy(float), a.loc[idx, f"{q}_err"].to_numpy(float)
        vb, eb = b.loc[idx, q].to_numpy(float), b.loc[idx, f"{q}_err"].to_numpy(float)
        sigma = np.hypot(ea, eb)
        with np.errstate(divide="ignore", invalid="ignore"):
            z = np.where(sigma > 0, (vb - va) / sigma, np.nan)
        t[f"{q}_{na}"], t[f"{q}_err_{na}"], t[f"{q}_{nb}"], t[f"{q}_err_{nb}"] = va, ea, vb, eb
        t[f"{q}_sigma"], t[f"{q}_z"] = sigma, z
    return t



def ensemble(runs: list) -> pd.DataFrame:
    """Mean of n >= 2 independent runs of one engine (seeds of the same scene) per r bin, with its 1-sigma error.

    Per bin and quantity, over the k runs that have a value: the mean, and the error of the mean sigma =
    sqrt(max(s^2 / k, sum(err_i^2) / k^2)), s the sample standard deviation over runs (ddof 1): the run-to-run scatter
    (which holds every source of variation between runs: packing, shear history, pressure) unless the runs' own
    errors say more. Bins with k < 2 get a NaN error.

    Parameters
    ----------
    runs : list
        Tables from load(), or run directories.

    Returns
    -------
    pandas.DataFrame
        Index r_lo (d); columns r_hi (d), then per quantity q in v, Drr, Dtt: q, q_err, q_scatter (d/s or d^2/s),
        q_runs (k).

    Raises
    ------
    ValueError
        With fewer than two runs.
    """
    tabs = [r if isinstance(r, pd.DataFrame) else load(r) for r in runs]
    if len(tabs) < 2:
        raise ValueError(f"cross-engine ensemble: needs >= 2 runs (seeds) per engine, got {len(tabs)}")
    idx = tabs[0].index
    for t in tabs[1:]:
        idx = idx.union(t.index)
    idx = idx.sort_values()
    r_hi = pd.concat([t["r_hi"] for t in tabs], axis=1).reindex(idx).bfill(axis=1).iloc[:, 0]
    out = pd.DataFrame({"r_hi": r_hi.to_numpy(float)}, index=idx)
    out.index.name = "r_lo"
    for q in QUANTITIES:
        val = np.column_stack([t[q].reindex(idx).to_numpy(float) for t in tabs])
        err = np.column_stack([t[f"{q}_err"].reindex(idx).to_numpy(float) for t in tabs])
        ok = np.isfinite(val)
        k = ok.sum(1)
        with np.errstate(invalid="ignore", divide="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # bins with < 2 runs: NaN, set below
            mean = np.nanmean(val, axis=1)
            s = np.nanstd(val, axis=1, ddof=1)
            own = np.sqrt(np.nansum(np.where(ok, err, np.nan) ** 2, axis=1)) / k
            sig = np.sqrt(np.fmax(s ** 2 / k, own ** 2))
        out[q] = np.where(k >= 1, mean, np.nan)
        out[f"{q}_err"] = np.where(k >= 2, sig, np.nan)
        out[f"{q}_runs"] = k
        out[f"{q}_scatter"] = np.where(k >= 2, s, np.nan)
    return out



def paired_relative(runs: list, refs: list, bins=None) -> pd.DataFrame:
    """A variant against a reference run from the same k starting states: the mean relative difference per r bin.

    rel_s = (x_s - x_ref,s) / x_ref,s per state s; its 1-sigma error is sqrt(max(var_s(rel) / k, sum(e_s^2) / k^2))
    with e_s = hypot(err_s, err_ref,s) / |x_ref,s| (the larger of the scatter between states and the runs' own errors,
    as in ensemble()). Pairing per state removes what the states differ in (each seed's pressure), so a small
    systematic change shows through a large seed-to-seed scatter.

    Parameters
    ----------
    runs, refs : list
        Tables from load() (or run directories), state by state.
    bins : sequence of float, optional
        r_lo values (d) to keep (default: those every table has).

    Returns
    -------
    pandas.DataFrame
        Index r_lo (d); per quantity q in v, Drr, Dtt: q_rel, q_rel_err (fractions), q_z (= rel / err).

    Raises
    ------
    ValueError
        When there are no runs or not one reference per run.
    """
    runs = [r if isinstance(r, pd.DataFrame) else load(r) for r in runs]
    refs = [r if isinstance(r, pd.DataFrame) else load(r) for r in refs]
    if not runs or len(runs) != len(refs):
        raise ValueError(f"paired_relative: need one reference per run, got {len(runs)} runs and {len(refs)} references")
    if bins is None:
        idx = runs[0].index
        for t in runs[1:] + refs:
            idx = idx.intersection(t.index)
        bins = idx.sort_values()
    k = len(runs)
    out = pd.DataFrame(index=pd.Index(list(bins), name="r_lo", dtype=float))
    for q in QUANTITIES:
        x = np.array([t[q].reindex(out.index).to_numpy(float) for t in runs])
        xr = np.array([t[q].reindex(out.index).to_numpy(float) for t in refs])
        e = np.hypot(np.array([t[f"{q}_err"].reindex(out.index).to_numpy(float) for t in runs]),
                     np.array([t[f"{q}_err"].reindex(out.index).to_numpy(float) for t in refs])) / np.abs(xr)
        rel = (x - xr) / xr
        mean = rel.mean(axis=0)
        own = np.sqrt((e ** 2).sum(axis=0)) / k
        scatter = rel.std(axis=0, ddof=1) / np.sqrt(k) if k > 1 else np.zeros_like(mean)
        err = np.fmax(own, scatter)
        out[f"{q}_rel"], out[f"{q}_rel_err"], out[f"{q}_z"] = mean, err, mean / err
    return out



def summary(table: pd.DataFrame) -> dict:
    """Per quantity (v, Drr, Dtt): how many bins agree within 1 and 2 sigma, the largest |z| and mean z^2.

    Parameters
    ----------
    table : pandas.DataFrame
        The table of compare().

    Returns
    -------
    dict
        {q: {bins (with a finite z), within_1sigma, within_2sigma, max_abs_z, mean_z2}}; the last two None when no
        bin has a finite z.
    """
    res = {}
    for q in QUANTITIES:
        z = table[f"{q}_z"].to_numpy(float)
        z = np.abs(z[np.isfinite(z)])
        res[q] = {"bins": int(len(z)), "within_1sigma": int((z <= 1).sum()), "within_2sigma": int((z <= 2).sum()),
                  "max_abs_z": float(z.max()) if len(z) else None, "mean_z2": float(np.mean(z ** 2)) if len(z) else None}
    return res
