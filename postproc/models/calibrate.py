"""D(r) from model MSD tables, and the fit of the walk's c1, c2 to a measured D(r) (paper: c1 = 0.48, c2 = 0.66).

Units: r in d, t in s, D in d^2/s, c1 and c2 in d s^(1/2), shear rates in 1/s.
"""
from __future__ import annotations

import numpy as np
import pandas as pd
from scipy.optimize import least_squares

from ..diffusion import DIFF_COLUMNS, diffusivity_from_msd
from .fields import DEFAULT_TAU, PAPER_V0, paper_walk_fields
from .moment_solver import solve_moments


def _mc_slope_ci(msd: pd.DataFrame, fit_window=(5.0, 30.0), flow_removal: str = "current") -> pd.DataFrame:
    """Per bin, D_c_lo, D_c_hi (d^2/s) of a model's MSDs: slope/2 of a straight-line fit (with intercept) over
    fit_window (s) +- 1.96 standard errors propagated from the MC errors msd_c_se (lags treated as independent, so
    indicative); equal to slope/2 without MC errors (the moment solver). Columns r_lo, r_hi, n, D_c, D_c_lo, D_c_hi.
    """
    lo, hi = fit_window
    d = msd[(msd["flow_removal"] == flow_removal) & (msd["t"] >= lo) & (msd["t"] <= hi)]
    if d.empty:
        raise ValueError(f"no msd rows with flow_removal={flow_removal!r} in fit_window {fit_window} s")
    rows = []
    for (r_lo, r_hi), g in d.groupby(["r_lo", "r_hi"], sort=True):
        t = g["t"].to_numpy()
        row = {"r_lo": r_lo, "r_hi": r_hi, "n": int(g["n"].iloc[0])}
        A = np.column_stack([t, np.ones_like(t)])
        for c in ("rr", "tt", "rt"):
            y = g[f"msd_{c}"].to_numpy()
            coef, *_ = np.linalg.lstsq(A, y, rcond=None)
            D = 0.5 * coef[0]
            se_col = f"msd_{c}_se"
            if se_col in g and np.all(np.isfinite(g[se_col])) and len(t) > 2:
                # error propagation for the unweighted slope: var = sum(a_i^2 se_i^2)
                tc = t - t.mean()
                a = tc / (tc @ tc)
                err = 0.5 * np.sqrt(np.sum((a * g[se_col].to_numpy()) ** 2))
            else:
                err = 0.0
            row[f"D_{c}"] = D
            row[f"D_{c}_lo"], row[f"D_{c}_hi"] = D - 1.96 * err, D + 1.96 * err
        rows.append(row)
    return pd.DataFrame(rows)


def model_diffusivity(msd: pd.DataFrame, fields, fit_window=(5.0, 30.0), flow_removal: str = "current") -> pd.DataFrame:
    """diffusivity.csv table of a model run, with the estimator applied to data.

    D comes from postproc.diffusion.diffusivity_from_msd with min_grains=0 (the solver's rows have n = 0: no
    sampling); its CIs, NaN without per-grain data, come from the walk's MC errors (solver: CI = D).

    Parameters
    ----------
    msd : pandas.DataFrame
        A model's MSD table (random_walk or solve_moments): flow_removal, r_lo, r_hi (d), n, t (s), msd_rr, msd_tt,
        msd_rt (d^2), optionally msd_*_se (d^2).
    fields : Fields
        The model's fields; shear_rate is evaluated at each bin's mid-point.
    fit_window : sequence of two floats
        (T0, T1) lag window of the fit, in s.
    flow_removal : str
        Which of the table's flow removals to use ("current" or "initial").

    Returns
    -------
    pandas.DataFrame
        DIFF_COLUMNS first (r_lo, r_hi in d, n, shear_rate in 1/s, D_* and their CIs in d^2/s), then the rest of
        diffusivity_from_msd's columns.

    Raises
    ------
    ValueError
        When the table has no rows for flow_removal in the fit window.
    """
    sub = msd[msd["flow_removal"] == flow_removal]
    own = _mc_slope_ci(msd, fit_window, flow_removal)
    df = diffusivity_from_msd(sub, fit_window=tuple(fit_window), min_grains=0).reset_index(drop=True)
    for c in ("rr", "tt", "rt"):
        for end in ("lo", "hi"):
            col = f"D_{c}_{end}"
            if col not in df or df[col].isna().all():
                df[col] = own[col].to_numpy()
    mid = 0.5 * (df["r_lo"].to_numpy() + df["r_hi"].to_numpy())
    df["shear_rate"] = np.asarray(fields.shear_rate(mid), float)
    cols = [c for c in DIFF_COLUMNS if c in df] + [c for c in df if c not in DIFF_COLUMNS]
    return df[cols]


def fit_step_constants(data: pd.DataFrame, *, profile: str = "exponential", V0: float = PAPER_V0,
                       tau: float = DEFAULT_TAU, profile_csv=None, r_min: float = 2.0, fit_window=(5.0, 30.0),
                       h: float = 0.05, substeps: int = 2, r_max: float = 40.0, guess=None):
    """Fit the walk's (c1, c2) so that the model's D_rr(r), D_tt(r) match measured diffusivities.

    Bins with r_lo >= r_min are used (the paper's walk disagrees with the data for r < 2 d). The forward model is
    the moment solver (deterministic, so the objective is smooth; equal to the walk's D within MC error), D from
    the MSD slopes over fit_window with the mean flow removed at the current r ("current"), as the data. Residuals
    are relative, (D_model - D_data)/D_data, minimised with scipy.optimize.least_squares.

    Parameters
    ----------
    data : pandas.DataFrame
        diffusivity.csv rows: r_lo, r_hi (d, equal widths), D_rr, D_tt (d^2/s).
    profile : str
        Velocity profile of the walk: "exponential", "gaussian" or "table" (see paper_walk_fields).
    V0 : float
        Wheel surface speed, in d/s.
    tau : float
        The walk's step time, in s.
    profile_csv : str or Path, optional
        profile.csv for profile="table".
    r_min : float
        Smallest r_lo used, in d.
    fit_window : sequence of two floats
        (T0, T1) MSD-slope fit window, in s.
    h : float
        The moment solver's grid spacing, in d.
    substeps : int
        The moment solver's substeps per output interval.
    r_max : float
        The moment solver's outer boundary, in d (at least the data's largest r_hi + 10 d).
    guess : sequence of two floats, optional
        Starting (c1, c2) in d s^1/2 (default from D = c^2 shear_rate / (2 tau) locally).

    Returns
    -------
    dict
        c1, c2 (d s^1/2), ratio = (c2/c1)^2 (dimensionless), cost (least-squares cost of the relative residuals),
        diffusivity (the model's table at the optimum, D in d^2/s).

    Raises
    ------
    ValueError
        When no bin qualifies or the bins' widths differ.
    """
    d = data[(data["r_lo"] >= r_min) & np.isfinite(data["D_rr"]) & np.isfinite(data["D_tt"])
             & (data["D_rr"] > 0) & (data["D_tt"] > 0)].sort_values("r_lo")
    if len(d) < 1:
        raise ValueError(f"data needs >= 1 bin with r_lo >= r_min={r_min} d and positive D_rr, D_tt")
    widths = (d["r_hi"] - d["r_lo"]).to_numpy()
    if not np.allclose(widths, widths[0]):
        raise ValueError("data bins must have equal widths")
    lo, hi, bw = float(d["r_lo"].min()), float(d["r_hi"].max()), float(widths[0])
    t_max = float(np.ceil(fit_window[1]))
    f0 = paper_walk_fields(profile, V0=V0, tau=tau, profile_csv=profile_csv)
    mid = 0.5 * (d["r_lo"] + d["r_hi"]).to_numpy()
    g = np.asarray(f0.shear_rate(mid), float)
    if guess is None:  # D = c^2 gamma_dot/(2 tau) locally
        guess = (np.sqrt(2 * tau * np.median(d["D_rr"] / g)), np.sqrt(2 * tau * np.median(d["D_tt"] / g)))
    key = d[["r_lo"]].round(9).reset_index(drop=True)

    def model(c):
        f = paper_walk_fields(profile, V0=V0, c1=abs(c[0]), c2=abs(c[1]), tau=tau, profile_csv=profile_csv)
        msd = solve_moments(f, r0_range=(lo, hi), bin_width=bw, t_max=t_max, dt_out=1.0, h=h,
                            substeps=substeps, r_max=max(r_max, hi + 10))
        md = model_diffusivity(msd, f, fit_window)
        md["r_lo"] = md["r_lo"].round(9)
        return key.merge(md, on="r_lo", how="left")

    def resid(c):
        md = model(c)
        return np.concatenate([md["D_rr"].to_numpy() / d["D_rr"].to_numpy() - 1,
                               md["D_tt"].to_numpy() / d["D_tt"].to_numpy() - 1])

    sol = least_squares(resid, np.asarray(guess, float), x_scale="jac", xtol=1e-6)
    c1, c2 = map(abs, sol.x)
    return {"c1": c1, "c2": c2, "ratio": (c2 / c1) ** 2, "cost": float(sol.cost),
            "diffusivity": model(sol.x)}
