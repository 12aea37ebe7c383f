"""Contact force network (§V): the strong network's orientation per r bin and per snapshot, and its statistics.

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
frame at the contact point (postproc.fabric): its major-axis angle equals the axial mean 0.5 arg<exp(2 i phi)>
of the contact angles phi. Its anisotropy is (l1 - l2)/(l1 + l2) = |<exp(2 i phi)>|. Whether diffusion is
suppressed along these chains: postproc.chain_diffusion.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from .angles import wrap180
from .fabric import fabric_angle, fabric_anisotropy

R_TABLE_COLUMNS = ["r_lo", "r_hi", "r_mid", "n_contacts", "n_strong", "phi_deg", "phi_lo", "phi_hi", "anisotropy",
                   "F_rr", "F_tt", "F_rt", "phi_all_deg", "phi_fw_deg"]
T_TABLE_COLUMNS = ["block", "step", "t", "n_contacts", "n_strong", "f_mean", "phi_deg", "phi_lo", "phi_hi",
                   "anisotropy", "F_rr", "F_tt", "F_rt", "phi_all_deg", "phi_fw_deg"]


# ----------------------------------------------------------------------------- orientation of the strong network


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


def _block_bin_sums(M, bidx, k, B, nbins, mask, w=None):
    """(B, nbins, 4) sums of w times the moments M (first 3) and of w (last) per block and r bin, over mask."""
    S = np.zeros((B, nbins, 4))
    ww = np.ones(mask.sum()) if w is None else w[mask]
    lin = bidx[mask] * nbins + k[mask]
    for c in range(3):
        S[..., c].flat[:] = np.bincount(lin, ww * M[mask, c], minlength=B * nbins)
    S[..., 3].flat[:] = np.bincount(lin, ww, minlength=B * nbins)
    return S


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

    Ss = _block_bin_sums(M, bidx, k, B, nbins, ok & strong)
    Sa = _block_bin_sums(M, bidx, k, B, nbins, ok)
    Sf = _block_bin_sums(M, bidx, k, B, nbins, ok, f)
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
