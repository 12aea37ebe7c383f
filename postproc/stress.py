"""The contact (Love-Weber) stress tensor per radial bin, in the cell's polar frame, from a run's contacts.

In 2D the mean stress over a region of area A is sigma_ab = (1/A) sum_c f_a l_b, summed over the contacts whose
contact point lies in it, with f the force on grain i from grain j and l = x_i - x_j the branch vector (dist n):
compressive stress is positive, in the simulation's force unit per d (a 2D stress). Components are taken along
r-hat and theta-hat (theta-hat along the wheel's motion) at each contact point, then averaged over the dump's
blocks; the error is the standard error over blocks (snapshots ~10 paper s apart, taken as independent). Dumps
from production decks before commit fe493f2 hold the normal forces only (postproc.contacts; RunContacts.meta
["tangential"] says which): their sigma_rt and sigma_rr - sigma_tt
lack the frictional part, which carries much of the shear (the tiny preset: 61% of the wheel's torque).

What the chain angle needs from the stress: the compressive principal axis lies at
psi = 1/2 atan2(2 sigma_rt, sigma_rr - sigma_tt) from r-hat toward theta-hat, so chains at 20-30 deg (the paper)
need sigma_rr - sigma_tt = 2 sigma_rt / tan(2 psi), i.e. 1.15-2.4 sigma_rt: a radial normal stress well above
the hoop stress. In a steady annulus with no radial body force the stress obeys d sigma_rr/dR + (sigma_rr -
sigma_tt)/R = 0 (R from the wheel's centre), so that excess is a radial stress gradient, and torque balance
gives sigma_rt R^2 = the wheel's torque / (2 pi) less what the base friction takes up between R_i and R.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from .angles import wrap180

STRESS_COLUMNS = ["r_lo", "r_hi", "n_contacts", "sigma_rr", "sigma_tt", "sigma_rt", "sigma_rr_se", "sigma_tt_se",
                  "sigma_rt_se", "asym", "pressure", "psi_deg", "mu_eff"]


def stress_profile(table: pd.DataFrame, wheel_radius: float, r_edges, n_blocks: int | None = None) -> pd.DataFrame:
    """The contact stress per radial bin, time-averaged over the dump's blocks.

    Parameters
    ----------
    table : pandas.DataFrame
        Contacts as postproc.contacts.contact_table writes them (block, r, n_r, n_t, f_r, f_t, dist); every
        contact counts, the walls' teeth included (their grains are atoms like the others).
    wheel_radius : float
        R_i in d (the bins' area is pi ((R_i + r_hi)^2 - (R_i + r_lo)^2)).
    r_edges : array_like
        Bin edges in r = R - R_i (d), increasing.
    n_blocks : int, optional
        Number of blocks to average over (default: the distinct blocks in table; a block without a contact in a
        bin counts as zero stress there).

    Returns
    -------
    pandas.DataFrame
        One row per bin, STRESS_COLUMNS: r_lo, r_hi (d); n_contacts (per block); sigma_rr, sigma_tt, sigma_rt (the
        symmetric part, force/d) and their standard errors over blocks; asym (the antisymmetric part
        (sum f_r l_t - f_t l_r)/2A, ~0 for grains in rotational balance); pressure (sigma_rr + sigma_tt)/2; psi_deg,
        the compressive principal axis in degrees from r-hat toward theta-hat in (-90, 90]; mu_eff =
        sigma_rt / sigma_rr.
    """
    edges = np.asarray(r_edges, dtype=np.float64)
    nb_bins = edges.size - 1
    blocks = table["block"].to_numpy()
    ub, b_idx = np.unique(blocks, return_inverse=True)
    nbl = int(n_blocks) if n_blocks is not None else ub.size
    k = np.searchsorted(edges, table["r"].to_numpy(np.float64), side="right") - 1
    inside = (k >= 0) & (k < nb_bins)
    k, b_idx = k[inside], b_idx[inside]
    t = table[inside]
    lr, lt = (t["dist"] * t["n_r"]).to_numpy(np.float64), (t["dist"] * t["n_t"]).to_numpy(np.float64)
    fr, ft = t["f_r"].to_numpy(np.float64), t["f_t"].to_numpy(np.float64)
    R_lo, R_hi = wheel_radius + edges[:-1], wheel_radius + edges[1:]
    area = np.pi * (R_hi ** 2 - R_lo ** 2)
    cell = b_idx * nb_bins + k  # (block, bin) of each contact

    def per_block(w):  # (n_blocks, n_bins) sums of w / area
        s = np.bincount(cell, weights=w, minlength=nbl * nb_bins).reshape(nbl, nb_bins)
        return s / area

    srr, stt = per_block(fr * lr), per_block(ft * lt)
    srt, asym = per_block(0.5 * (fr * lt + ft * lr)), per_block(0.5 * (fr * lt - ft * lr))
    se = lambda a: a.std(axis=0, ddof=1) / np.sqrt(nbl) if nbl > 1 else np.full(nb_bins, np.nan)  # noqa: E731
    rr, tt, rt = srr.mean(0), stt.mean(0), srt.mean(0)
    with np.errstate(invalid="ignore", divide="ignore"):
        mu = rt / rr
    return pd.DataFrame(dict(
        r_lo=edges[:-1], r_hi=edges[1:], n_contacts=np.bincount(k, minlength=nb_bins) / max(nbl, 1),
        sigma_rr=rr, sigma_tt=tt, sigma_rt=rt, sigma_rr_se=se(srr), sigma_tt_se=se(stt), sigma_rt_se=se(srt),
        asym=asym.mean(0), pressure=0.5 * (rr + tt), psi_deg=principal_angle(rr, tt, rt), mu_eff=mu))[STRESS_COLUMNS]


def principal_angle(sigma_rr, sigma_tt, sigma_rt) -> np.ndarray:
    """The compressive (major) principal axis of a 2D stress, in degrees from r-hat toward theta-hat, in (-90, 90].

    Parameters
    ----------
    sigma_rr, sigma_tt, sigma_rt : float or array_like
        Stress components (compressive positive), any one unit.

    Returns
    -------
    numpy.ndarray
        psi = 1/2 atan2(2 sigma_rt, sigma_rr - sigma_tt) in degrees, mapped into (-90, 90].
    """
    rr, tt, rt = (np.asarray(x, dtype=np.float64) for x in (sigma_rr, sigma_tt, sigma_rt))
    return wrap180(0.5 * np.degrees(np.arctan2(2 * rt, rr - tt)))


def hoop_ratio_for_angle(mu_eff, psi_deg) -> np.ndarray:
    """sigma_tt/sigma_rr that puts the compressive axis at psi_deg for a stress with sigma_rt = mu_eff sigma_rr.

    From tan(2 psi) = 2 sigma_rt / (sigma_rr - sigma_tt): sigma_tt/sigma_rr = 1 - 2 mu_eff / tan(2 psi).

    Parameters
    ----------
    mu_eff : float or array_like
        sigma_rt / sigma_rr (dimensionless).
    psi_deg : float or array_like
        The wanted principal angle in degrees, in (0, 90) for mu_eff > 0 (below 45 deg the hoop stress is the
        smaller one, above it the larger).

    Returns
    -------
    numpy.ndarray
        sigma_tt / sigma_rr (dimensionless); NaN outside the stated ranges and where the answer is <= 0 (a tensile
        hoop stress, which a packing of grains cannot carry).
    """
    m, p = np.asarray(mu_eff, dtype=np.float64), np.deg2rad(np.asarray(psi_deg, dtype=np.float64))
    ok = (p > 0) & (p < np.pi / 2) & (m > 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        q = 1.0 - 2.0 * m / np.tan(2 * p)
        return np.where(ok & (q > 0), q, np.nan)
