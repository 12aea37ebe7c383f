"""Means over a band of r bins with 95% CIs, for the report's numbers table.

Neighbouring bins share grains and collective motion, so their errors are correlated; the analysis's bootstrap
draws its units once for all bins (diffusivity_boot.csv), and a mean's CI is then the percentile interval of the
mean over each joint resample. Without those resamples (an analysis made before they were written, the walk's
tables, Green-Kubo) the per-bin CIs are combined as independent.

Units: r_lo in d; D in d^2/s, D/shear rate in d^2, phi_min in degrees.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from .. import angles as pang
from ..bootstrap import enough_resamples, samples_from_table, stack_samples
from ..shear_scaling import resampled_slopes
from ..tables import Z95, se_from_ci


def _key(r_lo) -> np.ndarray:
    return np.round(np.asarray(r_lo, dtype=np.float64), 9)


def resampled(boot: pd.DataFrame | None, diff: pd.DataFrame, quantity: str) -> pd.DataFrame | None:
    """A per-bin quantity in each joint bootstrap resample: bins (by r_lo) x resamples.

    Parameters
    ----------
    boot : pandas.DataFrame or None
        diffusivity_boot.csv or diffusivity_gk_boot.csv (postproc.bootstrap.samples_table); None gives None.
    diff : pandas.DataFrame
        diffusivity.csv of the same analysis (r_lo in d, D_* in d^2/s, shear_rate in 1/s).
    quantity : str
        "D_rr", "D_tt", "D_rt" (d^2/s); "D_rr/shear", "D_tt/shear" (d^2: over diff's shear rate, taken as exact);
        "phi_min" (deg: the paper's parabola, postproc.angles, unwrapped around diff's own phi_min).

    Returns
    -------
    pandas.DataFrame or None
        Index r_lo rounded to 1e-9 d, one column per resample.
    """
    comp = {"D_rr": 0, "D_tt": 1, "D_rt": 2, "D_rr/shear": 0, "D_tt/shear": 1}
    if quantity != "phi_min" and quantity not in comp:
        raise ValueError(f"resampled: quantity must be one of {sorted(comp) + ['phi_min']}, got {quantity!r}")
    if boot is None or not len(boot):
        return None
    S = samples_from_table(boot, diff)  # (n_boot, bins of diff, 3)
    if quantity == "phi_min":
        phis = pang.PHI_GRID
        q = pang.phi_min_parabola(phis, pang.d_phiphi(S[..., 0], S[..., 1], S[..., 2], phis), 30.0)
        own = pang.phi_min_parabola(phis, pang.d_phiphi(diff["D_rr"], diff["D_tt"], diff["D_rt"], phis), 30.0)
        q = own[None, :] + pang.wrap180(q - own[None, :])
    else:
        q = S[..., comp[quantity]]
        if quantity.endswith("/shear"):
            g = diff["shear_rate"].to_numpy(np.float64)
            with np.errstate(invalid="ignore", divide="ignore"):
                q = q / np.where(g > 0, g, np.nan)[None, :]
    return pd.DataFrame(q.T, index=_key(diff["r_lo"]))


def mean_with_ci(df: pd.DataFrame, col: str, sel, samples: pd.DataFrame | None = None) -> tuple:
    """Mean of df[col] over the selected bins and its 95% CI.

    Parameters
    ----------
    df : pandas.DataFrame
        Per-bin table with r_lo (d), col and its CI columns col_lo, col_hi.
    col : str
        The column averaged.
    sel : array_like of bool
        The bins averaged (rows of df).
    samples : pandas.DataFrame or None
        resampled(...) of the same quantity: the CI is the percentile interval of the mean over the joint
        resamples in which every selected bin is defined (when enough are, bootstrap.enough_resamples); otherwise
        (or None) it is +-Z95 of the per-bin standard errors combined as independent.

    Returns
    -------
    tuple of float
        (mean, ci_lo, ci_hi), in col's units; NaN when no selected bin has a value.
    """
    rows = df.loc[sel]
    x = rows[col].to_numpy(np.float64)
    ok = np.isfinite(x)
    if not ok.any():
        return np.nan, np.nan, np.nan
    m = float(x[ok].mean())
    if samples is not None:
        S = samples.reindex(_key(rows["r_lo"].to_numpy()[ok])).to_numpy(np.float64)  # (bins, resamples)
        full = np.isfinite(S).all(0)
        if enough_resamples(full):
            lo, hi = np.quantile(S[:, full].mean(0), [0.025, 0.975])
            return m, float(lo), float(hi)
    se = np.asarray(se_from_ci(rows[f"{col}_lo"], rows[f"{col}_hi"]), dtype=np.float64)
    s = float(np.sqrt(np.nansum(se[ok] ** 2)) / ok.sum())
    return m, m - Z95 * s, m + Z95 * s


def pooled(runs: list) -> tuple[pd.DataFrame, np.ndarray | None]:
    """The runs' diffusivity tables stacked, with their joint resamples stacked alike (bootstrap.stack_samples).

    Parameters
    ----------
    runs : list of RunData
        The report's runs (their diff and boot tables).

    Returns
    -------
    tuple
        (diffusivity rows of every run, r_lo in d, D in d^2/s; (n_boot, rows, 3) resamples in d^2/s or None when a
        run has none).
    """
    rows = pd.concat([r.diff for r in runs], ignore_index=True)
    parts = [samples_from_table(r.boot, r.diff) if r.boot is not None and len(r.boot) else None for r in runs]
    return rows, stack_samples(parts)


def slope_ratio_ci(diff: pd.DataFrame, samples: np.ndarray | None) -> tuple | None:
    """95% CI of k_tt / k_rr (the slopes of D = k * shear rate, postproc.shear_scaling) over joint resamples.

    Parameters
    ----------
    diff : pandas.DataFrame
        A diffusivity table (r_lo in d, D in d^2/s, shear_rate in 1/s): one run's, or several stacked (pooled).
    samples : numpy.ndarray or None
        (n_boot, len(diff), 3) its joint resamples in d^2/s (None gives None).

    Returns
    -------
    tuple of float or None
        (lo, hi), dimensionless; None without resamples or without enough defined ratios (bootstrap.enough_resamples).
    """
    if samples is None or not len(samples):
        return None
    K = resampled_slopes(diff, samples)
    with np.errstate(invalid="ignore", divide="ignore"):
        q = K[:, 1] / K[:, 0]
    defined = np.isfinite(q)
    return tuple(float(v) for v in np.quantile(q[defined], [0.025, 0.975])) if enough_resamples(defined) else None
