"""Diffusivities D_rr, D_tt (= D_theta theta), D_rt from MSD slopes (§III.B-C), bootstrap CIs, D vs shear rate.

Units: D in d^2/s, t in s, shear rate in 1/s, D/shear_rate in d^2.
D_ab = (1/2) d<Delta a Delta b>/dt, the slope from an ordinary least-squares line (with intercept)
through the MSD over the fit window (default 5 s <= t <= 30 s, the paper's).
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from .bootstrap import group_weights, resample_sums
from .msd import MSDResult, compute_msd
from .tracks import Tracks

COMPONENTS = ("rr", "tt", "rt")
DIFF_COLUMNS = ["r_lo", "r_hi", "n", "shear_rate", "D_rr", "D_tt", "D_rt",
                "D_rr_lo", "D_rr_hi", "D_tt_lo", "D_tt_hi", "D_rt_lo", "D_rt_hi"]


def check_fit_window(fit_window) -> tuple:
    """Validate an MSD-slope fit window.

    Parameters
    ----------
    fit_window : sequence of two floats
        (T0, T1), lag times in s.

    Returns
    -------
    tuple of float
        (T0, T1) in s.

    Raises
    ------
    ValueError
        Unless 0 <= T0 < T1.
    """
    t0, t1 = (float(x) for x in fit_window)
    if not (0 <= t0 < t1):
        raise ValueError(f"fit_window must satisfy 0 <= T0 < T1 (s), got {fit_window}")
    return t0, t1


def masked_slope(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """OLS slope (with intercept) of y against t over the finite entries of y.

    Parameters
    ----------
    t : numpy.ndarray
        Abscissae (L,), e.g. lag times in s.
    y : numpy.ndarray
        Ordinates (..., L), e.g. MSDs in d^2; NaN entries are left out.

    Returns
    -------
    numpy.ndarray
        Slopes (...) in y's unit per t's unit (d^2/s for an MSD); NaN with fewer than 2 finite points.
    """
    m = np.isfinite(y)
    w = m.astype(np.float64)
    n = w.sum(-1)
    yz = np.where(m, y, 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        tb = (w * t).sum(-1) / n
        yb = yz.sum(-1) / n
        dt = (t - tb[..., None]) * w
        num = (dt * (yz - yb[..., None])).sum(-1)
        den = (dt * dt).sum(-1)
        s = num / den
    return np.where((n >= 2) & (den > 0), s, np.nan)


def _window(t, fit_window):
    t0, t1 = check_fit_window(fit_window)
    return (t >= t0 - 1e-9) & (t <= t1 + 1e-9)


def diffusivity_from_msd(msd: pd.DataFrame, fit_window=(5.0, 30.0), profile: pd.DataFrame | None = None,
                         min_grains: int = 3) -> pd.DataFrame:
    """D_rr, D_tt, D_rt (d^2/s) per bin from a tidy MSD table: half the OLS slope over fit_window.

    The CIs (*_lo, *_hi) are NaN here (no per-grain data; see diffusivity_bootstrap).

    Parameters
    ----------
    msd : pandas.DataFrame
        An MSD table (msd.csv): r_lo, r_hi (d), n, t (s), msd_rr, msd_tt, msd_rt (d^2).
    fit_window : sequence of two floats
        (T0, T1) lag window of the fit, in s.
    profile : pandas.DataFrame, optional
        A velocity profile with r_lo (d) and shear_rate (1/s), matched on r_lo; shear_rate is NaN without it.
    min_grains : int
        Bins with fewer grains (n) get NaN diffusivities.

    Returns
    -------
    pandas.DataFrame
        DIFF_COLUMNS (r_lo, r_hi in d, n, shear_rate in 1/s, D_* and their CIs in d^2/s) plus n_lags and alpha_rr,
        alpha_tt (dimensionless log-log MSD exponents over the same window).

    Raises
    ------
    ValueError
        When the table lacks one of the required columns.
    """
    need = {"r_lo", "r_hi", "t", "msd_rr", "msd_tt", "msd_rt"}
    if missing := need - set(msd.columns):
        raise ValueError(f"msd table lacks columns {sorted(missing)}")
    win = msd[_window(msd["t"].to_numpy(), fit_window)]
    in_window = dict(list(win.groupby(["r_lo", "r_hi"], sort=False)))  # bin -> its rows in the window, in order
    empty = win.iloc[:0]
    rows = []
    for (lo, hi), g in msd.groupby(["r_lo", "r_hi"], sort=True):
        n = int(g["n"].iloc[0]) if "n" in g else -1
        w = in_window.get((lo, hi), empty)
        t = w["t"].to_numpy()
        row = dict(r_lo=lo, r_hi=hi, n=n, n_lags=int(w["msd_rr"].notna().sum()))
        for c in COMPONENTS:
            y = w[f"msd_{c}"].to_numpy(np.float64)
            row[f"D_{c}"] = 0.5 * masked_slope(t, y) if (n < 0 or n >= min_grains) else np.nan
            row[f"D_{c}_lo"] = row[f"D_{c}_hi"] = np.nan
        for c in ("rr", "tt"):
            y = w[f"msd_{c}"].to_numpy(np.float64)
            ok = np.isfinite(y) & (y > 0) & (t > 0)
            row[f"alpha_{c}"] = masked_slope(np.log(t[ok]), np.log(y[ok])) if ok.sum() >= 2 else np.nan
        rows.append(row)
    out = pd.DataFrame(rows)
    out.insert(3, "shear_rate", _shear(out, profile))
    return out[DIFF_COLUMNS + [c for c in out.columns if c not in DIFF_COLUMNS]]


def _shear(tab, profile):
    if profile is None or "shear_rate" not in profile:
        return np.full(len(tab), np.nan)
    m = dict(zip(np.round(profile["r_lo"].to_numpy(), 9), profile["shear_rate"].to_numpy()))
    return np.array([m.get(round(x, 9), np.nan) for x in tab["r_lo"].to_numpy()])


def _tensor_from_moments(res: MSDResult, mom: dict, fit_window) -> np.ndarray:
    """(..., n_bins, 3) D_rr, D_tt, D_rt (d^2/s) from moments over the fit window."""
    L = mom["msd_rr"].shape[-1]
    t = res.t[:L]
    win = _window(t, fit_window)
    return np.stack([0.5 * masked_slope(t[win], mom[f"msd_{c}"][..., win]) for c in COMPONENTS], axis=-1)


def bootstrap_tensors(res: MSDResult, fit_window=(5.0, 30.0), n_boot: int = 200, seed: int = 0) -> np.ndarray:
    """Bootstrap: diffusion tensors from resampling the units (azimuthal sectors at each origin) with replacement.

    Each resample draws the groups with multinomial weights and refits the slopes. Bins present in fewer than 2
    groups give NaN.

    Parameters
    ----------
    res : MSDResult
        MSD sums with per-group sums (compute_msd).
    fit_window : sequence of two floats
        (T0, T1) lag window of the fit, in s.
    n_boot : int
        Number of resamples.
    seed : int
        Seed of the resampling's random generator.

    Returns
    -------
    numpy.ndarray
        (n_boot, n_bins, 3) D_rr, D_tt, D_rt in d^2/s.

    Raises
    ------
    ValueError
        When the fit window ends beyond the lags kept per group (keep_lag).
    """
    G = res.group_sums.shape[0]
    L = res.group_sums.shape[-1]
    if n_boot <= 0 or G < 2:
        return np.full((max(n_boot, 0), len(res.n), 3), np.nan)
    if res.t[L - 1] < check_fit_window(fit_window)[1] - 1e-9 and res.t[-1] > res.t[L - 1]:
        raise ValueError(f"fit_window end {fit_window[1]} s exceeds the lags kept for the bootstrap "
                         f"({res.t[L - 1]} s); recompute the MSD with a larger keep_lag")
    k = group_weights(res.group_sums, n_boot, seed)
    out = np.empty((n_boot, len(res.n), 3))
    present = (res.group_sums[:, :, 0, 1:].sum(-1) > 0).sum(0) if L > 1 else np.zeros(len(res.n))
    step = max(1, int(2e8 // max(res.group_sums[0].nbytes, 1)))
    for b0 in range(0, n_boot, step):
        S = resample_sums(k[b0:b0 + step], res.group_sums)
        out[b0:b0 + step] = _tensor_from_moments(res, res.moments(S), fit_window)
    out[:, present < 2, :] = np.nan
    return out


def nan_quantiles(samples: np.ndarray, qs) -> list:
    """Quantiles (linear interpolation) along axis 0, ignoring NaN.

    Parameters
    ----------
    samples : numpy.ndarray
        (n_samples, ...) values, any units.
    qs : sequence of float
        Quantile levels in [0, 1].

    Returns
    -------
    list of numpy.ndarray
        One array (...) per level, in the units of samples; NaN where fewer than 2 samples are finite.
    """
    x = np.sort(samples, axis=0)  # NaN sort last
    n = np.isfinite(x).sum(0)
    out = []
    for q in qs:
        pos = q * np.maximum(n - 1, 0)
        lo = np.floor(pos).astype(np.int64)
        hi = np.minimum(lo + 1, np.maximum(n - 1, 0))
        frac = pos - lo
        xl = np.take_along_axis(x, lo[None], axis=0)[0]
        xh = np.take_along_axis(x, hi[None], axis=0)[0]
        out.append(np.where(n >= 2, xl + frac * (xh - xl), np.nan))
    return out


def _ci(samples: np.ndarray, ci: float):
    q = (1 - ci) / 2
    lo, hi = nan_quantiles(samples, (q, 1 - q))
    return lo, hi


def diffusivity_table(res: MSDResult, fit_window=(5.0, 30.0), profile: pd.DataFrame | None = None,
                      n_boot: int = 200, seed: int = 0, ci: float = 0.95, min_grains: int = 3,
                      samples: np.ndarray | None = None) -> pd.DataFrame:
    """Diffusivity table per bin from an MSDResult, with bootstrap-over-grains percentile CIs.

    Parameters
    ----------
    res : MSDResult
        MSD sums (compute_msd); D comes from the full sums.
    fit_window : sequence of two floats
        (T0, T1) lag window of the fit, in s.
    profile : pandas.DataFrame, optional
        Velocity profile supplying shear_rate (1/s) per bin.
    n_boot : int
        Number of bootstrap resamples (when samples is not given).
    seed : int
        Seed of the bootstrap.
    ci : float
        Confidence level of the CIs (0.95 = 95%).
    min_grains : int
        Bins with fewer grains get NaN diffusivities and exponents (with their n).
    samples : numpy.ndarray, optional
        Precomputed bootstrap tensors (n_boot, n_bins, 3) in d^2/s (from bootstrap_tensors).

    Returns
    -------
    pandas.DataFrame
        DIFF_COLUMNS (D and *_lo/*_hi in d^2/s, shear_rate in 1/s, r in d) plus alpha_rr, alpha_tt, n_lags and the
        columns of add_shear_ratios.
    """
    tab = diffusivity_from_msd(res.table(), fit_window, profile, min_grains=1)
    if samples is None:
        samples = bootstrap_tensors(res, fit_window, n_boot, seed)
    lo, hi = _ci(samples, ci) if samples.shape[0] else (np.full((len(res.n), 3), np.nan),) * 2
    sparse = res.n < min_grains
    for i, c in enumerate(COMPONENTS):
        tab[f"D_{c}_lo"] = lo[:, i]
        tab[f"D_{c}_hi"] = hi[:, i]
        for col in (f"D_{c}", f"D_{c}_lo", f"D_{c}_hi"):
            tab.loc[sparse, col] = np.nan
    tab.loc[sparse, ["alpha_rr", "alpha_tt"]] = np.nan
    return add_shear_ratios(tab)


def add_shear_ratios(tab: pd.DataFrame, min_rel_shear: float = 1e-3) -> pd.DataFrame:
    """Add D_rr_per_shear, D_tt_per_shear (d^2) = D / shear_rate per bin, and shear_note saying why they are NaN.

    They are NaN where there is no shear rate (NaN), a shear rate <= 0, or one below min_rel_shear times the largest
    in the table (a zero-shear bin, where D/shear_rate means nothing). The table is modified in place.

    Parameters
    ----------
    tab : pandas.DataFrame
        A diffusivity table with shear_rate (1/s) and D_rr, D_tt (d^2/s).
    min_rel_shear : float
        Smallest shear rate, as a fraction of the table's largest, for which the ratio is defined.

    Returns
    -------
    pandas.DataFrame
        `tab` with the three columns added.
    """
    g = tab["shear_rate"].to_numpy(np.float64)
    gmax = np.nanmax(g) if np.isfinite(g).any() else np.nan
    note = np.where(~np.isfinite(g), "no shear rate measured in this bin",
                    np.where(g <= 0, "shear rate <= 0: D/shear_rate undefined",
                             np.where(g < min_rel_shear * gmax, "zero shear (below 1e-3 of the largest): D/shear_rate undefined", "")))
    ok = note == ""
    with np.errstate(invalid="ignore", divide="ignore"):
        for c in ("rr", "tt"):
            tab[f"D_{c}_per_shear"] = np.where(ok, tab[f"D_{c}"].to_numpy(np.float64) / np.where(ok, g, 1.0), np.nan)
    tab["shear_note"] = note
    return tab


def diffusivity_bootstrap(tracks: Tracks, fit_window=(5.0, 30.0), bin_width: float = 1.0,
                          flow_removal: str = "current", n_boot: int = 200, seed: int = 0, ci: float = 0.95,
                          profile: pd.DataFrame | None = None, **msd_kw) -> pd.DataFrame:
    """D tensor per bin with CIs from a bootstrap over azimuthal sectors (at each origin), straight from Tracks.

    Parameters
    ----------
    tracks : Tracks
        Grain trajectories (r in d, times in s).
    fit_window : sequence of two floats
        (T0, T1) lag window of the MSD fit, in s.
    bin_width : float
        Width of the radial bins, in d.
    flow_removal : str
        How the mean flow is removed before the MSD ("current" or "initial", see compute_msd).
    n_boot : int
        Number of bootstrap resamples.
    seed : int
        Seed of the bootstrap.
    ci : float
        Confidence level of the CIs (0.95 = 95%).
    profile : pandas.DataFrame, optional
        Velocity profile on the same bins (computed from tracks when not given).
    **msd_kw : dict
        Further keyword arguments of compute_msd.

    Returns
    -------
    pandas.DataFrame
        The table of diffusivity_table (D in d^2/s, r in d, shear_rate in 1/s).
    """
    from .profile import bin_edges, velocity_profile

    edges = bin_edges(tracks.r, bin_width)
    if profile is None:
        profile = velocity_profile(tracks, edges=edges)
    keep = int(np.ceil(check_fit_window(fit_window)[1] / tracks.frame_dt)) + 1
    res = compute_msd(tracks, edges=edges, flow_removal=flow_removal, profile=profile, keep_lag=keep, **msd_kw)
    return diffusivity_table(res, fit_window, profile, n_boot, seed, ci)
