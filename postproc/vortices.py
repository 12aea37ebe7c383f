"""Transient vortices (§VII, paper Fig. 20) in the fluctuating displacement field.

Units: lengths in d, times in paper seconds, angles in rad unless named *_deg.

Vortices. For a window [t0, t0 + W] (paper: 25 s) each grain's fluctuating displacement u (mean
flow removed as above) is placed at its mid-window position in the sense-normalised lab frame
(X, Y) = R (cos theta, sin theta) (so the wheel turns counter-clockwise in it), gridded with a
gaussian kernel (sigma `smooth` d, spacing `h` d), and its vorticity omega = dUy/dX - dUx/dY
(dimensionless per window: a patch rotating rigidly by beta rad has omega = 2 beta; omega > 0
co-rotating with the wheel) and Okubo-Weiss Q = omega^2 - s_n^2 - s_s^2 are computed. A vortex
is a connected region with |omega| > max(n_sigma * robust std, omega_min), rotation dominating
strain (Q > q_ratio * omega^2: excludes simple shear, where Q = 0) and area >= min_area, whose
grains within its radius + 1 d swirl coherently: with the patch's mean displacement removed, at
least `coherence` of them (and at least `min_grains`) move within 45 deg of the azimuthal direction
in the region's sense (u_phi > `azimuthal` |u|; a rigid rotation gives all of them, a simple shear
about the same point about half). Detections in successive
sliding windows (step `step_s`) with the same sense and centres closer than `link_d` d form one
vortex; its lifetime is (last - first window start) + step_s.
"""
from __future__ import annotations

import numpy as np
import pandas as pd
from scipy import ndimage

from .events import fluctuating_coordinates
from .tracks import Tracks

VORTEX_COLUMNS = ["window", "t0", "t1", "x", "y", "r", "theta", "omega_peak", "rotation_deg", "sense", "area",
                  "radius", "n_grains", "coherence", "circulation"]
TRACK_COLUMNS = ["vortex", "first_t", "last_t", "n_windows", "lifetime_s", "sense", "r_mean", "radius_max",
                 "n_grains_max", "rotation_max_deg"]



def window_field(tracks: Tracks, f0: int, frames: int, coords: dict) -> dict:
    """Grains' mid-window positions and fluctuating displacements over one window.

    Only grains valid at both ends are kept.

    Parameters
    ----------
    tracks : Tracks
        Grain trajectories (r in d, wheel_radius in d).
    f0 : int
        The window's first frame.
    frames : int
        The window's length in frames.
    coords : dict
        events.fluctuating_coordinates of tracks (r, s in d, theta in rad, valid).

    Returns
    -------
    dict
        X, Y (mid-window position in the sense-normalised lab frame, d), ux, uy (fluctuating displacement over the
        window, d), r0 (starting r, d), grain (column indices).
    """
    f1 = f0 + frames
    c = coords
    ok = c["valid"][f0] & c["valid"][f1]
    dr = c["r"][f1] - c["r"][f0]
    ds = c["s"][f1] - c["s"][f0]
    thm = 0.5 * (c["theta"][f0] + c["theta"][f1])
    Rm = 0.5 * (c["r"][f0] + c["r"][f1]) + tracks.wheel_radius
    ca, sa = np.cos(thm), np.sin(thm)
    return dict(X=(Rm * ca)[ok], Y=(Rm * sa)[ok], ux=(dr * ca - ds * sa)[ok], uy=(dr * sa + ds * ca)[ok],
                r0=c["r"][f0][ok], grain=np.nonzero(ok)[0])


def grid_field(X, Y, ux, uy, h: float = 0.5, smooth: float = 1.0, min_density: float = 0.3, pad: float = 3.0) -> dict:
    """Gaussian-kernel gridding of scattered displacements, with their vorticity and Okubo-Weiss Q.

    Cells where the kernel density is below min_density times its median over occupied cells are masked (NaN).

    Parameters
    ----------
    X, Y : array_like
        Grain positions, in d.
    ux, uy : array_like
        Their displacements over the window, in d.
    h : float
        Grid spacing, in d (> 0).
    smooth : float
        Kernel sigma, in d (> 0).
    min_density : float
        Masking threshold, as a fraction of the median kernel density over occupied cells.
    pad : float
        Margin of the grid around the grains, in d.

    Returns
    -------
    dict
        x, y: cell centres (d); ux, uy (d), omega (dimensionless per window; a rigid rotation by beta rad gives
        2 beta), Q (dimensionless): (ny, nx) arrays; mask (bool, valid cells); h (d).

    Raises
    ------
    ValueError
        When h or smooth is not > 0.
    """
    if not (h > 0 and smooth > 0):
        raise ValueError(f"h and smooth must be > 0 d, got {h}, {smooth}")
    X, Y, ux, uy = (np.asarray(v, np.float64) for v in (X, Y, ux, uy))
    x0, x1 = X.min() - pad, X.max() + pad
    y0, y1 = Y.min() - pad, Y.max() + pad
    ex = np.arange(x0, x1 + h, h)
    ey = np.arange(y0, y1 + h, h)
    cnt, _, _ = np.histogram2d(Y, X, bins=(ey, ex))
    sx, _, _ = np.histogram2d(Y, X, bins=(ey, ex), weights=ux)
    sy, _, _ = np.histogram2d(Y, X, bins=(ey, ex), weights=uy)
    s = smooth / h
    den = ndimage.gaussian_filter(cnt, s, mode="constant")
    Ux = ndimage.gaussian_filter(sx, s, mode="constant")
    Uy = ndimage.gaussian_filter(sy, s, mode="constant")
    occ = den[cnt > 0]
    ref = np.median(occ) if occ.size else 1.0
    mask = den > min_density * ref
    with np.errstate(invalid="ignore", divide="ignore"):
        Ux = np.where(mask, Ux / den, np.nan)
        Uy = np.where(mask, Uy / den, np.nan)
    dUx_dy, dUx_dx = np.gradient(Ux, h)
    dUy_dy, dUy_dx = np.gradient(Uy, h)
    omega = dUy_dx - dUx_dy
    sn = dUx_dx - dUy_dy
    ss = dUy_dx + dUx_dy
    Q = omega ** 2 - sn ** 2 - ss ** 2
    return dict(x=0.5 * (ex[:-1] + ex[1:]), y=0.5 * (ey[:-1] + ey[1:]), ux=Ux, uy=Uy, omega=omega, Q=Q,
                mask=mask & np.isfinite(omega), h=h)


def _vortices_of_sense(sgn, G, thr, q_ratio, X, Y, ux, uy, min_area, min_grains, coherence, azimuthal) -> list:
    """detect_vortices' rows (dicts) of the regions turning in sense sgn (+1 counter-clockwise, -1 clockwise)."""
    om, Q, m = G["omega"], G["Q"], G["mask"]
    rows = []
    hh = G["h"] ** 2
    cand = m & (sgn * np.nan_to_num(om) > thr) & (np.nan_to_num(Q) > q_ratio * np.nan_to_num(om) ** 2)
    lab, nlab = ndimage.label(cand, structure=np.ones((3, 3)))
    if nlab == 0:
        return rows
    idx = np.arange(1, nlab + 1)
    npx = ndimage.sum_labels(np.ones_like(om), lab, idx)
    w = np.where(cand, np.abs(np.nan_to_num(om)), 0.0)
    wsum = ndimage.sum_labels(w, lab, idx)
    yy, xx = np.meshgrid(G["y"], G["x"], indexing="ij")
    cx = ndimage.sum_labels(w * xx, lab, idx) / wsum
    cy = ndimage.sum_labels(w * yy, lab, idx) / wsum
    peak = ndimage.maximum(w, lab, idx)
    circ = sgn * wsum * hh
    for k in range(nlab):
        area = npx[k] * hh
        if area < min_area:
            continue
        rad = np.sqrt(area / np.pi)
        dxg, dyg = X - cx[k], Y - cy[k]
        rho = np.hypot(dxg, dyg)
        near = (rho <= rad + 1.0) & (rho > 1e-9)
        nn = int(near.sum())
        if nn < min_grains:
            continue
        vx, vy = ux[near] - ux[near].mean(), uy[near] - uy[near].mean()  # patch translation removed
        u_phi = (dxg[near] * vy - dyg[near] * vx) / rho[near]
        coh = float(np.mean(sgn * u_phi > azimuthal * np.hypot(vx, vy)))
        if coh < coherence:
            continue
        rows.append(dict(x=float(cx[k]), y=float(cy[k]), omega_peak=float(sgn * peak[k]),
                         rotation_deg=float(np.degrees(sgn * peak[k] / 2)), sense=sgn, area=float(area),
                         radius=float(rad), n_grains=nn, coherence=coh, circulation=float(circ[k])))
    return rows


def detect_vortices(X, Y, ux, uy, h: float = 0.5, smooth: float = 1.0, n_sigma: float = 3.0,
                    omega_min: float = 0.2, q_ratio: float = 0.25, min_area: float = 3.0, min_grains: int = 5,
                    coherence: float = 0.7, azimuthal: float = 0.7, grid: dict | None = None) -> tuple[pd.DataFrame, dict]:
    """Vortices in one displacement field (module docstring).

    Parameters
    ----------
    X, Y : array_like
        Grain positions in a right-handed frame, in d.
    ux, uy : array_like
        Their displacements over the window, in d.
    h : float
        Grid spacing, in d.
    smooth : float
        Kernel sigma of the gridding, in d.
    n_sigma : float
        Vorticity threshold in robust standard deviations of omega over the grid (>= 0).
    omega_min : float
        Smallest vorticity threshold (dimensionless per window, >= 0).
    q_ratio : float
        Rotation must dominate strain: Q > q_ratio omega^2.
    min_area : float
        Smallest region area, in d^2 (>= 0).
    min_grains : int
        Fewest grains within the region's radius + 1 d.
    coherence : float
        Smallest fraction of those grains swirling in the region's sense (in [0, 1]).
    azimuthal : float
        A grain swirls when u_phi > azimuthal |u| (0.7: within 45 deg of azimuthal).
    grid : dict, optional
        A precomputed grid_field of the same displacements.

    Returns
    -------
    tuple
        (DataFrame with columns x, y (centre, d), omega_peak (dimensionless), rotation_deg (omega_peak/2 in degrees),
        sense (+1 counter-clockwise), area (d^2), radius (sqrt(area/pi), d), n_grains, coherence, circulation
        (sum omega dA, d^2); the grid_field dict, with the threshold used).

    Raises
    ------
    ValueError
        When a threshold is out of its range.
    """
    for name, v, lo in (("n_sigma", n_sigma, 0), ("omega_min", omega_min, 0), ("min_area", min_area, 0)):
        if not (v >= lo):
            raise ValueError(f"{name} must be >= {lo}, got {v}")
    if not (0 <= coherence <= 1):
        raise ValueError(f"coherence must be in [0, 1], got {coherence}")
    X, Y, ux, uy = (np.asarray(v, np.float64) for v in (X, Y, ux, uy))
    cols = ["x", "y", "omega_peak", "rotation_deg", "sense", "area", "radius", "n_grains", "coherence", "circulation"]
    G = grid or grid_field(X, Y, ux, uy, h, smooth)
    om, m = G["omega"], G["mask"]
    vals = om[m]
    if vals.size == 0:
        return pd.DataFrame(columns=cols), G
    robust = 1.4826 * np.median(np.abs(vals - np.median(vals)))
    thr = max(n_sigma * robust, omega_min)
    G["threshold"] = thr
    rows = []
    for sgn in (1, -1):
        rows += _vortices_of_sense(sgn, G, thr, q_ratio, X, Y, ux, uy, min_area, min_grains, coherence, azimuthal)
    return pd.DataFrame(rows, columns=cols), G


def vortex_census(tracks: Tracks, window_s: float = 25.0, step_s: float = 5.0, profile=None, link_d: float = 2.0,
                  **detect_kw) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Vortices in sliding windows of window_s seconds every step_s seconds, linked into vortex tracks.

    Parameters
    ----------
    tracks : Tracks
        Grain trajectories (r in d, times in s).
    window_s : float
        Window length, in s (paper: 25 s).
    step_s : float
        Step between window starts, in s (> 0).
    profile : pandas.DataFrame, optional
        Velocity profile for the flow removal (computed when not given).
    link_d : float
        Largest distance between a vortex's centres in successive windows, in d.
    **detect_kw : dict
        Further keyword arguments of detect_vortices.

    Returns
    -------
    tuple of pandas.DataFrame
        (detections: VORTEX_COLUMNS plus vortex (linked track id), t0, t1 in s, r (d) and theta (rad) of the centre;
        tracks: TRACK_COLUMNS, one row per linked vortex, first_t, last_t, lifetime_s in s, r_mean, radius_max in
        d, rotation_max_deg in degrees).

    Raises
    ------
    ValueError
        When window_s is not within the run or step_s is not > 0.
    """
    W = int(round(window_s / tracks.frame_dt))
    st = max(1, int(round(step_s / tracks.frame_dt)))
    if W < 1 or W >= tracks.n_frames:
        raise ValueError(f"window_s must be in [{tracks.frame_dt}, {(tracks.n_frames - 1) * tracks.frame_dt}] s, "
                         f"got {window_s}")
    if not (step_s > 0):
        raise ValueError(f"step_s must be > 0 s, got {step_s}")
    coords = fluctuating_coordinates(tracks, profile)
    dets = []
    for wi, f0 in enumerate(range(0, tracks.n_frames - W, st)):
        fld = window_field(tracks, f0, W, coords)
        tab, _ = detect_vortices(fld["X"], fld["Y"], fld["ux"], fld["uy"], **detect_kw)
        if len(tab):
            tab.insert(0, "window", wi)
            tab.insert(1, "t0", f0 * tracks.frame_dt)
            tab.insert(2, "t1", (f0 + W) * tracks.frame_dt)
            dets.append(tab)
    cols = VORTEX_COLUMNS + ["vortex"]
    if not dets:
        return pd.DataFrame(columns=cols), pd.DataFrame(columns=TRACK_COLUMNS)
    d = pd.concat(dets, ignore_index=True)
    d["r"] = np.hypot(d["x"], d["y"]) - tracks.wheel_radius
    d["theta"] = np.arctan2(d["y"], d["x"])
    vid = np.full(len(d), -1)
    nxt = 0
    last = {}  # vortex id -> (window, x, y, sense)
    for i, row in enumerate(d.itertuples()):
        best, bd = None, link_d
        for v, (w, x, y, s) in last.items():
            if w == row.window - 1 and s == row.sense:
                dist = np.hypot(row.x - x, row.y - y)
                if dist <= bd:
                    best, bd = v, dist
        if best is None:
            best, nxt = nxt, nxt + 1
        vid[i] = best
        last[best] = (row.window, row.x, row.y, row.sense)
    d["vortex"] = vid
    trk = d.groupby("vortex").agg(first_t=("t0", "min"), last_t=("t0", "max"), n_windows=("window", "count"),
                                  sense=("sense", "first"), r_mean=("r", "mean"), radius_max=("radius", "max"),
                                  n_grains_max=("n_grains", "max"),
                                  rotation_max_deg=("rotation_deg", lambda v: v.abs().max())).reset_index()
    trk["lifetime_s"] = trk["last_t"] - trk["first_t"] + step_s
    return d[cols], trk[TRACK_COLUMNS]


def vortex_null_rate(tracks: Tracks, window_s: float = 25.0, step_s: float = 5.0, profile=None, n_shuffle: int = 5,
                     seed: int = 0, **detect_kw) -> dict:
    """False-alarm rate of detect_vortices, after shuffling the displacement vectors among the grains.

    The shuffle keeps the positions and the displacement distribution and removes any spatial organisation.

    Parameters
    ----------
    tracks : Tracks
        Grain trajectories (r in d, times in s).
    window_s : float
        Window length, in s.
    step_s : float
        Step between window starts, in s.
    profile : pandas.DataFrame, optional
        Velocity profile for the flow removal (computed when not given).
    n_shuffle : int
        Shuffles per window.
    seed : int
        Seed of the shuffles.
    **detect_kw : dict
        Further keyword arguments of detect_vortices.

    Returns
    -------
    dict
        windows (count), detections_per_window (data), null_per_window (mean over shuffles), null_max (largest
        count in one shuffled window).

    Raises
    ------
    ValueError
        When window_s is not within the run.
    """
    W = int(round(window_s / tracks.frame_dt))
    st = max(1, int(round(step_s / tracks.frame_dt)))
    if W < 1 or W >= tracks.n_frames:
        raise ValueError(f"window_s must be in [{tracks.frame_dt:g}, {(tracks.n_frames - 1) * tracks.frame_dt:g}] s, "
                         f"got {window_s}")
    coords = fluctuating_coordinates(tracks, profile)
    rng = np.random.default_rng(seed)
    data, null = [], []
    for f0 in range(0, tracks.n_frames - W, st):
        fld = window_field(tracks, f0, W, coords)
        data.append(len(detect_vortices(fld["X"], fld["Y"], fld["ux"], fld["uy"], **detect_kw)[0]))
        for _ in range(n_shuffle):
            p = rng.permutation(fld["ux"].size)
            null.append(len(detect_vortices(fld["X"], fld["Y"], fld["ux"][p], fld["uy"][p], **detect_kw)[0]))
    return dict(windows=len(data), detections_per_window=float(np.mean(data)) if data else np.nan,
                null_per_window=float(np.mean(null)) if null else np.nan, null_max=int(max(null)) if null else 0)
