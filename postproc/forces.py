"""Contact force network (§V): contact dumps, the strong network, its fabric tensor and mean orientation.

Units: lengths in mean diameters d, times in paper seconds, forces in the simulation's force unit
(LAMMPS lj: kn d / ... ; only ratios matter here), angles in degrees measured from r-hat toward
theta-hat (theta-hat along the wheel's motion), as the paper. Contact orientations are axial
(a contact normal n and -n are the same), so they live in (-90, 90].

Input: LAMMPS ``dump local`` of ``compute pair/local dist dx dy fx fy cutoff radius`` with
``property/local patom1 patom2`` (columns index id_i id_j dist dx dy fx fy). Checked on a real run
of the project (tests/test_forces.py keeps the check): dx = x_i - x_j, (fx, fy) = force on i due
to j, parallel to dx (granular pair styles report the normal, centre-to-centre force only: the
tangential friction force is not in the dump), positive along dx (repulsive) for a compressive
contact. Grain-tooth contacts are included in the dump; they are flagged ``wall`` here.

Strong network: contacts with |f| greater than the snapshot's mean |f| over grain-grain contacts
(the usual definition, Radjai et al. 1998). Fabric tensor F = <n (x) n> in the local (r, theta)
frame at the contact point; its major-axis angle equals the axial mean 0.5 arg<exp(2 i phi)> of the
contact angles phi. Its anisotropy is (l1 - l2)/(l1 + l2) = |<exp(2 i phi)>|.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from .angles import wrap180
from .tables import Z95, se_from_ci

R_TABLE_COLUMNS = ["r_lo", "r_hi", "r_mid", "n_contacts", "n_strong", "phi_deg", "phi_lo", "phi_hi", "anisotropy",
                   "F_rr", "F_tt", "F_rt", "phi_all_deg", "phi_fw_deg"]
T_TABLE_COLUMNS = ["block", "step", "t", "n_contacts", "n_strong", "f_mean", "phi_deg", "phi_lo", "phi_hi",
                   "anisotropy", "F_rr", "F_tt", "F_rt", "phi_all_deg", "phi_fw_deg"]


# ----------------------------------------------------------------------------- fabric and orientation


def fabric(n_r, n_t, weights=None) -> np.ndarray:
    """Fabric tensor components (F_rr, F_tt, F_rt) = sum w n (x) n / sum w over the last axis.

    Parameters
    ----------
    n_r, n_t : array_like
        Unit contact normals' components along r-hat and theta-hat (..., n), dimensionless.
    weights : array_like, optional
        Weights (..., n), e.g. force magnitudes (default 1 each).

    Returns
    -------
    numpy.ndarray
        (..., 3) F_rr, F_tt, F_rt, dimensionless; NaN where the weights sum to 0.
    """
    n_r, n_t = np.asarray(n_r, np.float64), np.asarray(n_t, np.float64)
    w = np.ones_like(n_r) if weights is None else np.asarray(weights, np.float64)
    W = w.sum(-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.stack([(w * n_r * n_r).sum(-1) / W, (w * n_t * n_t).sum(-1) / W, (w * n_r * n_t).sum(-1) / W], -1)


def fabric_angle(F) -> np.ndarray:
    """Major-axis angle of fabric tensors.

    Parameters
    ----------
    F : array_like
        (..., 3) F_rr, F_tt, F_rt.

    Returns
    -------
    numpy.ndarray
        (...) angles in degrees from r-hat toward theta-hat, in (-90, 90].
    """
    F = np.asarray(F, np.float64)
    return wrap180(0.5 * np.degrees(np.arctan2(2 * F[..., 2], F[..., 0] - F[..., 1])))


def fabric_anisotropy(F) -> np.ndarray:
    """(l1 - l2)/(l1 + l2) of fabric tensors: 0 isotropic, 1 all contacts parallel.

    Parameters
    ----------
    F : array_like
        Fabric tensors as (..., 3) arrays of their rr, tt, rt components.

    Returns
    -------
    numpy.ndarray
        (...) anisotropy, dimensionless.
    """
    F = np.asarray(F, np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.hypot(F[..., 0] - F[..., 1], 2 * F[..., 2]) / (F[..., 0] + F[..., 1])


def _moments(n_r, n_t):
    return np.stack([n_r * n_r, n_t * n_t, n_r * n_t], -1)


def _axial_ci(samples_deg, center_deg, ci):
    d = wrap180(samples_deg - center_deg)
    q = (1 - ci) / 2
    with np.errstate(invalid="ignore"):
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            lo, hi = np.nanquantile(d, q, axis=0), np.nanquantile(d, 1 - q, axis=0)
    return center_deg + lo, center_deg + hi


def _select(tab: pd.DataFrame, include_walls: bool, r_range):
    m = np.ones(len(tab), bool) if include_walls else ~tab["wall"].to_numpy()
    if r_range is not None:
        m &= (tab["r"].to_numpy() >= r_range[0]) & (tab["r"].to_numpy() < r_range[1])
    return tab[m]


def orientation_vs_r(tab: pd.DataFrame, bin_width: float = 1.0, r_max: float | None = None, n_boot: int = 200,
                     ci: float = 0.95, seed: int = 0, include_walls: bool = False) -> pd.DataFrame:
    """Strong-network orientation per radial bin of the contact point, pooled over blocks (R_TABLE_COLUMNS).

    phi_deg is the major axis of the strong contacts' fabric; phi_lo/hi its percentile CI from a bootstrap over
    blocks (snapshots are the independent samples; NaN with one block); anisotropy and F_* of the strong fabric;
    phi_all_deg the same for all contacts; phi_fw_deg the force-weighted fabric of all contacts.

    Parameters
    ----------
    tab : pandas.DataFrame
        Contacts with geometry (CONTACT_COLUMNS, postproc.contacts.contact_table).
    bin_width : float
        Width of the radial bins, in d (> 0); bins start at r = 0.
    r_max : float, optional
        Upper end of the bins, in d (default the largest contact r).
    n_boot : int
        Bootstrap resamples over blocks (0: no CI).
    ci : float
        Confidence level of the CI (0.95 = 95%).
    seed : int
        Seed of the bootstrap.
    include_walls : bool
        Include grain-tooth contacts.

    Returns
    -------
    pandas.DataFrame
        R_TABLE_COLUMNS: r_lo, r_hi, r_mid (d), n_contacts, n_strong, phi_deg, phi_lo, phi_hi (deg from r-hat toward
        theta-hat), anisotropy, F_rr, F_tt, F_rt (dimensionless), phi_all_deg, phi_fw_deg (deg).

    Raises
    ------
    ValueError
        For a bin_width <= 0 d.
    """
    if not (bin_width > 0):
        raise ValueError(f"bin_width must be > 0 d, got {bin_width}")
    t = _select(tab, include_walls, None)
    r = t["r"].to_numpy()
    top = np.nanmax(r) if r_max is None else r_max
    edges = np.arange(0.0, top + bin_width, bin_width)
    k = np.searchsorted(edges, r, side="right") - 1
    ok = (k >= 0) & (k < len(edges) - 1)
    nbins = len(edges) - 1
    blocks = np.unique(t["block"].to_numpy())
    bidx = np.searchsorted(blocks, t["block"].to_numpy())
    B = len(blocks)
    M = _moments(t["n_r"].to_numpy(), t["n_t"].to_numpy())
    strong = t["strong"].to_numpy()
    f = t["f"].to_numpy()

    def sums(mask, w=None):
        S = np.zeros((B, nbins, 4))
        ww = np.ones(mask.sum()) if w is None else w[mask]
        lin = bidx[mask] * nbins + k[mask]
        for c in range(3):
            S[..., c].flat[:] = np.bincount(lin, ww * M[mask, c], minlength=B * nbins)
        S[..., 3].flat[:] = np.bincount(lin, ww, minlength=B * nbins)
        return S

    Ss = sums(ok & strong)
    Sa = sums(ok)
    Sf = sums(ok, f)
    tot = Ss.sum(0)
    with np.errstate(invalid="ignore", divide="ignore"):
        F = tot[:, :3] / tot[:, 3:4]
        Fa = Sa.sum(0)[:, :3] / Sa.sum(0)[:, 3:4]
        Ff = Sf.sum(0)[:, :3] / Sf.sum(0)[:, 3:4]
    phi = fabric_angle(F)
    lo = hi = np.full(nbins, np.nan)
    if n_boot > 0 and B >= 2:
        rng = np.random.default_rng(seed)
        w = rng.multinomial(B, np.full(B, 1.0 / B), size=n_boot).astype(np.float64)
        Sb = np.einsum("kb,bnc->knc", w, Ss)
        with np.errstate(invalid="ignore", divide="ignore"):
            lo, hi = _axial_ci(fabric_angle(Sb[..., :3] / Sb[..., 3:4]), phi, ci)
    return pd.DataFrame(dict(r_lo=edges[:-1], r_hi=edges[1:], r_mid=0.5 * (edges[:-1] + edges[1:]),
                             n_contacts=Sa.sum(0)[:, 3].astype(int), n_strong=tot[:, 3].astype(int), phi_deg=phi,
                             phi_lo=lo, phi_hi=hi, anisotropy=fabric_anisotropy(F), F_rr=F[:, 0], F_tt=F[:, 1],
                             F_rt=F[:, 2], phi_all_deg=fabric_angle(Fa), phi_fw_deg=fabric_angle(Ff)))


def orientation_vs_time(tab: pd.DataFrame, r_range=None, n_boot: int = 200, ci: float = 0.95, seed: int = 0,
                        include_walls: bool = False) -> pd.DataFrame:
    """Strong-network orientation per block (snapshot), T_TABLE_COLUMNS.

    Parameters
    ----------
    tab : pandas.DataFrame
        Contacts with geometry (CONTACT_COLUMNS).
    r_range : sequence of two floats, optional
        (lo, hi) of the contact points' r used, in d (default all).
    n_boot : int
        Poisson bootstrap resamples over the block's strong contacts (0: no CI).
    ci : float
        Level of the percentile interval (e.g. 0.95).
    seed : int
        Seed of the Poisson weights.
    include_walls : bool
        Whether contacts with the walls' teeth count.

    Returns
    -------
    pandas.DataFrame
        T_TABLE_COLUMNS, one row per block: block, step, t (s), n_contacts, n_strong, f_mean (the block's mean |f|
        over grain-grain contacts, sim force units), phi_deg, phi_lo, phi_hi (deg), anisotropy, F_rr, F_tt, F_rt,
        phi_all_deg, phi_fw_deg (deg).
    """
    t = _select(tab, include_walls, r_range)
    rows = []
    rng = np.random.default_rng(seed)
    for b, g in t.groupby("block", sort=True):
        s = g[g["strong"]]
        M = _moments(s["n_r"].to_numpy(), s["n_t"].to_numpy())
        F = M.mean(0) if len(s) else np.full(3, np.nan)
        phi = float(fabric_angle(F))
        lo = hi = np.nan
        if n_boot > 0 and len(s) >= 2:
            w = rng.poisson(1.0, size=(n_boot, len(s))).astype(np.float64)
            with np.errstate(invalid="ignore", divide="ignore"):
                Fb = (w @ M) / w.sum(1, keepdims=True)
            lo, hi = _axial_ci(fabric_angle(Fb), np.array(phi), ci)
        Ma = _moments(g["n_r"].to_numpy(), g["n_t"].to_numpy())
        fw = g["f"].to_numpy()
        rows.append(dict(block=int(b), step=int(g["step"].iloc[0]), t=float(g["t"].iloc[0]), n_contacts=len(g),
                         n_strong=len(s), f_mean=float(g.loc[~g["wall"], "f"].mean()), phi_deg=phi,
                         phi_lo=float(lo), phi_hi=float(hi), anisotropy=float(fabric_anisotropy(F)),
                         F_rr=F[0], F_tt=F[1], F_rt=F[2], phi_all_deg=float(fabric_angle(Ma.mean(0))),
                         phi_fw_deg=float(fabric_angle((fw[:, None] * Ma).sum(0) / fw.sum()))))
    return pd.DataFrame(rows, columns=T_TABLE_COLUMNS)


def angle_histogram(tab: pd.DataFrame, bins: int = 36, strong_only: bool = True, include_walls: bool = False):
    """Histogram of contact angles phi for a rose or polar plot.

    Parameters
    ----------
    tab : pandas.DataFrame
        Contacts with geometry (CONTACT_COLUMNS).
    bins : int
        Number of bins over (-90, 90] deg.
    strong_only : bool
        Only the strong network's contacts.
    include_walls : bool
        Include grain-tooth contacts.

    Returns
    -------
    tuple of numpy.ndarray
        (edges in degrees from r-hat toward theta-hat, probability density per degree).
    """
    t = _select(tab, include_walls, None)
    if strong_only:
        t = t[t["strong"]]
    h, e = np.histogram(t["phi_deg"].to_numpy(), bins=bins, range=(-90, 90), density=True)
    return e, h


def summary(tab_t: pd.DataFrame) -> dict:
    """Time statistics of the per-block strong-network angle: axial mean, standard deviation and range.

    Parameters
    ----------
    tab_t : pandas.DataFrame
        The table of orientation_vs_time.

    Returns
    -------
    dict
        phi_mean_deg, phi_std_deg, phi_min_deg, phi_max_deg (deg from r-hat toward theta-hat) and n_blocks.
    """
    p = np.deg2rad(tab_t["phi_deg"].dropna().to_numpy())
    if p.size == 0:
        return dict(phi_mean_deg=np.nan, phi_std_deg=np.nan, phi_min_deg=np.nan, phi_max_deg=np.nan, n_blocks=0)
    z = np.exp(2j * p).mean()
    mean = float(wrap180(np.degrees(np.angle(z)) / 2))
    dev = wrap180(np.degrees(p) - mean)
    return dict(phi_mean_deg=mean, phi_std_deg=float(dev.std(ddof=1)) if p.size > 1 else np.nan,
                phi_min_deg=float(mean + dev.min()), phi_max_deg=float(mean + dev.max()), n_blocks=int(p.size))


# ----------------------------------------------------------------------------- chains and diffusion: phi_min vs chain angle, D_rt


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


def _wmean(x, se):
    x, se = np.asarray(x, float), np.asarray(se, float)
    ok = np.isfinite(x) & np.isfinite(se) & (se > 0)
    if not ok.any():
        ok = np.isfinite(x)
        if not ok.any():
            return np.nan, np.nan
        return float(x[ok].mean()), np.nan
    w = 1 / se[ok] ** 2
    return float((w * x[ok]).sum() / w.sum()), float(1 / np.sqrt(w.sum()))


def chain_diffusion_verdict(phi_min: pd.DataFrame, chains_r: pd.DataFrame, diffusivity: pd.DataFrame,
                            walk: pd.DataFrame | None = None, r_min: float = 2.0, r_max: float | None = None,
                            flow_removal: str = "current") -> dict:
    """Is diffusion suppressed along the strong chains (paper Figs. 14-16, 18)?

    Bins with r_lo >= r_min (and r_hi <= r_max) are pooled by inverse-variance weighting (SE from the 95% CIs).

    Parameters
    ----------
    phi_min : pandas.DataFrame
        `couette analyze` phi_min.csv: r_lo, r_hi (d), phi_min_deg, phi_min_lo, phi_min_hi (deg).
    chains_r : pandas.DataFrame
        The table of orientation_vs_r.
    diffusivity : pandas.DataFrame
        diffusivity.csv: r_lo, r_hi (d), D_rt, D_rt_lo, D_rt_hi (d^2/s).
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
        r_min, r_max (d), n_bins, per-bin rows ("bins", "drt_bins"); pooled phi_min_deg and chain_deg with their 95%
        CIs phi_min_ci, chain_ci (deg); phi_min_minus_chain_deg and its CI (deg); D_rt and D_rt_ci, walk_D_rt and
        walk_D_rt_ci (d^2/s); the booleans phi_min_positive (pooled phi_min's CI above 0), phi_min_at_chain (the
        difference's CI holds 0), drt_negative (the data's D_rt CI below 0), walk_drt_positive (None without a
        walk); and verdict: "reproduced" (phi_min > 0 and D_rt < 0), "contradicted" (phi_min CI below or D_rt CI
        above 0), else "inconclusive".

    Raises
    ------
    ValueError
        When the walk table has no rows for flow_removal.
    """
    pm = phi_min.copy()
    sel = pm["r_lo"] >= r_min - 1e-9
    if r_max is not None:
        sel &= pm["r_hi"] <= r_max + 1e-9
    pm = pm[sel]
    mid = 0.5 * (pm["r_lo"].to_numpy() + pm["r_hi"].to_numpy())
    cr = chains_r[np.isfinite(chains_r["phi_deg"])]
    ch = np.interp(mid, cr["r_mid"], cr["phi_deg"]) if len(cr) else np.full(len(mid), np.nan)
    ch_lo = np.interp(mid, cr["r_mid"], cr["phi_lo"]) if len(cr) else np.full(len(mid), np.nan)
    ch_hi = np.interp(mid, cr["r_mid"], cr["phi_hi"]) if len(cr) else np.full(len(mid), np.nan)
    df = diffusivity.copy()
    dsel = df["r_lo"] >= r_min - 1e-9
    if r_max is not None:
        dsel &= df["r_hi"] <= r_max + 1e-9
    df = df[dsel]
    p_mean, p_se = _wmean(pm["phi_min_deg"], se_from_ci(pm["phi_min_lo"], pm["phi_min_hi"]))
    c_mean, c_se = _wmean(ch, se_from_ci(ch_lo, ch_hi))
    d_mean, d_se = _wmean(df["D_rt"], se_from_ci(df["D_rt_lo"], df["D_rt_hi"]))
    ci = lambda m, s: [m - Z95 * s, m + Z95 * s] if np.isfinite(s) else [np.nan, np.nan]
    out = dict(r_min=r_min, r_max=r_max, n_bins=int(len(pm)),
               bins=pd.DataFrame(dict(r_lo=pm["r_lo"].to_numpy(), r_hi=pm["r_hi"].to_numpy(),
                                      phi_min_deg=pm["phi_min_deg"].to_numpy(), phi_min_lo=pm["phi_min_lo"].to_numpy(),
                                      phi_min_hi=pm["phi_min_hi"].to_numpy(), chain_deg=ch, chain_lo=ch_lo,
                                      chain_hi=ch_hi)).to_dict("records"),
               phi_min_deg=p_mean, phi_min_ci=ci(p_mean, p_se), chain_deg=c_mean, chain_ci=ci(c_mean, c_se),
               D_rt=d_mean, D_rt_ci=ci(d_mean, d_se),
               drt_bins=df[["r_lo", "r_hi", "D_rt", "D_rt_lo", "D_rt_hi"]].to_dict("records"))
    plo, phi_ = out["phi_min_ci"]
    dlo, dhi = out["D_rt_ci"]
    out["phi_min_positive"] = bool(plo > 0)
    gap, gse = p_mean - c_mean, np.hypot(p_se, c_se)
    out["phi_min_minus_chain_deg"] = gap
    out["phi_min_minus_chain_ci"] = ci(gap, gse)
    out["phi_min_at_chain"] = bool(abs(gap) <= Z95 * gse) if np.isfinite(gap) and np.isfinite(gse) else False
    out["drt_negative"] = bool(dhi < 0)
    out["walk_D_rt"] = np.nan
    out["walk_D_rt_ci"] = [np.nan, np.nan]
    out["walk_drt_positive"] = None
    if walk is not None:
        w = walk[walk["flow_removal"] == flow_removal] if "flow_removal" in walk else walk
        if "flow_removal" in walk and w.empty:
            raise ValueError(f"flow_removal: the walk table has {sorted(set(walk['flow_removal']))}, "
                             f"not {flow_removal!r}")
        w = w[w["r_lo"] >= r_min - 1e-9]
        if r_max is not None:
            w = w[w["r_hi"] <= r_max + 1e-9]
        wm, ws = _wmean(w["D_rt"], se_from_ci(w["D_rt_lo"], w["D_rt_hi"]))
        out["walk_D_rt"], out["walk_D_rt_ci"] = wm, ci(wm, ws)
        out["walk_drt_positive"] = bool(out["walk_D_rt_ci"][0] > 0)
        out["walk_flow_removal"] = flow_removal
    if out["phi_min_positive"] and out["drt_negative"]:
        v = "reproduced"
    elif phi_ < 0 or dlo > 0:
        v = "contradicted"
    else:
        v = "inconclusive"
    out["verdict"] = v
    return out
