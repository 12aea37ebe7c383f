"""Mean tangential velocity profile v_theta(r), local shear rate, and the paper's fits (§III.A).

Units: r in d (from the wheel surface outward), velocities in d/s, angular velocity in rad/s,
shear rate in 1/s. Every step k (frame k -> k+1) of every grain is one sample, binned by the
step's midpoint radius (Eulerian average).
"""
from __future__ import annotations

import warnings

import numpy as np
import pandas as pd

from .binning import bin_edges, digitize, wrap_angle  # noqa: F401  (imported from here too)
from .grain_blocks import grain_block_slices, map_grain_blocks
from .profile_fit import fit_profile  # noqa: F401  (the fits live there; imported from here too)
from .tracks import Tracks

PROFILE_COLUMNS = ["r_lo", "r_hi", "r_mid", "n", "v_theta", "v_theta_err", "shear_rate", "resolvable"]


def fill_gaps(a: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """Forward-fill (then back-fill leading gaps) each column of `a` (frames x grains) where not `valid`.

    Parameters
    ----------
    a : numpy.ndarray
        (n_frames, n_grains) values, any unit.
    valid : numpy.ndarray
        (n_frames, n_grains) bool, where a is known.

    Returns
    -------
    numpy.ndarray
        a with every gap filled by the grain's previous (or first) known value, same unit.
    """
    n = a.shape[0]
    idx = np.where(valid, np.arange(n)[:, None], -1)
    np.maximum.accumulate(idx, axis=0, out=idx)
    first = np.argmax(valid, axis=0)  # first valid frame per grain (0 if none)
    idx = np.where(idx < 0, first[None, :], idx)
    return np.take_along_axis(a, idx, axis=0)


def steps(tracks: Tracks):
    """Per-step quantities of every grain, (frames-1) x grains.

    Parameters
    ----------
    tracks : Tracks
        Polar tracks (r in d, theta in rad).

    Returns
    -------
    dict
        r_mid (midpoint r, d), R_mid (midpoint distance from centre, d), dtheta (rad, wrapped into
        [-pi, pi)), dr (d), valid (both ends finite).
    """
    r, th = tracks.r, tracks.theta
    ok = np.isfinite(r) & np.isfinite(th)
    valid = ok[1:] & ok[:-1]
    r_mid = 0.5 * (r[1:] + r[:-1])
    dth = wrap_angle(th[1:] - th[:-1], inplace=True)
    return dict(r_mid=r_mid, R_mid=r_mid + tracks.wheel_radius, dtheta=dth, dr=r[1:] - r[:-1], valid=valid)


def velocity_profile(tracks: Tracks, bin_width: float = 1.0, edges: np.ndarray | None = None,
                     pixels_per_d: float = 20.0, n_blocks: int = 4) -> pd.DataFrame:
    """Mean tangential velocity per bin of r, one row per bin (tidy).

    Every step k -> k+1 of every grain is one sample, binned by its midpoint r. Empty bins are NaN with n = 0.

    Parameters
    ----------
    tracks : Tracks
        Polar tracks (r in d, theta in rad, frame_dt in s).
    bin_width : float
        Width of the r bins, d (used when edges is None).
    edges : numpy.ndarray or None
        Explicit bin edges, d.
    pixels_per_d : float
        Camera resolution of the paper's resolvable-velocity limit (Eq. 9), pixels per d.
    n_blocks : int
        Contiguous time blocks for v_theta_err_blocks.

    Returns
    -------
    pandas.DataFrame
        r_lo, r_hi, r_mid, r_mean (d); n (grains that contributed), n_samples (steps); v_theta (d/s) =
        <R_mid dtheta>/dt; v_theta_err (d/s), the standard error over grains (each grain's time-mean in the
        bin); omega (rad/s) = <dtheta>/dt; shear_rate (1/s) = -dv_theta/dr; shear_rate_polar (1/s) =
        -R d(omega)/dR; v_min_resolvable, v_max_resolvable (d/s) and resolvable = (1/N)(1/pixels_per_d)(d/dt)
        <= |v_theta| <= 0.1 d/dt (paper Eq. 9, N = frames); v_theta_err_blocks (d/s), the standard error of
        the mean over n_blocks time blocks (includes the time correlation and any drift; NaN with fewer than 2
        blocks holding the bin).
    """
    if edges is None:
        edges = bin_edges(tracks.r, bin_width)
    edges = np.asarray(edges, dtype=np.float64)
    return profile_from_sums(profile_sums(tracks, edges, n_blocks), edges, tracks.n_frames, tracks.frame_dt,
                             tracks.wheel_radius, pixels_per_d)


def profile_sums(tracks: Tracks, edges: np.ndarray, n_blocks: int = 4, threads: int | None = None) -> dict:
    """Additive per-bin sums behind velocity_profile for `tracks` (all frames, any subset of grains).

    Sums of two disjoint grain subsets combine with combine_profile_sums; profile_from_sums turns them into the
    table. The grains are summed in cache-sized blocks (postproc.grain_blocks: 2.6x faster than one pass over
    3000 x 2000), `threads` blocks at once, and the blocks' sums combined: the counts and per-grain
    means are those of one pass, the other sums equal to round-off.

    Parameters
    ----------
    tracks : Tracks
        Polar tracks (r in d, theta in rad, frame_dt in s).
    edges : numpy.ndarray
        Bin edges, d.
    n_blocks : int
        Contiguous time blocks for the block error.
    threads : int or None
        Grain blocks summed at once (default: the CPUs this process may use, at most 4; the sums do not depend
        on it).

    Returns
    -------
    dict
        cnt (steps per bin), sv (sum of v_theta, d/s), so (sum of omega, rad/s), sr (sum of r_mid, d), gmean /
        gbin (each grain's mean v_theta in each bin it visits, d/s, and that bin), blocks ((count, sum of
        v_theta in d/s) per time block and bin, or None).
    """
    parts = grain_block_slices(tracks.n_grains, tracks.n_frames)
    if len(parts) == 1:
        return _grain_block_sums(tracks, edges, n_blocks)

    def one(sl):
        sub = Tracks(r=tracks.r[:, sl], theta=tracks.theta[:, sl], wheel_radius=tracks.wheel_radius,
                     frame_dt=tracks.frame_dt, ids=tracks.ids[sl], diameter=tracks.diameter[sl], meta=tracks.meta)
        return _grain_block_sums(sub, edges, n_blocks)

    return combine_profile_sums(map_grain_blocks(one, parts, threads))


def _grain_block_sums(tracks: Tracks, edges: np.ndarray, n_blocks: int) -> dict:
    """profile_sums of one block of grains, in one pass (units as profile_sums)."""
    nb = len(edges) - 1
    r, th = tracks.r, tracks.theta
    ok = np.isfinite(r) & np.isfinite(th)
    valid = ok[1:] & ok[:-1]
    every_valid = bool(valid.all())
    r_mid = r[1:] + r[:-1]
    r_mid *= 0.5
    dth = wrap_angle(th[1:] - th[:-1], inplace=True)
    vfull = r_mid + tracks.wheel_radius  # R_mid
    vfull *= dth
    vfull /= tracks.frame_dt  # R_mid dtheta / dt, d/s
    b = digitize(r_mid if every_valid else np.where(valid, r_mid, np.nan), edges)
    sel = b >= 0
    every = bool(sel.all())  # then flat views, in the same order as the selection
    pick = (lambda a: a.ravel()) if every else (lambda a: a[sel])
    bb = pick(b)
    v = pick(vfull)
    dth /= tracks.frame_dt
    out = dict(cnt=np.bincount(bb, minlength=nb).astype(np.float64), sv=np.bincount(bb, v, nb),
               so=np.bincount(bb, pick(dth), nb), sr=np.bincount(bb, pick(r_mid), nb))
    # per-grain means in each bin -> standard error over grains (the key in the buffer of r_mid, now free)
    gb = np.add((np.arange(tracks.n_grains, dtype=np.int64) * nb)[None, :], b, out=r_mid.view(np.int64))
    gb = pick(gb)
    gc = np.bincount(gb, minlength=nb * tracks.n_grains)
    gs = np.bincount(gb, v, nb * tracks.n_grains)
    has = gc > 0
    with np.errstate(invalid="ignore", divide="ignore"):
        out["gmean"] = gs[has] / gc[has]
    out["gbin"] = np.nonzero(has)[0] % nb
    out["blocks"] = _block_sums(b, vfull, nb, n_blocks, every, scratch=dth.view(np.int64))
    return out


def combine_profile_sums(parts: list) -> dict:
    """profile_sums of disjoint grain subsets (in grain order) -> the sums of their union.

    Parameters
    ----------
    parts : list of dict
        profile_sums of each subset, same edges and frames.

    Returns
    -------
    dict
        The sums of all subsets together (units as profile_sums).
    """
    if len(parts) == 1:
        return parts[0]
    out = {k: sum(p[k] for p in parts) for k in ("cnt", "sv", "so", "sr")}
    out["gmean"] = np.concatenate([p["gmean"] for p in parts])
    out["gbin"] = np.concatenate([p["gbin"] for p in parts])
    bl = [p["blocks"] for p in parts]
    out["blocks"] = None if bl[0] is None else (sum(x[0] for x in bl), sum(x[1] for x in bl))
    return out


def profile_from_sums(S: dict, edges: np.ndarray, n_frames: int, frame_dt: float, wheel_radius: float,
                      pixels_per_d: float = 20.0) -> pd.DataFrame:
    """The velocity_profile table from profile_sums (of all grains); see velocity_profile for the columns.

    Parameters
    ----------
    S : dict
        profile_sums (or combine_profile_sums) of all grains.
    edges : numpy.ndarray
        Bin edges, d.
    n_frames : int
        Frames of the trajectory (Eq. 9's N).
    frame_dt : float
        Time between frames, s.
    wheel_radius : float
        R_i, d.
    pixels_per_d : float
        Camera resolution of Eq. 9, pixels per d.

    Returns
    -------
    pandas.DataFrame
        The velocity_profile table (velocities in d/s, omega in rad/s, shear rates in 1/s).
    """
    edges = np.asarray(edges, dtype=np.float64)
    nb = len(edges) - 1
    cnt = S["cnt"]
    gmean, gbin = S["gmean"], S["gbin"]
    with np.errstate(invalid="ignore", divide="ignore"):
        vmean = S["sv"] / cnt
        omean = S["so"] / cnt
        rmean = S["sr"] / cnt
        ng = np.bincount(gbin, minlength=nb)
        m1 = np.bincount(gbin, gmean, nb) / ng
        m2 = np.bincount(gbin, gmean ** 2, nb) / ng
        var = np.maximum(m2 - m1 ** 2, 0.0) * ng / (ng - 1)
        err = np.sqrt(var / ng)
    err[ng < 2] = np.nan
    err_blocks = _block_error_from_sums(S["blocks"], nb)
    empty = cnt == 0
    vmean[empty] = omean[empty] = rmean[empty] = np.nan
    r_mid = 0.5 * (edges[1:] + edges[:-1])
    shear = np.full(nb, np.nan)
    shear_p = np.full(nb, np.nan)
    fin = np.isfinite(vmean)
    if fin.sum() >= 2:
        shear[fin] = -np.gradient(vmean[fin], r_mid[fin])
        shear_p[fin] = -(r_mid[fin] + wheel_radius) * np.gradient(omean[fin], r_mid[fin])
    lo_v = 1.0 / (n_frames * pixels_per_d * frame_dt)
    hi_v = 0.1 / frame_dt
    resolvable = fin & (np.abs(vmean) >= lo_v) & (np.abs(vmean) <= hi_v)
    return pd.DataFrame(dict(
        r_lo=edges[:-1], r_hi=edges[1:], r_mid=r_mid, n=ng.astype(np.int64), v_theta=vmean,
        v_theta_err=err, shear_rate=shear, resolvable=resolvable, r_mean=rmean,
        n_samples=cnt.astype(np.int64), omega=omean, shear_rate_polar=shear_p,
        v_min_resolvable=lo_v, v_max_resolvable=hi_v, v_theta_err_blocks=err_blocks))


def _block_sums(b: np.ndarray, v: np.ndarray, nb: int, n_blocks: int, every: bool = False, scratch=None):
    """(count, total) per (time block, bin) of v over steps with b >= 0; None with < 2 blocks.

    every: b >= 0 everywhere (then no selection is made; the same sums); scratch: an int64 array of b's shape
    for the keys (a new one when None)."""
    T = b.shape[0]
    if n_blocks < 2 or T < n_blocks:
        return None
    blk = np.minimum(np.arange(T) * n_blocks // T, n_blocks - 1)[:, None]
    key = np.add(blk * nb, b, out=scratch)
    if every:
        key, w = key.ravel(), v.ravel()
    else:
        ok = b >= 0
        key, w = key[ok], v[ok]
    cnt = np.bincount(key, minlength=n_blocks * nb).reshape(n_blocks, nb)
    tot = np.bincount(key, w, minlength=n_blocks * nb).reshape(n_blocks, nb)
    return cnt, tot


def _block_error_from_sums(sums, nb: int) -> np.ndarray:
    if sums is None:
        return np.full(nb, np.nan)
    cnt, tot = sums
    with np.errstate(invalid="ignore", divide="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # bins held by < 2 blocks: NaN, set below
        means = np.where(cnt > 0, tot / cnt, np.nan)
        k = np.isfinite(means).sum(0)
        err = np.nanstd(means, axis=0, ddof=1) / np.sqrt(k) if k.max() >= 2 else np.full(nb, np.nan)
    err = np.asarray(err, dtype=np.float64)
    err[k < 2] = np.nan
    return err


def omega_interpolator(profile: pd.DataFrame):
    """Angular velocity omega(r), linear between non-empty bins (at their mean r), constant beyond.

    Parameters
    ----------
    profile : pandas.DataFrame
        velocity_profile table (omega in rad/s, r_mean in d).

    Returns
    -------
    callable
        r (d, array) -> omega (rad/s); zero everywhere when no bin has data.
    """
    ok = np.isfinite(profile["omega"].to_numpy()) & np.isfinite(profile["r_mean"].to_numpy())
    x = profile["r_mean"].to_numpy()[ok]
    y = profile["omega"].to_numpy()[ok]
    if x.size == 0:
        return lambda r: np.zeros_like(np.asarray(r, dtype=np.float64))
    order = np.argsort(x)
    x, y = x[order], y[order]
    return lambda r: np.interp(r, x, y)
