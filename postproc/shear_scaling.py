"""D against the local shear rate (paper §III.B, Figs. 8, 9): the slope k of D = k * shear rate through 0.

Its error comes from the bootstrap's joint resamples of the bins when the analysis has them
(postproc.diffusion.bootstrap_tensors, postproc.bootstrap.samples_from_table), else from the fit's residuals.

Units: r in d, D in d^2/s, shear rate in 1/s, k in d^2.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from .bootstrap import enough_resamples
from .diffusion import COMPONENTS


def resampled_slopes(diff: pd.DataFrame, samples: np.ndarray, r_min: float = 2.0,
                     shear_col: str = "shear_rate") -> np.ndarray:
    """The slopes k of D = k * shear_rate (fit_shear_scaling's bins and formula) in each joint bootstrap resample.

    Parameters
    ----------
    diff : pandas.DataFrame
        The diffusivity table the samples belong to: r_lo (d), D_rr, D_tt, D_rt (d^2/s), the shear-rate column (1/s).
    samples : numpy.ndarray
        (n_boot, len(diff), 3) D_rr, D_tt, D_rt in d^2/s (bootstrap_tensors, bootstrap.samples_from_table).
    r_min, shear_col : float, str
        As for fit_shear_scaling.

    Returns
    -------
    numpy.ndarray
        (n_boot, 3) k (d^2) per component (rr, tt, rt); NaN in a resample where a bin of the fit is undefined.
    """
    g = diff[shear_col].to_numpy(np.float64)
    out = np.full((np.shape(samples)[0], len(COMPONENTS)), np.nan)
    for i, c in enumerate(COMPONENTS):
        ok = (diff["r_lo"].to_numpy() >= r_min - 1e-9) & np.isfinite(diff[f"D_{c}"].to_numpy(np.float64))
        ok &= np.isfinite(g) & (g > 0)
        if ok.any():
            out[:, i] = (np.asarray(samples)[:, ok, i] * g[ok]).sum(1) / (g[ok] ** 2).sum()
    return out


def fit_shear_scaling(diff: pd.DataFrame, r_min: float = 2.0, shear_col: str = "shear_rate",
                      samples: np.ndarray | None = None) -> pd.DataFrame:
    """D = k * shear_rate through the origin, per component (paper: D_tt = 0.223, D_rr = 0.108 d^2 * shear rate).

    Uses bins with r_lo >= r_min, finite D and shear_rate > 0; k is the least-squares slope sum(D g)/sum(g^2).
    Its standard error is the SD of k over the joint bootstrap resamples when they are given and enough have every
    bin defined (bootstrap.enough_resamples; they keep the bins' correlations), else the residuals' (independent,
    equal-variance bins).

    Parameters
    ----------
    diff : pandas.DataFrame
        A diffusivity table: r_lo (d), D_rr, D_tt, D_rt (d^2/s) and the shear-rate column (1/s).
    r_min : float
        Smallest r_lo used, in d.
    shear_col : str
        Name of the shear-rate column.
    samples : numpy.ndarray or None
        (n_boot, len(diff), 3) joint bootstrap tensors of the same table (d^2/s), for k_err.

    Returns
    -------
    pandas.DataFrame
        One row per component (rr, tt, rt): component, k (d^2), k_err (d^2, standard error), k_err_from
        ("resamples", "residuals", or "" without an error), ratio_mean, ratio_median (mean / median of
        D/shear_rate, d^2), n_bins.
    """
    rows = []
    g_all = diff[shear_col].to_numpy(np.float64)
    boot_k = resampled_slopes(diff, samples, r_min, shear_col) if samples is not None else np.empty((0, 3))
    for i, c in enumerate(COMPONENTS):
        D = diff[f"D_{c}"].to_numpy(np.float64)
        ok = (diff["r_lo"].to_numpy() >= r_min - 1e-9) & np.isfinite(D) & np.isfinite(g_all) & (g_all > 0)
        g, y = g_all[ok], D[ok]
        row = dict(component=c, k=np.nan, k_err=np.nan, k_err_from="", ratio_mean=np.nan, ratio_median=np.nan,
                   n_bins=int(ok.sum()))
        if ok.sum() >= 1:
            k = (g * y).sum() / (g * g).sum()
            row.update(k=k, ratio_mean=np.mean(y / g), ratio_median=np.median(y / g))
            defined = np.isfinite(boot_k[:, i])
            if defined.size and enough_resamples(defined):
                row.update(k_err=float(np.std(boot_k[defined, i], ddof=1)), k_err_from="resamples")
            elif ok.sum() >= 2:
                row.update(k_err=np.sqrt(((y - k * g) ** 2).sum() / (ok.sum() - 1) / (g * g).sum()), k_err_from="residuals")
        rows.append(row)
    return pd.DataFrame(rows)
