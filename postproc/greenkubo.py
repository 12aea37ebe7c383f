"""Green-Kubo diffusivities from velocity correlations (§VI, Eqs. 10-13).

Units: velocities in d/s, correlations in d^2/s^2, D in d^2/s, times in s.
v(t) = (x(t) - x(t-1)) / dt per frame step (x = r, or the arc coordinate along theta-hat with the
mean flow removed per step at the current radius). A correlation at origin step t belongs to the
bin of the grain's r at the start of that step (as MSD origins do).

Running integrals (trapezoid rule, so the zero lag weighs one half; for uncorrelated steps the
result equals the MSD-slope D, not twice it):
  D_xx(K) = dt [ C_xx(0)/2 + sum_{k=1..K} C_xx(k) ]
  D_rt(K) = dt [ C_rt(0)/2 + sum_{k=1..K} (C_rt(k) + C_tr(k))/2 ]   (symmetrised, Batchelor / Campbell)
with C_xy(k) = <v_x(t) v_y(t + k)>. D is the mean of D(K) over a plateau window (paper: 85-185 s).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from .bootstrap import group_weights, origin_sectors, resample_sums
from .correlate import Field, binned_correlations
from .diffusion import DIFF_COLUMNS, _ci, _shear
from .msd import check_flow_removal, origin_bins, polar_coordinates
from .profile import bin_edges, digitize, velocity_profile
from .tracks import Tracks

# left fields: 0 w*v_r, 1 w*v_t, 2 w ; right: 0 v_r, 1 v_t, 2 m
_VACF_ACC = [[(1, 2, 2)], [(1, 0, 0)], [(1, 1, 1)], [(1, 0, 1)], [(1, 1, 0)]]  # N, rr, tt, rt, tr


@dataclass
class VACFResult:
    """Velocity-correlation sums per bin of r at each step's start, over grains and origins.

    Parameters
    ----------
    edges : numpy.ndarray
        Bin edges, d.
    frame_dt : float
        Time between frames, s.
    sums : numpy.ndarray
        (n_bins, 5, n_lags) sums over all grains: N (pairs), rr, tt, rt, tr (d^2/s^2).
    group_sums : numpy.ndarray
        (n_groups, n_bins, 5, keep_lag + 1) the same per bootstrap unit (azimuthal sector at the origin).
    n : numpy.ndarray
        (n_bins,) distinct grains with an origin in each bin.
    flow_removal : str
        "current", "initial" or "none" (the velocities remove the flow per step unless "none").
    n_frames : int
        Frames of the trajectory (for the plateau detection of short runs).
    """

    edges: np.ndarray
    frame_dt: float
    sums: np.ndarray
    group_sums: np.ndarray
    n: np.ndarray
    flow_removal: str
    n_frames: int = 0

    @property
    def lags(self):
        """Lags, frames (0 .. n_lags - 1)."""
        return np.arange(self.sums.shape[-1])

    @property
    def t(self):
        """Lag times, s."""
        return self.lags * self.frame_dt

    def correlations(self, sums=None) -> dict:
        """Velocity correlations and their running Green-Kubo integrals.

        Parameters
        ----------
        sums : numpy.ndarray or None
            (..., n_bins, 5, n_lags) sums, possibly with leading (bootstrap) axes; None for self.sums.

        Returns
        -------
        dict
            n_pairs, c_rr, c_tt, c_rt (symmetrised) in d^2/s^2 and the running integrals D_rr_run, D_tt_run,
            D_rt_run in d^2/s, each (..., n_bins, n_lags).
        """
        S = self.sums if sums is None else sums
        with np.errstate(invalid="ignore", divide="ignore"):
            N = np.rint(S[..., 0, :])
            inv = np.where(N > 0, 1.0 / np.where(N > 0, N, 1), np.nan)
            c = {k: S[..., i, :] * inv for i, k in ((1, "rr"), (2, "tt"), (3, "rt"), (4, "tr"))}
        dt = self.frame_dt
        out = dict(n_pairs=N, c_rr=c["rr"], c_tt=c["tt"], c_rt=0.5 * (c["rt"] + c["tr"]))
        for k in ("rr", "tt", "rt"):
            cc = out[f"c_{k}"]
            run = dt * (np.cumsum(cc, axis=-1) - 0.5 * cc[..., :1])
            out[f"D_{k}_run"] = run
        return out

    def table(self) -> pd.DataFrame:
        """Tidy velocity-correlation table, one row per (bin, lag).

        Returns
        -------
        pandas.DataFrame
            r_lo, r_hi (d), n, lag (frames), t (s), n_pairs, c_rr, c_tt, c_rt (d^2/s^2), D_rr_run, D_tt_run,
            D_rt_run (d^2/s).
        """
        c = self.correlations()
        nb, L = c["c_rr"].shape
        rep = lambda a: np.repeat(a, L)
        d = dict(r_lo=rep(self.edges[:-1]), r_hi=rep(self.edges[1:]), n=rep(self.n), lag=np.tile(self.lags, nb),
                 t=np.tile(self.t, nb), n_pairs=c["n_pairs"].ravel().astype(np.int64))
        for k in ("c_rr", "c_tt", "c_rt", "D_rr_run", "D_tt_run", "D_rt_run"):
            d[k] = c[k].ravel()
        return pd.DataFrame(d)


def compute_vacf(tracks: Tracks, bin_width: float = 1.0, edges: np.ndarray | None = None,
                 profile: pd.DataFrame | None = None, flow_removal: str = "current", max_lag: int | None = None,
                 keep_lag: int | None = None, n_groups: int = 32, mem_bytes: float = 4e8,
                 pc: dict | None = None, groups: np.ndarray | None = None, threads: int | None = None) -> VACFResult:
    """Velocity auto/cross-correlations per bin over grains and origins (FFT, float64), see module docstring.

    Parameters
    ----------
    tracks : Tracks
        Polar tracks whose step velocities are correlated (r in d, theta in rad, frame_dt in s).
    bin_width, edges : float, numpy.ndarray or None
        Width of the initial-r bins (d), or the explicit bin edges (d) that override it.
    profile : pandas.DataFrame or None
        velocity_profile table (computed on the same edges if None and the flow is removed; postproc.analysis
        passes a finer one for "current" removal, AnalysisParameters.flow_bin_width, since 1 d bins bias D_rt).
    flow_removal : str
        "current" (default) or "initial" remove the mean flow per step at the current radius (a per-lag
        subtraction is not a velocity); "none" keeps it.
    max_lag : int or None
        Longest lag, frames (default n_frames - 2).
    keep_lag : int or None
        Lags kept per bootstrap unit, frames (default up to 185 s).
    n_groups : int
        Azimuthal sectors that carry the bootstrap (bootstrap.origin_sectors).
    mem_bytes, threads : float, int or None
        Kernel memory (bytes); threads of the kernel and grain blocks (default: postproc.threads; same sums).
    pc : dict or None
        polar_coordinates of tracks with flow removal "current" ("none" when flow_removal is "none"), if
        already computed.
    groups : numpy.ndarray or None
        Bootstrap unit in 0..n_groups-1 of each grain (n_grains,) or of each (step start, grain) pair
        (n_frames - 1, n_grains) (default: the grain's azimuthal sector at the step's start,
        bootstrap.origin_sectors).

    Returns
    -------
    VACFResult
        The correlation sums (d^2/s^2 times pairs) per bin and lag, over all grains and per group.
    """
    check_flow_removal(flow_removal)
    T = tracks.n_frames
    if T < 3:
        raise ValueError(f"Green-Kubo needs >= 3 frames, got {T}")
    if edges is None:
        edges = bin_edges(tracks.r, bin_width)
    nb = len(edges) - 1
    mode = "none" if flow_removal == "none" else "current"
    if profile is None and mode == "current":
        profile = velocity_profile(tracks, edges=edges)
    if pc is None:
        pc = polar_coordinates(tracks, profile, mode, threads=threads)
    ok = pc["valid"][1:] & pc["valid"][:-1]
    every = bool(ok.all())
    m = np.broadcast_to(np.float64(1.0), ok.shape) if every else ok.astype(np.float64)
    dt = tracks.frame_dt

    def velocity(x, *w):  # (x[t+1] - x[t]) / dt * m per grain row (x * 1 == x: no product when every step is valid)
        v = np.diff(x, axis=1)
        v /= dt
        if w:
            v *= w[0]
        return v

    vr, vt = (Field(velocity, pc[k], *([] if every else [m])) for k in ("r", "s"))
    if every:  # the bin of r at each step's start: the MSD origins' bins without the last frame
        bins = origin_bins(tracks, pc, edges, threads)[:-1]
    else:
        bins = digitize(np.where(ok, tracks.r[:-1], np.nan), edges)
    max_lag = T - 2 if max_lag is None else int(min(max(max_lag, 1), T - 2))
    if keep_lag is None:
        keep_lag = int(np.ceil(185.0 / tracks.frame_dt)) + 1
    keep_lag = int(min(max(keep_lag, 1), max_lag))
    if groups is None:
        groups = origin_sectors(tracks.theta[:-1], n_groups)
    ng = max(1, int(n_groups))
    total, per_group, visits = binned_correlations(bins, [vr, vt, m], [vr, vt, m], _VACF_ACC, nb, max_lag, keep_lag,
                                                   groups, ng, mem_bytes, threads=threads)
    return VACFResult(edges=np.asarray(edges, float), frame_dt=tracks.frame_dt, sums=total, group_sums=per_group,
                      n=visits, flow_removal=flow_removal, n_frames=T)


def plateau_window(res: VACFResult, window=(85.0, 185.0)) -> tuple:
    """The plateau window (s): `window` when the correlations reach its end, else one detected.

    Detection (short runs): t0 = twice the first lag at which the all-bin correlation c_rr + c_tt reaches zero
    (at least 2 frames); t1 = t0 + min(window width, 0.2 x run length) (the paper's window ends at ~0.2 of its
    1000 s run), at least t0 + 2 frames and at most the longest lag.

    Parameters
    ----------
    res : VACFResult
        The correlation sums.
    window : (float, float)
        Requested plateau window (T0, T1), s, 0 <= T0 < T1.

    Returns
    -------
    tuple of float
        (t0, t1), s.
    """
    t0, t1 = float(window[0]), float(window[1])
    if not (0 <= t0 < t1):
        raise ValueError(f"gk_window must satisfy 0 <= T0 < T1 (s), got {window}")
    tmax = res.t[-1]
    if tmax >= t1 - 1e-9:
        return t0, t1
    S = res.sums.sum(0)
    with np.errstate(invalid="ignore", divide="ignore"):
        c = (S[1] + S[2]) / S[0]
    nz = np.nonzero(~(c[1:] > 0))[0]
    lag0 = (nz[0] + 1) if nz.size else max(1, len(c) // 10)
    dt = res.frame_dt
    a = max(2 * lag0, 2) * dt
    run = (res.n_frames or res.sums.shape[-1] + 1) * dt
    b = min(a + max(min(t1 - t0, 0.2 * run), 2 * dt), tmax)
    if b < a + 2 * dt:
        a = max(dt, tmax / 2)
        b = tmax
    return float(a), float(b)


def gk_tensor(res: VACFResult, window, sums=None) -> np.ndarray:
    """Green-Kubo D per bin: the running integrals averaged over the lags with t in window.

    Parameters
    ----------
    res : VACFResult
        The correlation sums.
    window : (float, float)
        Plateau window (t0, t1), s.
    sums : numpy.ndarray or None
        (..., n_bins, 5, n_lags) sums to use instead of res.sums (bootstrap resamples).

    Returns
    -------
    numpy.ndarray
        (..., n_bins, 3) D_rr, D_tt, D_rt, d^2/s.
    """
    c = res.correlations(sums)
    L = c["c_rr"].shape[-1]
    t = res.t[:L]
    w = (t >= window[0] - 1e-9) & (t <= window[1] + 1e-9)
    with np.errstate(invalid="ignore"):
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            return np.stack([np.nanmean(c[f"D_{k}_run"][..., w], axis=-1) if w.any() else
                             np.full(c["c_rr"].shape[:-1], np.nan) for k in ("rr", "tt", "rt")], axis=-1)


def gk_bootstrap_tensors(res: VACFResult, window=(85.0, 185.0), n_boot: int = 200, seed: int = 0) -> np.ndarray:
    """Joint bootstrap of the Green-Kubo D: the units (azimuthal sectors at each origin) drawn once for all bins.

    Each resample takes the plateau means of the resampled correlations, so means and fits over bins can take
    their CIs from the same draws (bootstrap.samples_table, report.bin_means).

    Parameters
    ----------
    res : VACFResult
        The correlation sums with their per-unit sums (compute_vacf).
    window : (float, float)
        Requested plateau window (T0, T1), s (see plateau_window).
    n_boot, seed : int
        Number of resamples; seed of their random generator.

    Returns
    -------
    numpy.ndarray
        (n_boot, n_bins, 3) D_rr, D_tt, D_rt in d^2/s; all NaN when there are fewer than 2 units or the units keep
        fewer lags than the window needs, NaN in bins present in fewer than 2 units.
    """
    w = plateau_window(res, window)
    G = res.group_sums.shape[0]
    Lg = res.group_sums.shape[-1]
    if n_boot <= 0 or G < 2 or res.t[Lg - 1] < w[1] - 1e-9:
        return np.full((max(n_boot, 0), len(res.n), 3), np.nan)
    k = group_weights(res.group_sums, n_boot, seed)
    samples = np.concatenate([gk_tensor(res, w, resample_sums(k[i:i + 50], res.group_sums))
                              for i in range(0, n_boot, 50)])
    present = (res.group_sums[:, :, 0, :].sum(-1) > 0).sum(0)
    samples[:, present < 2] = np.nan
    return samples


def green_kubo_table(res: VACFResult, window=(85.0, 185.0), profile: pd.DataFrame | None = None,
                     n_boot: int = 200, seed: int = 0, ci: float = 0.95, min_grains: int = 3,
                     samples: np.ndarray | None = None) -> pd.DataFrame:
    """Green-Kubo D per bin (DIFF_COLUMNS + gk_t0, gk_t1), CIs by bootstrap over azimuthal sectors at each origin.

    Parameters
    ----------
    res : VACFResult
        The correlation sums.
    window : (float, float)
        Plateau window (T0, T1), s (detected when the run is shorter, see plateau_window).
    profile : pandas.DataFrame or None
        velocity_profile table, for the shear_rate column (1/s).
    n_boot : int
        Bootstrap resamples when `samples` is not given (0: no CIs).
    seed : int
        Seed of the bootstrap.
    ci : float
        Confidence level of the intervals (0.95: 95%).
    min_grains : int
        Bins with fewer distinct grains are NaN.
    samples : numpy.ndarray or None
        Precomputed joint resamples (n_boot, n_bins, 3) in d^2/s (gk_bootstrap_tensors).

    Returns
    -------
    pandas.DataFrame
        r_lo, r_hi (d), n, shear_rate (1/s), D_rr, D_tt, D_rt with _lo/_hi CIs (d^2/s), gk_t0, gk_t1 (s).
    """
    w = plateau_window(res, window)
    D = gk_tensor(res, w)
    if samples is None:
        samples = gk_bootstrap_tensors(res, window, n_boot, seed)
    lo = hi = np.full_like(D, np.nan)
    if len(samples) and np.isfinite(samples).any():
        lo, hi = _ci(samples, ci)
    tab = pd.DataFrame(dict(r_lo=res.edges[:-1], r_hi=res.edges[1:], n=res.n))
    tab["shear_rate"] = _shear(tab, profile)
    sparse = res.n < min_grains
    for i, c in enumerate(("rr", "tt", "rt")):
        tab[f"D_{c}"] = np.where(sparse, np.nan, D[:, i])
        tab[f"D_{c}_lo"] = np.where(sparse, np.nan, lo[:, i])
        tab[f"D_{c}_hi"] = np.where(sparse, np.nan, hi[:, i])
    tab["gk_t0"], tab["gk_t1"] = w
    return tab[DIFF_COLUMNS + ["gk_t0", "gk_t1"]]


def green_kubo(tracks: Tracks, window=(85.0, 185.0), bin_width: float = 1.0, flow_removal: str = "current",
               n_boot: int = 200, seed: int = 0, **kw) -> pd.DataFrame:
    """Green-Kubo diffusivity table straight from Tracks (see green_kubo_table).

    Parameters
    ----------
    tracks : Tracks
        Polar tracks (r in d, theta in rad, frame_dt in s).
    window : (float, float)
        Plateau window, s.
    bin_width : float
        Width of the r bins, d.
    flow_removal : str
        "current", "initial" or "none".
    n_boot : int
        Bootstrap resamples.
    seed : int
        Seed of the bootstrap.
    **kw : dict
        Further arguments of compute_vacf.

    Returns
    -------
    pandas.DataFrame
        The green_kubo_table (D in d^2/s, window in s).
    """
    edges = bin_edges(tracks.r, bin_width)
    profile = velocity_profile(tracks, edges=edges)
    keep = int(np.ceil(window[1] / tracks.frame_dt)) + 1
    res = compute_vacf(tracks, edges=edges, profile=profile, flow_removal=flow_removal, keep_lag=keep, **kw)
    return green_kubo_table(res, window, profile, n_boot, seed)
