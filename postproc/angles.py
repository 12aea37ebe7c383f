"""Angular dependence of the diffusivity, D_phiphi(phi), and the angle of minimum diffusivity phi_min (§V).

Units: angles in degrees, phi measured from r-hat toward theta-hat (along the wheel's motion); D in d^2/s.
Projecting every step's (dr, ds) onto the axis at phi and fitting the MSD slope is linear in the
MSDs, so it equals the tensor projection exactly:
    D_phiphi(phi) = D_rr cos^2(phi) + D_tt sin^2(phi) + D_rt sin(2 phi).
phi_min is found both as the paper does (parabola fitted to D_phiphi within +-30 deg of the sampled
minimum, period 180 deg) and exactly (the tensor's minor eigenvector). Angles live in (-90, 90].
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from .diffusion import _ci

PHI_GRID = np.arange(-90.0, 90.0 + 1e-9, 5.0)


def d_phiphi(D_rr, D_tt, D_rt, phi_deg) -> np.ndarray:
    """D_phiphi = D_rr cos^2(phi) + D_tt sin^2(phi) + D_rt sin(2 phi), the diffusivity along the axis at phi.

    Parameters
    ----------
    D_rr, D_tt, D_rt : float or array_like
        Tensor components in d^2/s (broadcast together, shape S).
    phi_deg : float or array_like
        Angles in degrees from r-hat toward theta-hat (shape P).

    Returns
    -------
    numpy.ndarray
        D_phiphi in d^2/s, shape S + P.
    """
    p = np.deg2rad(np.asarray(phi_deg, dtype=np.float64))
    a = lambda x: np.asarray(x, dtype=np.float64)[..., None]
    return a(D_rr) * np.cos(p) ** 2 + a(D_tt) * np.sin(p) ** 2 + a(D_rt) * np.sin(2 * p)


def wrap180(phi_deg):
    """Map angles (deg) into (-90, 90], the period of a diffusion tensor's angular dependence.

    Parameters
    ----------
    phi_deg : float or array_like
        Angles in degrees.

    Returns
    -------
    numpy.ndarray
        The same angles in degrees, in (-90, 90].
    """
    x = np.asarray(phi_deg, dtype=np.float64)
    return 90.0 - np.mod(90.0 - x, 180.0)


def phi_min_exact(D_rr, D_tt, D_rt) -> np.ndarray:
    """Angle of the tensor's minor axis (its minor eigenvector), the exact phi_min.

    Parameters
    ----------
    D_rr, D_tt, D_rt : float or array_like
        Tensor components in d^2/s (broadcast together).

    Returns
    -------
    numpy.ndarray
        phi_min in degrees from r-hat toward theta-hat, in (-90, 90]; NaN for NaN or isotropic tensors.
    """
    D_rr, D_tt, D_rt = (np.asarray(x, dtype=np.float64) for x in (D_rr, D_tt, D_rt))
    phi_max = 0.5 * np.degrees(np.arctan2(2 * D_rt, D_rr - D_tt))
    iso = (np.abs(D_rr - D_tt) < 1e-15 * (np.abs(D_rr) + np.abs(D_tt))) & (np.abs(D_rt) < 1e-300)
    out = wrap180(phi_max + 90.0)
    return np.where(iso | ~np.isfinite(phi_max), np.nan, out)


def rt_for_phi_min(tt_over_rr, phi_deg) -> np.ndarray:
    """D_rt/D_rr that puts the minor axis at phi_deg for a tensor with the given D_tt/D_rr.

    phi_min_exact's inverse at a fixed ratio: -(D_tt/D_rr - 1) tan(2 phi) / 2, from dD_phiphi/dphi = 0.

    Parameters
    ----------
    tt_over_rr : float or array_like
        D_tt/D_rr (dimensionless, > 1: the tangential axis is the major one).
    phi_deg : float or array_like
        The wanted phi_min in degrees, in (-45, 45).

    Returns
    -------
    numpy.ndarray
        D_rt/D_rr (dimensionless; negative for phi > 0); NaN outside the stated ranges.
    """
    q, p = np.asarray(tt_over_rr, dtype=np.float64), np.deg2rad(np.asarray(phi_deg, dtype=np.float64))
    ok = (q > 1.0) & (np.abs(p) < np.pi / 4)
    return np.where(ok, -(q - 1.0) * np.tan(2 * p) / 2.0, np.nan)


def ratio_for_phi_min(rt_over_rr, phi_deg) -> np.ndarray:
    """D_tt/D_rr that puts the minor axis at phi_deg for a tensor with the given D_rt/D_rr.

    phi_min_exact's inverse at a fixed off-diagonal: 1 - 2 (D_rt/D_rr) / tan(2 phi).

    Parameters
    ----------
    rt_over_rr : float or array_like
        D_rt/D_rr (dimensionless; its sign must be opposite to phi's).
    phi_deg : float or array_like
        The wanted phi_min in degrees, in (-45, 45), not 0.

    Returns
    -------
    numpy.ndarray
        D_tt/D_rr (dimensionless, > 1); NaN where no ratio does it (D_rt of phi's sign, or phi outside the range).
    """
    c, p = np.asarray(rt_over_rr, dtype=np.float64), np.deg2rad(np.asarray(phi_deg, dtype=np.float64))
    ok = (np.abs(p) < np.pi / 4) & (p != 0) & (c * p < 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(ok, 1.0 - 2.0 * c / np.tan(2 * p), np.nan)


def phi_min_parabola(phi_deg: np.ndarray, D: np.ndarray, half_width: float = 30.0) -> np.ndarray:
    """The paper's phi_min: vertex of a parabola fitted to D(phi) within +-half_width of the grid minimum.

    D is treated as 180-periodic, so the window may wrap past +-90 deg.

    Parameters
    ----------
    phi_deg : numpy.ndarray
        Angles (P,) in degrees from r-hat toward theta-hat, covering a 180 deg period.
    D : numpy.ndarray
        D_phiphi (..., P) in d^2/s at those angles.
    half_width : float
        Half-width of the fitting window around the sampled minimum, in degrees.

    Returns
    -------
    numpy.ndarray
        phi_min (...) in degrees, in (-90, 90]; NaN where D has NaN or the parabola opens downward.
    """
    phi = np.asarray(phi_deg, dtype=np.float64)
    D = np.asarray(D, dtype=np.float64)
    # one period of distinct angles (the grid may hold both -90 and 90)
    key = np.round(wrap180(phi), 9)
    _, first = np.unique(key, return_index=True)
    first = np.sort(first)
    ph, y = wrap180(phi[first]), D[..., first]
    order = np.argsort(ph)
    ph, y = ph[order], y[..., order]
    P = ph.size
    flat = y.reshape(-1, P)
    out = np.full(flat.shape[0], np.nan)
    good = np.all(np.isfinite(flat), axis=1)
    step = np.diff(ph)
    uniform = P >= 3 and np.allclose(step, step[0]) and np.isclose(P * step[0], 180.0)
    if uniform and good.any():
        j = np.argmin(np.where(good[:, None], flat, 0.0), axis=1)
        h = int(np.floor(half_width / step[0] + 1e-9))
        h = min(h, (P - 1) // 2)
        off = np.arange(-h, h + 1)
        x = off * step[0]
        yy = np.take_along_axis(flat, (j[:, None] + off[None, :]) % P, axis=1)
        coef = np.linalg.pinv(np.vander(x, 3)) @ yy.T  # (3, n): c2, c1, c0
        c2, c1 = coef[0], coef[1]
        with np.errstate(invalid="ignore", divide="ignore"):
            vert = wrap180(ph[j] - c1 / (2 * c2))
        out = np.where(good & (c2 > 0), vert, np.nan)
    elif good.any():
        for i in np.nonzero(good)[0]:
            j = int(np.argmin(flat[i]))
            dphi = wrap180(ph - ph[j])
            sel = np.abs(dphi) <= half_width + 1e-9
            if sel.sum() < 3:
                continue
            c2, c1, _ = np.polyfit(dphi[sel], flat[i, sel], 2)
            if c2 > 0:
                out[i] = wrap180(ph[j] - c1 / (2 * c2))
    return out.reshape(D.shape[:-1])


def _circ_ci(samples_deg, center_deg, ci):
    """Percentile CI of 180-periodic angles, unwrapped around center."""
    d = wrap180(samples_deg - center_deg[None, :])
    lo, hi = _ci(d, ci)
    return center_deg + lo, center_deg + hi


def angles_table(diff: pd.DataFrame, phis=PHI_GRID, samples: np.ndarray | None = None, ci: float = 0.95) -> pd.DataFrame:
    """D_phiphi per (bin, phi) with bootstrap CIs.

    Parameters
    ----------
    diff : pandas.DataFrame
        A diffusivity table: r_lo, r_hi (d), n and D_rr, D_tt, D_rt (d^2/s) per bin.
    phis : array_like
        Angles in degrees from r-hat toward theta-hat (default every 5 deg from -90 to 90).
    samples : numpy.ndarray, optional
        Bootstrap tensors (n_boot, n_bins, 3) in d^2/s for the CIs; without them the CIs are NaN.
    ci : float
        Confidence level of the percentile CIs (0.95 = 95%).

    Returns
    -------
    pandas.DataFrame
        One row per (bin, phi): r_lo, r_hi (d), n, phi_deg (deg), D_phiphi, D_phiphi_lo, D_phiphi_hi (d^2/s).
    """
    phis = np.asarray(phis, dtype=np.float64)
    D = d_phiphi(diff["D_rr"], diff["D_tt"], diff["D_rt"], phis)  # (bins, P)
    lo = hi = np.full_like(D, np.nan)
    if samples is not None and samples.shape[0]:
        lo, hi = _ci(d_phiphi(samples[..., 0], samples[..., 1], samples[..., 2], phis), ci)
    nb, P = D.shape
    rep = lambda a: np.repeat(np.asarray(a), P)
    return pd.DataFrame(dict(r_lo=rep(diff["r_lo"]), r_hi=rep(diff["r_hi"]), n=rep(diff["n"]),
                             phi_deg=np.tile(phis, nb), D_phiphi=D.ravel(), D_phiphi_lo=lo.ravel(),
                             D_phiphi_hi=hi.ravel()))


def phi_min_table(diff: pd.DataFrame, samples: np.ndarray | None = None, phis=PHI_GRID, half_width: float = 30.0,
                  ci: float = 0.95) -> pd.DataFrame:
    """phi_min per bin, the paper's (parabola) and the exact (tensor) one, with bootstrap CIs and the anisotropy.

    Parameters
    ----------
    diff : pandas.DataFrame
        A diffusivity table: r_lo, r_hi (d), n and D_rr, D_tt, D_rt (d^2/s) per bin.
    samples : numpy.ndarray, optional
        Bootstrap tensors (n_boot, n_bins, 3) in d^2/s for the CIs; without them the CIs are NaN.
    phis : array_like
        Angles in degrees at which D_phiphi is sampled for the parabola fit.
    half_width : float
        Half-width of the parabola's fitting window, in degrees.
    ci : float
        Confidence level of the percentile CIs (0.95 = 95%).

    Returns
    -------
    pandas.DataFrame
        One row per bin: r_lo, r_hi (d), n, phi_min_deg, phi_min_lo, phi_min_hi (parabola, deg), phi_min_exact_deg,
        phi_min_exact_lo, phi_min_exact_hi (tensor, deg), D_min, D_max (tensor eigenvalues, d^2/s) and anisotropy
        (D_max - D_min)/(D_max + D_min) (dimensionless).
    """
    phis = np.asarray(phis, dtype=np.float64)
    Drr, Dtt, Drt = (diff[c].to_numpy(np.float64) for c in ("D_rr", "D_tt", "D_rt"))
    par = phi_min_parabola(phis, d_phiphi(Drr, Dtt, Drt, phis), half_width)
    ex = phi_min_exact(Drr, Dtt, Drt)
    nb = len(diff)
    plo = phi = elo = ehi = np.full(nb, np.nan)
    if samples is not None and samples.shape[0]:
        sp = phi_min_parabola(phis, d_phiphi(samples[..., 0], samples[..., 1], samples[..., 2], phis), half_width)
        se = phi_min_exact(samples[..., 0], samples[..., 1], samples[..., 2])
        plo, phi = _circ_ci(sp, par, ci)
        elo, ehi = _circ_ci(se, ex, ci)
    mean = 0.5 * (Drr + Dtt)
    half = np.sqrt((0.5 * (Drr - Dtt)) ** 2 + Drt ** 2)
    with np.errstate(invalid="ignore", divide="ignore"):
        aniso = half / mean
    return pd.DataFrame(dict(r_lo=diff["r_lo"].to_numpy(), r_hi=diff["r_hi"].to_numpy(), n=diff["n"].to_numpy(),
                             phi_min_deg=par, phi_min_lo=plo, phi_min_hi=phi, phi_min_exact_deg=ex,
                             phi_min_exact_lo=elo, phi_min_exact_hi=ehi, D_min=mean - half, D_max=mean + half,
                             anisotropy=aniso))
