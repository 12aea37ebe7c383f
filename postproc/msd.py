"""Mean squared displacements per radial bin, mean flow removed, over grains and all time origins (§III.B).

Units: lengths in d, times in s. A (grain, origin t0) pair belongs to the bin holding the grain's
r at t0 ("initial r" of that displacement; ``bin_by="first"`` uses the grain's first frame instead).
Tangential displacements are arc lengths: each step k -> k+1 contributes R_mid * dtheta (R_mid the
step's midpoint distance from the centre), so Delta_s = R Delta_theta along the path.

Mean flow removal (``flow_removal``):
  * ``"current"`` (default, the paper's): each step subtracts omega(r_mid) dt, omega(r) the measured
    angular-velocity profile at the grain's current radius, so ds = R_mid (dtheta - omega(r_mid) dt);
  * ``"initial"``: the displacement over a lag tau subtracts R(t0) omega_b tau, omega_b the mean
    angular velocity of the bin the grain starts in;
  * ``"none"``: nothing is subtracted.
Both removals are exact for solid-body rotation.

Sums over time origins use FFT correlations (Wiener-Khinchin) with float64 accumulators, with
masks so that gaps (NaN) in tracks are handled exactly; the sums equal the brute-force ones to
round-off. Grains are processed in groups (their azimuthal sectors, the bootstrap's resampling units) and
chunked so that memory stays bounded.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from .bootstrap import origin_sectors
from .cartesian import msd_cartesian  # noqa: F401  (re-exported: it lives with the cartesian frame)
from .correlate import Field, binned_correlations
from .grain_blocks import grain_block_slices, map_grain_blocks
from .profile import bin_edges, digitize, fill_gaps, omega_interpolator, velocity_profile, wrap_angle
from .tracks import Tracks, cumsum_frames

FLOW_REMOVAL = ("current", "initial", "none")
MSD_COLUMNS = ["r_lo", "r_hi", "n", "lag", "t", "msd_rr", "msd_tt", "msd_rt", "flow_removal"]


def check_flow_removal(mode: str) -> str:
    """The flow-removal mode itself if it is one of FLOW_REMOVAL, else ValueError naming the allowed ones.

    Parameters
    ----------
    mode : str
        "current", "initial" or "none".

    Returns
    -------
    str
        mode.
    """
    if mode not in FLOW_REMOVAL:
        raise ValueError(f"flow_removal must be one of {', '.join(FLOW_REMOVAL)}; got {mode!r}")
    return mode


def polar_coordinates(tracks: Tracks, profile: pd.DataFrame | None = None, flow_removal: str = "current",
                      threads: int | None = None):
    """Radial and tangential coordinates of every grain, frames x grains, in d.

    Parameters
    ----------
    tracks : Tracks
        Polar tracks (r in d, theta in rad, frame_dt in s).
    profile : pandas.DataFrame or None
        velocity_profile table (omega in rad/s per bin); needed for flow_removal "current".
    flow_removal : str
        "current" removes omega(r_mid) dt per step; "initial" and "none" keep the raw arc length here.
    threads : int or None
        Grain blocks computed at once (default: the CPUs available, at most 4; the numbers do not depend on it).

    Returns
    -------
    dict
        r (d, gaps filled), s (d, cumulative arc length along theta-hat with the mean flow removed per step
        for "current", raw otherwise; s = 0 at frame 0), R (d, distance from centre), valid (frames x grains
        bool: position known).
    """
    check_flow_removal(flow_removal)
    if flow_removal == "current" and profile is None:
        raise ValueError("flow_removal='current' needs the velocity profile")
    valid = np.isfinite(tracks.r) & np.isfinite(tracks.theta)
    every = bool(valid.all())  # then no gap to fill and nothing to zero
    r = tracks.r if every else np.nan_to_num(fill_gaps(tracks.r, valid), copy=False)  # never seen: all masked
    th = tracks.theta if every else np.nan_to_num(fill_gaps(tracks.theta, valid), copy=False)
    omega = omega_interpolator(profile) if flow_removal == "current" else None
    s = np.empty_like(r)
    s[0] = 0.0

    def one(sl):  # a cache-sized block of grains (postproc.grain_blocks); writes only its own columns of s
        ds = r[1:, sl] + r[:-1, sl]  # r_mid = (r[1:] + r[:-1]) / 2, then ds = (r_mid + R_i) dtheta in its buffer
        ds *= 0.5
        dth = wrap_angle(np.diff(th[:, sl], axis=0), inplace=True)
        if omega is not None:
            w = omega(ds)
            w *= tracks.frame_dt
            dth -= w
        ds += tracks.wheel_radius
        ds *= dth
        cumsum_frames(ds, s[1:, sl])

    map_grain_blocks(one, grain_block_slices(tracks.n_grains, tracks.n_frames), threads)
    return _Polar(r=r, s=s, valid=valid, _ri=tracks.wheel_radius)


class _Polar(dict):
    """polar_coordinates' dict; R (= r + R_i, d) is made on first use."""

    def __missing__(self, key):
        if key != "R":
            raise KeyError(key)
        self["R"] = self["r"] + self["_ri"]
        return self["R"]


def origin_bins(tracks: Tracks, pc: dict, edges: np.ndarray, threads: int | None = None) -> np.ndarray:
    """Bin (digitize on edges) of every grain's r at every frame, -1 where unknown; cached in pc.

    Parameters
    ----------
    tracks : Tracks
        Polar tracks (r in d).
    pc : dict
        polar_coordinates of tracks (its "valid" mask is used; the bins are cached under "_bins").
    edges : numpy.ndarray
        Bin edges, d.
    threads : int or None
        Grain blocks digitized at once (default: the CPUs available, at most 4; the bins do not depend on it).

    Returns
    -------
    numpy.ndarray
        (n_frames, n_grains) int64 bin index, -1 outside the edges or unknown.
    """
    hit = pc.get("_bins")
    if hit is not None and hit[0] is edges:
        return hit[1]
    valid, every = pc["valid"], bool(pc["valid"].all())
    bins = np.empty(tracks.r.shape, dtype=np.int64)

    def one(sl):  # cache-sized blocks of grains (postproc.grain_blocks); digitize is exact in any block
        r = tracks.r[:, sl] if every else np.where(valid[:, sl], tracks.r[:, sl], np.nan)
        bins[:, sl] = digitize(r, edges)

    map_grain_blocks(one, grain_block_slices(tracks.n_grains, tracks.n_frames), threads)
    pc["_bins"] = (edges, bins)
    return bins


# accumulator indices for the MSD
_N, _SR, _SS, _SRR, _SSS, _SRS, _QR, _QRR, _QRS, _QRr = range(10)
_MSD_ACC = [
    [(1, 0, 0)],                                  # N pairs
    [(1, 0, 1), (-1, 1, 0)],                      # sum dr
    [(1, 0, 2), (-1, 2, 0)],                      # sum ds
    [(1, 0, 3), (1, 3, 0), (-2, 1, 1)],           # sum dr^2
    [(1, 0, 4), (1, 4, 0), (-2, 2, 2)],           # sum ds^2
    [(1, 0, 5), (1, 5, 0), (-1, 1, 2), (-1, 2, 1)],  # sum dr ds
]
_MSD_ACC_INITIAL = [
    [(1, 6, 0)],                                  # sum R0
    [(1, 7, 0)],                                  # sum R0^2
    [(1, 6, 2), (-1, 8, 0)],                      # sum R0 ds
    [(1, 6, 1), (-1, 9, 0)],                      # sum R0 dr
]


@dataclass
class MSDResult:
    """Raw sums behind the MSD table, kept for fits and the bootstrap over grains.

    Parameters
    ----------
    edges : numpy.ndarray
        Bin edges of initial r, d.
    lags : numpy.ndarray
        Lags, frames.
    frame_dt : float
        Time between frames, s.
    sums : numpy.ndarray
        (n_bins, n_acc, n_lags) accumulator sums over all grains (pairs, d, d^2).
    group_sums : numpy.ndarray
        (n_groups, n_bins, n_acc, keep_lag + 1) the same per bootstrap unit (azimuthal sector at the origin).
    n : numpy.ndarray
        (n_bins,) distinct grains with an origin in each bin.
    flow_removal : str
        "current", "initial" or "none".
    omega_bin : numpy.ndarray
        (n_bins,) angular velocity per bin, rad/s, used by flow_removal "initial".
    wheel_radius : float
        R_i, d.
    meta : dict
        bin_by.
    has_means : bool
        Whether the mean displacements (sums of dr, ds) were accumulated.
    """

    edges: np.ndarray
    lags: np.ndarray
    frame_dt: float
    sums: np.ndarray
    group_sums: np.ndarray
    n: np.ndarray
    flow_removal: str
    omega_bin: np.ndarray
    wheel_radius: float
    meta: dict = field(default_factory=dict)
    has_means: bool = True

    @property
    def t(self) -> np.ndarray:
        """Lag times, s (lags x frame_dt)."""
        return self.lags * self.frame_dt

    def moments(self, sums: np.ndarray | None = None) -> dict:
        """msd_rr, msd_tt, msd_rt, mean_dr, mean_dt and n_pairs from `sums` (default: all grains).

        Parameters
        ----------
        sums : numpy.ndarray or None
            (..., n_bins, n_acc, n_lags) sums, possibly with leading (bootstrap) axes; None for self.sums.

        Returns
        -------
        dict
            n_pairs (pairs), msd_rr, msd_tt, msd_rt (d^2), mean_dr, mean_dt (d; NaN unless has_means), each
            (..., n_bins, n_lags); NaN where no pairs.
        """
        S = self.sums if sums is None else sums
        L = S.shape[-1]
        tau = self.t[:L]
        with np.errstate(invalid="ignore", divide="ignore"):
            N = np.rint(S[..., _N, :])
            inv = np.where(N > 0, 1.0 / np.where(N > 0, N, 1), np.nan)
            mr = S[..., _SR, :] * inv
            rr = S[..., _SRR, :] * inv
            ss, rs, ms = S[..., _SSS, :], S[..., _SRS, :], S[..., _SS, :]
            if self.flow_removal == "initial":
                c = (self.omega_bin[:, None] * tau[None, :])  # (n_bins, L)
                ss = ss - 2 * c * S[..., _QRS, :] + c * c * S[..., _QRR, :]
                rs = rs - c * S[..., _QRr, :]
                ms = ms - c * S[..., _QR, :]
            out = dict(n_pairs=N, msd_rr=np.maximum(rr, 0.0), msd_tt=np.maximum(ss * inv, 0.0), msd_rt=rs * inv,
                       mean_dr=mr if self.has_means else np.full_like(rr, np.nan),
                       mean_dt=ms * inv if self.has_means else np.full_like(rr, np.nan))
        if self.lags[0] == 0:  # zero lag: exactly zero where defined (round-off otherwise)
            for k in ("msd_rr", "msd_tt", "msd_rt", "mean_dr", "mean_dt"):
                out[k][..., 0] = np.where(N[..., 0] > 0, 0.0, np.nan)
        return out

    def table(self) -> pd.DataFrame:
        """Tidy MSD table: one row per (bin, lag).

        Returns
        -------
        pandas.DataFrame
            MSD_COLUMNS (r_lo, r_hi in d, n, lag in frames, t in s, msd_rr, msd_tt, msd_rt in d^2, flow_removal)
            + n_pairs (+ mean_dr, mean_dt in d when computed).
        """
        m = self.moments()
        nb, L = m["msd_rr"].shape
        rep = lambda a: np.repeat(a, L)
        df = pd.DataFrame(dict(
            r_lo=rep(self.edges[:-1]), r_hi=rep(self.edges[1:]), n=rep(self.n),
            lag=np.tile(self.lags, nb), t=np.tile(self.t, nb),
            msd_rr=m["msd_rr"].ravel(), msd_tt=m["msd_tt"].ravel(), msd_rt=m["msd_rt"].ravel(),
            flow_removal=self.flow_removal, n_pairs=m["n_pairs"].ravel().astype(np.int64),
            mean_dr=m["mean_dr"].ravel(), mean_dt=m["mean_dt"].ravel()))
        if not self.has_means:
            df = df.drop(columns=["mean_dr", "mean_dt"])
        return df


def _msd_bins(tracks: Tracks, pc: dict, edges: np.ndarray, bin_by: str, threads: int | None = None) -> np.ndarray:
    """(T, G) bin of each (origin, grain): r at the origin, or at the grain's first valid frame ("first")."""
    bins = origin_bins(tracks, pc, edges, threads)
    if bin_by == "first":
        first = np.argmax(pc["valid"], axis=0)
        b0 = bins[first, np.arange(tracks.n_grains)]
        bins = np.where(pc["valid"], b0[None, :], -1)
    return bins


def _msd_fields(pc: dict, profile, edges: np.ndarray, flow_removal: str, means: bool):
    """The correlation kernel's left and right fields (Fields made per grain batch), accumulators and omega_bin."""
    every = bool(pc["valid"].all())  # then m == 1: x * m == x, the same numbers without the temporaries
    m = np.broadcast_to(np.float64(1.0), pc["r"].shape) if every else pc["valid"].astype(np.float64)
    # centre coordinates per grain (MSD is translation invariant) to keep round-off small
    with np.errstate(invalid="ignore"):
        cnt = np.maximum(m.sum(0), 1)
        mean_r = (pc["r"] if every else pc["r"] * m).sum(0) / cnt
        mean_s = (pc["s"] if every else pc["s"] * m).sum(0) / cnt
    if every:
        r, s = Field(np.subtract, pc["r"], mean_r), Field(np.subtract, pc["s"], mean_s)
    else:
        r, s = (Field(lambda x, mu, w: (x - mu) * w, pc[k], mu, m) for k, mu in (("r", mean_r), ("s", mean_s)))
    left = right = [m, r, s, Field(np.multiply, r, r), Field(np.multiply, s, s), Field(np.multiply, r, s)]
    accs = list(_MSD_ACC) if means else [a if k not in (_SR, _SS) else [] for k, a in enumerate(_MSD_ACC)]
    omega_bin = np.zeros(len(edges) - 1)
    if flow_removal == "initial":
        R = Field(np.multiply, pc["R"], m)
        left = left + [R, Field(np.multiply, R, R), Field(np.multiply, R, s), Field(np.multiply, R, r)]
        accs = accs + _MSD_ACC_INITIAL
        node = np.where(np.isfinite(profile["r_mean"]), profile["r_mean"], 0.5 * (edges[1:] + edges[:-1]))
        omega_bin = omega_interpolator(profile)(node.to_numpy() if hasattr(node, "to_numpy") else node)
    return left, right, accs, omega_bin


def compute_msd(tracks: Tracks, bin_width: float = 1.0, edges: np.ndarray | None = None,
                flow_removal: str = "current", profile: pd.DataFrame | None = None,
                max_lag: int | None = None, keep_lag: int | None = None, bin_by: str = "origin",
                n_groups: int = 32, mem_bytes: float = 4e8, block: int | None = None,
                means: bool = False, pc: dict | None = None, groups: np.ndarray | None = None,
                threads: int | None = None) -> MSDResult:
    """MSDs <dr^2>, <(R dtheta)^2>, <dr R dtheta> (d^2) per bin of initial r, over grains and time origins.

    Parameters
    ----------
    tracks : Tracks
        Polar tracks whose displacements are summed (r in d, theta in rad, frame_dt in s).
    bin_width, edges : float, numpy.ndarray or None
        Width of the initial-r bins, d, used when no explicit bin edges (d) are given.
    flow_removal, bin_by : str
        One of FLOW_REMOVAL; "origin" (bin by r at each time origin) or "first" (at the first valid frame).
    profile : pandas.DataFrame or None
        velocity_profile table (computed on the same edges if None; postproc.analysis passes a finer one for
        "current" removal, AnalysisParameters.flow_bin_width, since 1 d bins bias D_rt).
    max_lag, keep_lag : int or None
        Longest lag (default n_frames - 1) and lags kept per bootstrap unit (default 30 s), frames.
    n_groups : int
        Number of azimuthal sectors that carry the bootstrap (bootstrap.origin_sectors).
    mem_bytes, block : float, int or None
        Working memory of the correlation kernel (bytes) and its FFT origin-block length (frames, default
        max(max_lag, 64)).
    means : bool
        Also sum the mean displacements <dr>, <R dtheta> (columns mean_dr, mean_dt; ~25% more work).
    pc : dict or None
        polar_coordinates(tracks, profile, flow_removal) when already computed (shared with Green-Kubo).
    groups : numpy.ndarray or None
        Bootstrap unit in 0..n_groups-1 of each grain (n_grains,) or of each (origin, grain) pair
        (n_frames, n_grains) (default: the grain's azimuthal sector at the origin, bootstrap.origin_sectors).
    threads : int or None
        Grain groups summed at once by the correlation kernel, and grain blocks of the polar coordinates and bins
        (default: postproc.threads.default_threads()); the sums do not depend on it.

    Returns
    -------
    MSDResult
        The sums (pairs, d, d^2) per bin and lag, over all grains and per group.
    """
    check_flow_removal(flow_removal)
    if bin_by not in ("origin", "first"):
        raise ValueError(f"bin_by must be 'origin' or 'first'; got {bin_by!r}")
    T = tracks.n_frames
    if T < 2:
        raise ValueError(f"trajectory needs >= 2 frames, got {T}")
    if edges is None:
        edges = bin_edges(tracks.r, bin_width)
    edges = np.asarray(edges, dtype=np.float64)
    max_lag = T - 1 if max_lag is None else int(min(max(max_lag, 1), T - 1))
    if keep_lag is None:
        keep_lag = int(np.ceil(30.0 / tracks.frame_dt)) + 1
    keep_lag = int(min(max(keep_lag, 1), max_lag))
    if profile is None and flow_removal != "none":
        profile = velocity_profile(tracks, edges=edges)
    if pc is None:
        pc = polar_coordinates(tracks, profile, flow_removal, threads=threads)
    bins = _msd_bins(tracks, pc, edges, bin_by, threads)
    left, right, accs, omega_bin = _msd_fields(pc, profile, edges, flow_removal, means)
    if groups is None:
        groups = origin_sectors(tracks.theta, n_groups)
    ng = max(1, int(n_groups))
    total, per_group, visits = binned_correlations(bins, left, right, accs, len(edges) - 1, max_lag, keep_lag,
                                                   groups, ng, mem_bytes, block, threads=threads)
    return MSDResult(edges=edges, lags=np.arange(max_lag + 1), frame_dt=tracks.frame_dt, sums=total,
                     group_sums=per_group, n=visits, flow_removal=flow_removal, omega_bin=omega_bin,
                     wheel_radius=tracks.wheel_radius, meta=dict(bin_by=bin_by), has_means=means)


def msd(tracks: Tracks, bin_width: float = 1.0, flow_removal: str = "current", **kw) -> pd.DataFrame:
    """Tidy MSD table straight from Tracks (see MSDResult.table).

    Parameters
    ----------
    tracks, bin_width, flow_removal, **kw : as in compute_msd
        Polar tracks, the r-bin width (d), one of FLOW_REMOVAL, and any further argument of compute_msd.

    Returns
    -------
    pandas.DataFrame
        r_lo, r_hi (d), n, lag, t (s), msd_rr, msd_tt, msd_rt (d^2), flow_removal, n_pairs.
    """
    return compute_msd(tracks, bin_width=bin_width, flow_removal=flow_removal, **kw).table()
