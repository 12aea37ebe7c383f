"""Correlated motion (§VII): Lévy-like flights and transient vortices.

Units: lengths in d, times in paper seconds, angles in rad unless named *_deg. r is the distance
from the wheel surface; s the arc length along theta-hat (the wheel's motion).

Lévy flights. Displacements over non-overlapping windows of `window_s` seconds, with the mean flow
at the grain's current r removed step by step (postproc.msd.polar_coordinates, "current"): radial
|dr|, tangential |ds| and total |d|. Their tails are fitted by a power law P(L) ~ L^-alpha for L >= L_min
and tested against exponential and gaussian tails (postproc.power_law_tail); a Lévy flight in the paper's sense
needs alpha < 3 (infinite variance).

Vortices: postproc.vortices.
"""
from __future__ import annotations

import numpy as np
import pandas as pd
from scipy import ndimage

from .power_law_tail import fit_power_law_tail
from .tracks import Tracks

TAIL_COLUMNS = ["window_s", "component", "n", "n_tail", "L_min", "alpha", "alpha_se", "ks_D", "ks_p",
                "z_exp", "p_exp", "z_gauss", "p_gauss", "lambda_exp", "sigma_gauss", "power_law", "levy"]


def _profile(tracks, profile):
    if profile is None:
        from .profile import velocity_profile

        profile = velocity_profile(tracks)
    return profile


def fluctuating_coordinates(tracks: Tracks, profile: pd.DataFrame | None = None, flow_removal: str = "current"):
    """Each grain's r, flow-removed arc length s and theta, frames x grains (postproc.msd.polar_coordinates).

    Parameters
    ----------
    tracks : Tracks
        Grain trajectories (r in d, times in s).
    profile : pandas.DataFrame, optional
        Velocity profile used to remove the mean flow (computed from tracks when needed and not given).
    flow_removal : str
        "current" (the flow at the grain's current r, step by step) or "initial" (see postproc.msd).

    Returns
    -------
    dict
        r (d), s (d, arc length along theta-hat with the mean flow removed), theta (rad, NaN set to 0) and valid
        (bool), each (n_frames, n_grains).
    """
    from .msd import polar_coordinates

    pc = polar_coordinates(tracks, _profile(tracks, profile) if flow_removal == "current" else profile, flow_removal)
    th = np.nan_to_num(tracks.theta)
    return dict(r=pc["r"], s=pc["s"], theta=th, valid=pc["valid"])


# ----------------------------------------------------------------------------- Lévy flights


def window_displacements(tracks: Tracks, window_s: float, profile: pd.DataFrame | None = None,
                         r_range=None, flow_removal: str = "current", coords: dict | None = None) -> pd.DataFrame:
    """Displacements over non-overlapping windows of window_s seconds, with the mean flow removed.

    Windows with either end missing are dropped.

    Parameters
    ----------
    tracks : Tracks
        Grain trajectories (r in d, times in s).
    window_s : float
        Window length in s (rounded to whole frames).
    profile : pandas.DataFrame, optional
        Velocity profile for the flow removal (computed when not given).
    r_range : sequence of two floats, optional
        (lo, hi) of the window's starting r, in d (default all).
    flow_removal : str
        "current" or "initial" (see postproc.msd).
    coords : dict, optional
        Precomputed fluctuating_coordinates (then profile and flow_removal are not used).

    Returns
    -------
    pandas.DataFrame
        One row per (grain, window): grain (column index), t0 (s), r0 (d), dr, ds, d = |(dr, ds)| (d).

    Raises
    ------
    ValueError
        When window_s is shorter than a frame or not shorter than the run.
    """
    k = int(round(window_s / tracks.frame_dt))
    if k < 1 or k >= tracks.n_frames:
        raise ValueError(f"window_s must be in [{tracks.frame_dt:g}, {(tracks.n_frames - 1) * tracks.frame_dt}] s "
                         f"(one frame to the run), got {window_s}")
    c = coords or fluctuating_coordinates(tracks, profile, flow_removal)
    a = np.arange(0, tracks.n_frames - k, k)
    r0, r1 = c["r"][a], c["r"][a + k]
    ds = c["s"][a + k] - c["s"][a]
    ok = c["valid"][a] & c["valid"][a + k]
    if r_range is not None:
        ok &= (r0 >= r_range[0]) & (r0 < r_range[1])
    g = np.broadcast_to(np.arange(tracks.n_grains), r0.shape)
    t0 = np.broadcast_to((a * tracks.frame_dt)[:, None], r0.shape)
    dr = r1 - r0
    return pd.DataFrame(dict(grain=g[ok], t0=t0[ok], r0=r0[ok], dr=dr[ok], ds=ds[ok], d=np.hypot(dr, ds)[ok]))


def levy_tail_table(tracks: Tracks, windows_s=(1.0, 5.0, 25.0), r_range=(2.5, 6.5), profile=None,
                    n_boot: int = 200, seed: int = 0, min_tail: int = 50) -> pd.DataFrame:
    """Tail fits of |dr|, |ds|, |d| over each window length, for grains starting in r_range.

    Windows longer than the run are skipped.

    Parameters
    ----------
    tracks : Tracks
        Grain trajectories (r in d, times in s).
    windows_s : sequence of float
        Window lengths in s.
    r_range : sequence of two floats
        (lo, hi) of the windows' starting r, in d.
    profile : pandas.DataFrame, optional
        Velocity profile for the flow removal (computed when not given).
    n_boot : int
        Bootstrap resamples for each KS p-value.
    seed : int
        Seed of the bootstraps.
    min_tail : int
        Fewest samples in a fitted tail.

    Returns
    -------
    pandas.DataFrame
        TAIL_COLUMNS, one row per (window, component r / theta / total); lengths in d, window_s in s.
    """
    coords = fluctuating_coordinates(tracks, profile)
    rows = []
    for w in windows_s:
        k = int(round(w / tracks.frame_dt))
        if k < 1 or k >= tracks.n_frames:
            continue
        disp = window_displacements(tracks, w, r_range=r_range, coords=coords)
        for comp, col in (("r", "dr"), ("theta", "ds"), ("total", "d")):
            res = fit_power_law_tail(np.abs(disp[col].to_numpy()), n_boot=n_boot, seed=seed, min_tail=min_tail)
            rows.append(dict(window_s=float(w), component=comp, **res))
    return pd.DataFrame(rows, columns=TAIL_COLUMNS)


def tangential_displacement(tracks: Tracks) -> np.ndarray:
    """Raw tangential displacement from frame 0: the cumulative sum of R_mid dtheta over the steps.

    Parameters
    ----------
    tracks : Tracks
        Grain trajectories (r in d, theta in rad), the mean flow still in them;
        a step with an end missing adds nothing.

    Returns
    -------
    numpy.ndarray
        (n_frames, n_grains) arc length along theta-hat in d (mean flow not removed; invalid steps count 0).
    """
    from .profile import steps

    st = steps(tracks)
    ds = np.where(st["valid"], st["R_mid"] * st["dtheta"], 0.0)
    out = np.zeros((tracks.n_frames, tracks.n_grains))
    np.cumsum(ds, axis=0, out=out[1:])
    return out


def levy_trajectories(tracks: Tracks, targets=(2.5, 3.0, 3.5, 4.0, 4.5, 5.5, 6.5), smooth_s: float = 5.0,
                      tolerance: float = 0.25, t_range=None) -> pd.DataFrame:
    """Fig. 19C data: one grain per target r and its tangential displacement vs time, with a running mean.

    Candidates are grains with no gaps in t_range whose mean r is within `tolerance` of the target (the nearest
    grain if none). Among them the one with the largest excess kurtosis of its smoothed 1-frame increments is chosen
    (flight-like: long flat stretches and jumps), mirroring the paper's choice "to elucidate Lévy-like behaviour".

    Parameters
    ----------
    tracks : Tracks
        Grain trajectories (r in d, times in s).
    targets : sequence of float
        Target mean r of the grains, in d.
    smooth_s : float
        Width of the running mean, in s.
    tolerance : float
        Largest distance of a candidate's mean r from the target, in d.
    t_range : sequence of two floats, optional
        (t0, t1) time range in s (default the whole run).

    Returns
    -------
    pandas.DataFrame
        Columns target_r (d), grain (column index), id, r_mean (d), t (s), s (d, raw arc length from the window
        start), s_smooth (d).

    Raises
    ------
    ValueError
        When smooth_s < 0.
    """
    from scipy.stats import kurtosis

    if not (smooth_s >= 0):
        raise ValueError(f"smooth_s must be >= 0 s, got {smooth_s}")
    f0, f1 = 0, tracks.n_frames
    if t_range is not None:
        f0 = max(0, int(np.floor(t_range[0] / tracks.frame_dt)))
        f1 = min(tracks.n_frames, int(np.floor(t_range[1] / tracks.frame_dt)) + 1)
    S = tangential_displacement(tracks)[f0:f1]
    S = S - S[0]
    r = tracks.r[f0:f1]
    full = np.all(np.isfinite(r) & np.isfinite(tracks.theta[f0:f1]), axis=0)
    rm = np.where(full, np.nanmean(np.where(np.isfinite(r), r, np.nan), axis=0), np.nan)
    k = max(1, int(round(smooth_s / tracks.frame_dt)))
    Ss = ndimage.uniform_filter1d(S, size=k, axis=0, mode="nearest") if k > 1 else S
    inc = np.diff(Ss, axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            kurt = kurtosis(inc, axis=0, nan_policy="omit") if inc.shape[0] > 3 else np.zeros(tracks.n_grains)
    kurt = np.nan_to_num(np.asarray(kurt, float), nan=-np.inf)
    t = np.arange(f0, f1) * tracks.frame_dt
    rows = []
    used = set()
    for tr in targets:
        dist = np.abs(rm - tr)
        cand = np.where((dist <= tolerance) & np.isfinite(dist))[0]
        cand = np.array([c for c in cand if c not in used], int)
        if cand.size:
            g = int(cand[np.argmax(kurt[cand])])
        else:
            dd = np.where(np.isfinite(dist), dist, np.inf)
            dd[list(used)] = np.inf
            if not np.isfinite(dd.min()):
                continue
            g = int(np.argmin(dd))
        used.add(g)
        rows.append(pd.DataFrame(dict(target_r=tr, grain=g, id=tracks.ids[g], r_mean=rm[g], t=t, s=S[:, g],
                                      s_smooth=Ss[:, g])))
    cols = ["target_r", "grain", "id", "r_mean", "t", "s", "s_smooth"]
    return pd.concat(rows, ignore_index=True) if rows else pd.DataFrame(columns=cols)


def band_trajectories(tracks: Tracks, duration_s: float | None = None, r_max: float = 8.0, t0: float = 0.0,
                      sector_d: float | None = None) -> dict:
    """Fig. 19A data: unwrapped trajectories x = R_i (theta - theta_ref) along the wheel and y = r.

    Grains whose starting r < r_max and (if sector_d) whose starting x lies in [0, sector_d), followed for duration_s
    from t0.

    Parameters
    ----------
    tracks : Tracks
        Grain trajectories (r in d, theta in rad, times in s).
    duration_s : float, optional
        How long to follow them, in s (default the rest of the run).
    r_max : float
        Largest starting r, in d.
    t0 : float
        Start time, in s.
    sector_d : float, optional
        Width of the starting sector along the wheel, in d (default all of it).

    Returns
    -------
    dict
        x, y: (frames, selected grains) in d; t: (frames,) in s; grains: the selected column indices.

    Raises
    ------
    ValueError
        When t0 is outside the run.
    """
    f0 = int(round(t0 / tracks.frame_dt))
    if not (0 <= f0 < tracks.n_frames - 1):
        raise ValueError(f"t0 must be in [0, {(tracks.n_frames - 2) * tracks.frame_dt}] s, got {t0}")
    f1 = tracks.n_frames if duration_s is None else min(tracks.n_frames, f0 + int(round(duration_s / tracks.frame_dt)) + 1)
    th = tracks.theta[f0:f1]
    th_ref = np.nanmin(th[0])
    x = tracks.wheel_radius * (th - th_ref)
    y = tracks.r[f0:f1]
    sel = np.isfinite(y[0]) & (y[0] < r_max)
    if sector_d is not None:
        x0 = np.mod(x[0], 2 * np.pi * tracks.wheel_radius)
        x = x - (x[0] - x0)[None, :]
        sel &= x0 < sector_d
    g = np.nonzero(sel)[0]
    return dict(x=x[:, g], y=y[:, g], t=np.arange(f0, f1) * tracks.frame_dt, grains=g)
