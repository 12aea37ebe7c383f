"""Is diffusion suppressed along the strong force chains (§V-VI, paper Figs. 14-16, 18)?

Compares the angle phi_min of the least diffusion (phi_min.csv) and the sign of D_rt (diffusivity.csv) with the
strong network's orientation (postproc.forces.orientation_vs_r) and with the paper's random walk
(postproc.models), pooling r bins by inverse-variance weighting, the chain angle's pooled error scaled up by the
bins' Birge ratio when they scatter beyond their own errors.

Units: r in mean grain diameters d from the wheel surface; angles in degrees from r-hat toward theta-hat;
diffusivities in d^2/s on the paper's clock; intervals are 95% (standard errors from their half-widths / 1.96).
"""
from __future__ import annotations

import numpy as np
import pandas as pd
from scipy.stats import t as t_dist

from .tables import Z95, annulus_gap, diffusive_band, rows_of_bins, se_from_ci  # noqa: F401 (annulus_gap: callers)


def walk_reference(profile_csv: str | None = None, r0_range=(0.0, 10.0), n_walkers: int = 20000, n_steps: int = 60,
                   fit_window=(5.0, 30.0), seed: int = 0) -> pd.DataFrame:
    """The paper's random walk (postproc.models, c1 = 0.48, c2 = 0.66 d s^1/2): its diffusivity table per flow removal.

    Parameters
    ----------
    profile_csv : str, optional
        A `couette analyze` profile.csv (the data's v_theta(r)), or None for the paper's exponential profile.
    r0_range : sequence of two floats
        Range of the walkers' starting r, in d.
    n_walkers : int
        Number of walkers.
    n_steps : int
        Number of walk steps.
    fit_window : sequence of two floats
        MSD-slope fit window, in s.
    seed : int
        Seed of the walk.

    Returns
    -------
    pandas.DataFrame
        The model's diffusivity rows (D_rr, D_tt, D_rt in d^2/s with Monte-Carlo CIs, r in d) with a flow_removal
        column ("current", "initial").
    """
    from .models import paper_walk_fields, random_walk
    from .models.calibrate import model_diffusivity

    fields = paper_walk_fields("table", profile_csv=profile_csv) if profile_csv else paper_walk_fields()
    msd = random_walk(fields, n_walkers=n_walkers, n_steps=n_steps, r0_range=r0_range, seed=seed)
    out = []
    for fr in ("current", "initial"):
        d = model_diffusivity(msd, fields, fit_window, fr)
        d.insert(0, "flow_removal", fr)
        out.append(d)
    return pd.concat(out, ignore_index=True)



def _wmean(x, se, spread: bool = False):
    """Inverse-variance mean of the bins x (errors se) and its standard error.

    With spread, the error is scaled up by the Birge ratio sqrt(chi^2 / (k - 1)) when the k bins scatter about the
    mean beyond their errors (PDG-style scale factor, never below 1; no cut on large errors) and by
    t_{0.975, k-1} / 1.96, so that the 95% CI built from it (_ci95) is a Student-t one. For the chain angle: a bin's
    CI (a bootstrap over snapshots) counts the time noise only, while one packing's frozen strong network sets
    neighbouring 1 d bins up to ~11 deg apart against CIs of +-0.4-1.2 deg. Without spread (phi_min, D_rt, the
    walk: profiles whose bins differ because r does) the error is the inverse-variance one.
    """
    x, se = np.asarray(x, float), np.asarray(se, float)
    ok = np.isfinite(x) & np.isfinite(se) & (se > 0)
    if not ok.any():
        ok = np.isfinite(x)
        if not ok.any():
            return np.nan, np.nan
        return float(x[ok].mean()), np.nan
    w = 1 / se[ok] ** 2
    m = float((w * x[ok]).sum() / w.sum())
    k = int(ok.sum())
    err = float(1 / np.sqrt(w.sum()))
    birge = np.sqrt((w * (x[ok] - m) ** 2).sum() / (k - 1)) if k >= 2 else 1.0
    if spread and birge > 1.0:
        err *= birge * t_dist.ppf(0.975, k - 1) / Z95
    return m, err


def _ci95(m, s):
    """[m - 1.96 s, m + 1.96 s], or NaNs when the standard error s is not finite."""
    return [m - Z95 * s, m + Z95 * s] if np.isfinite(s) else [np.nan, np.nan]


def _r_window(tab: pd.DataFrame, r_min: float, r_max: float | None) -> pd.DataFrame:
    """The rows of a binned table with r_lo >= r_min and (when r_max is given) r_hi <= r_max, d (1e-9 slack)."""
    sel = tab["r_lo"] >= r_min - 1e-9
    if r_max is not None:
        sel &= tab["r_hi"] <= r_max + 1e-9
    return tab[sel]


def _walk_drt(walk: pd.DataFrame | None, flow_removal: str, r_min: float, r_max: float | None) -> dict:
    """The verdict's walk entries: the walk's pooled D_rt (d^2/s), its 95% CI and whether the CI is above 0."""
    if walk is None:
        return {"walk_D_rt": np.nan, "walk_D_rt_ci": [np.nan, np.nan], "walk_drt_positive": None}
    w = walk[walk["flow_removal"] == flow_removal] if "flow_removal" in walk else walk
    if "flow_removal" in walk and w.empty:
        raise ValueError(f"flow_removal: the walk table has {sorted(set(walk['flow_removal']))}, "
                         f"not {flow_removal!r}")
    w = _r_window(w, r_min, r_max)
    wm, ws = _wmean(w["D_rt"], se_from_ci(w["D_rt_lo"], w["D_rt_hi"]))
    ci = _ci95(wm, ws)
    return {"walk_D_rt": wm, "walk_D_rt_ci": ci, "walk_drt_positive": bool(ci[0] > 0), "walk_flow_removal": flow_removal}


def _pooled_tables(phi_min: pd.DataFrame, diffusivity: pd.DataFrame, r_min: float, r_max: float | None):
    """(phi_min's rows in the window, its rows pooled, diffusivity's rows pooled): the diffusive bins only
    (tables.diffusive_band from r_min) when the diffusivity table has alpha_rr and alpha_tt, else every bin."""
    pm_all = _r_window(phi_min, r_min, r_max)
    df = _r_window(diffusivity, r_min, r_max)
    if not {"alpha_rr", "alpha_tt"} <= set(df.columns):
        return pm_all, pm_all, df
    band = df.loc[diffusive_band(df, {}, r_min), "r_lo"]
    return pm_all, pm_all[rows_of_bins(pm_all, band)], df[rows_of_bins(df, band)]


def _chain_at(cr: pd.DataFrame, tab: pd.DataFrame) -> list:
    """The strong network's angle and its CI bounds (deg) interpolated at tab's bin centres (NaN without chains)."""
    mid = 0.5 * (tab["r_lo"].to_numpy() + tab["r_hi"].to_numpy())
    return [np.interp(mid, cr["r_mid"], cr[c]) if len(cr) else np.full(len(mid), np.nan)
            for c in ("phi_deg", "phi_lo", "phi_hi")]


def chain_diffusion_verdict(phi_min: pd.DataFrame, chains_r: pd.DataFrame, diffusivity: pd.DataFrame,
                            walk: pd.DataFrame | None = None, r_min: float = 2.0, r_max: float | None = None,
                            flow_removal: str = "current") -> dict:
    """Is diffusion suppressed along the strong chains (paper Figs. 14-16, 18)?

    Bins with r_lo >= r_min (and r_hi <= r_max; the report and `couette forces` pass annulus_gap) are pooled by
    inverse-variance weighting (SE from the 95% CIs); the chain angles' pooled CI is widened by the bins' spread
    (_wmean: Birge ratio and Student t) when they disagree beyond their errors. phi_min and D_rt are pooled over
    the diffusive bins only (postproc.tables.diffusive_band from r_min: out to the first bin whose MSD exponent
    over the fit window is below 0.8; beyond it the slope tensor is a cage's shape) when the diffusivity table has
    alpha_rr and alpha_tt, over every bin otherwise; the chain angle chain_deg over every bin, and the chain angle
    compared with phi_min (chain_band_deg) over phi_min's bins.

    Parameters
    ----------
    phi_min : pandas.DataFrame
        `couette analyze` phi_min.csv: r_lo, r_hi (d), phi_min_deg, phi_min_lo, phi_min_hi (deg).
    chains_r : pandas.DataFrame
        The table of orientation_vs_r.
    diffusivity : pandas.DataFrame
        diffusivity.csv: r_lo, r_hi (d), D_rt, D_rt_lo, D_rt_hi (d^2/s); alpha_rr, alpha_tt when measured.
    walk : pandas.DataFrame, optional
        The table of walk_reference.
    r_min : float
        Smallest r_lo pooled, in d.
    r_max : float, optional
        Largest r_hi pooled, in d (default no limit).
    flow_removal : str
        Which of the walk's flow removals to use ("current" or "initial").

    Returns
    -------
    dict
        r_min, r_max (d), n_bins (phi_min's pooled bins), per-bin rows ("bins", "drt_bins"); pooled phi_min_deg,
        chain_deg and chain_band_deg with their 95% CIs phi_min_ci, chain_ci, chain_band_ci (deg);
        phi_min_minus_chain_deg (against chain_band_deg) and its CI (deg); D_rt and D_rt_ci, walk_D_rt and
        walk_D_rt_ci (d^2/s); the booleans phi_min_positive (pooled phi_min's CI above 0), phi_min_at_chain (the
        difference's CI holds 0), drt_negative (the data's D_rt CI below 0), walk_drt_positive (None without a
        walk); and verdict: "reproduced" (phi_min > 0 and D_rt < 0), "contradicted" (phi_min CI below or D_rt CI
        above 0), else "inconclusive".

    Raises
    ------
    ValueError
        When the walk table has no rows for flow_removal.
    """
    pm_all, pm, df = _pooled_tables(phi_min, diffusivity, r_min, r_max)
    cr = chains_r[np.isfinite(chains_r["phi_deg"])]
    ch, ch_lo, ch_hi = _chain_at(cr, pm)
    p_mean, p_se = _wmean(pm["phi_min_deg"], se_from_ci(pm["phi_min_lo"], pm["phi_min_hi"]))
    cb_mean, cb_se = _wmean(ch, se_from_ci(ch_lo, ch_hi), spread=True)
    ca, ca_lo, ca_hi = _chain_at(cr, pm_all)
    c_mean, c_se = _wmean(ca, se_from_ci(ca_lo, ca_hi), spread=True)
    d_mean, d_se = _wmean(df["D_rt"], se_from_ci(df["D_rt_lo"], df["D_rt_hi"]))
    out = dict(r_min=r_min, r_max=r_max, n_bins=int(len(pm)), chain_band_deg=cb_mean,
               chain_band_ci=_ci95(cb_mean, cb_se),
               bins=pd.DataFrame(dict(r_lo=pm["r_lo"].to_numpy(), r_hi=pm["r_hi"].to_numpy(),
                                      phi_min_deg=pm["phi_min_deg"].to_numpy(), phi_min_lo=pm["phi_min_lo"].to_numpy(),
                                      phi_min_hi=pm["phi_min_hi"].to_numpy(), chain_deg=ch, chain_lo=ch_lo,
                                      chain_hi=ch_hi)).to_dict("records"),
               phi_min_deg=p_mean, phi_min_ci=_ci95(p_mean, p_se), chain_deg=c_mean, chain_ci=_ci95(c_mean, c_se),
               D_rt=d_mean, D_rt_ci=_ci95(d_mean, d_se),
               drt_bins=df[["r_lo", "r_hi", "D_rt", "D_rt_lo", "D_rt_hi"]].to_dict("records"))
    plo, phi_ = out["phi_min_ci"]
    dlo, dhi = out["D_rt_ci"]
    out["phi_min_positive"] = bool(plo > 0)
    gap, gse = p_mean - cb_mean, np.hypot(p_se, cb_se)
    out["phi_min_minus_chain_deg"] = gap
    out["phi_min_minus_chain_ci"] = _ci95(gap, gse)
    out["phi_min_at_chain"] = bool(abs(gap) <= Z95 * gse) if np.isfinite(gap) and np.isfinite(gse) else False
    out["drt_negative"] = bool(dhi < 0)
    out.update(_walk_drt(walk, flow_removal, r_min, r_max))
    if out["phi_min_positive"] and out["drt_negative"]:
        v = "reproduced"
    elif phi_ < 0 or dlo > 0:
        v = "contradicted"
    else:
        v = "inconclusive"
    out["verdict"] = v
    return out
