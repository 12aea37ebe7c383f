"""Coverage of the diffusivity estimators on synthetic walks with a known, uniform diffusion tensor.

Units: D in d^2/s, times in s, angles in deg. One trial = one synthetic trajectory
(postproc.synthetic.random_walk, white steps or Ornstein-Uhlenbeck velocities) analysed as
`couette analyze` does (velocity profile, flow removal "current", MSD slopes with bootstrap CIs,
Green-Kubo running integrals with bootstrap CIs, phi_min). For every well-populated radial bin it
records estimate, CI and truth; `summarise` pools trials: mean of the estimates over trials (the
per-trial bin-averaged estimate, so the standard error is over independent trials), its standard
error, and the fraction of (trial, bin) CIs that contain the truth.

The ensemble is stationary and of uniform density where it is measured: walkers start uniformly
over r_range, much wider than the analysed bins (r_lo >= r_window[0], r_hi <= r_window[1]), whose
margins exceed a few diffusion lengths over the run. This matters: where the density of grains has
a radial gradient, the Eulerian mean tangential velocity (the profile the flow removal subtracts)
includes the diffusive flux -D_rt d(ln rho)/dr, so the removed "flow" is off by that much, the
residual tangential drift correlates with radial steps, and D_rt (the Green-Kubo running integral
most, growing with the lag) is biased; a dense Couette flow has a uniform density away from walls.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from . import angles as pang
from . import diffusion as pdiff
from . import greenkubo as pgk
from . import msd as pmsd
from . import profile as pprof
from . import synthetic
from .analysis import AnalysisParameters

TRUE_D = synthetic.tensor_from_axes(0.02, 0.05, 30.0)  # D_min along 30 deg: D_rt != 0, phi_min defined


def expected_factor(method: str, window, ou_tau: float | None, frame_dt: float) -> float:
    """E[estimate] / D of a diffusivity estimator for a uniform tensor D on synthetic.random_walk's steps.

    1 for white steps. For the AR(1) (discretised Ornstein-Uhlenbeck) velocities, the exact expectation over the
    window: the Green-Kubo running integral D(K)/D = (dt/tau)(1/2 + a(1 - a^K)/(1 - a)) averaged over the window's
    lags, or half the OLS slope of MSD(n)/D = (dt^2/tau)(n + 2 sum_{m<n} (n - m) a^m) over it (a = exp(-dt/tau)).

    Parameters
    ----------
    method : str
        "gk" (Green-Kubo running integral); anything else is the MSD slope.
    window : sequence of two floats
        (T0, T1) lag window of the estimator, in s.
    ou_tau : float or None
        Velocity correlation time of the OU walk in s; None for white steps.
    frame_dt : float
        Time between frames, in s.

    Returns
    -------
    float
        The expected estimate divided by the true D (dimensionless).
    """
    if ou_tau is None:
        return 1.0
    dt, a = frame_dt, np.exp(-frame_dt / ou_tau)
    n = np.arange(int(np.ceil(window[1] / dt)) + 2)
    t = n * dt
    w = (t >= window[0] - 1e-9) & (t <= window[1] + 1e-9)
    if method == "gk":
        return float(np.mean((dt / ou_tau) * (0.5 + a * (1 - a ** n[w]) / (1 - a))))
    m = np.arange(1, n.max() + 1)
    msd = np.array([(dt * dt / ou_tau) * (k + 2 * np.sum((k - m[:k - 1]) * a ** m[:k - 1])) for k in n])
    return float(0.5 * np.polyfit(t[w], msd[w], 1)[0])


def trial(seed: int, ou_tau: float | None = None, n_grains: int = 5000, n_frames: int = 481, frame_dt: float = 0.5,
          D=TRUE_D, gk_windows=((5.0, 30.0), (20.0, 60.0), (85.0, 185.0)), fit_window=(5.0, 30.0),
          r_range=(-10.0, 26.0), r_window=(2.0, 14.0), n_boot: int = 200) -> pd.DataFrame:
    """Estimates of one synthetic trajectory with a known uniform tensor, with CIs and the expected value.

    Methods: "msd" (slopes over fit_window), "gk" (one row set per window in gk_windows), "phi_min" (exact tensor
    angle from the MSD tensor).

    Parameters
    ----------
    seed : int
        Seed of the walk and the bootstrap.
    ou_tau : float, optional
        Velocity correlation time of an OU walk, in s; None for white steps.
    n_grains : int
        Number of walkers.
    n_frames : int
        Number of frames.
    frame_dt : float
        Time between frames, in s.
    D : array_like
        The true 2x2 diffusion tensor (rr, rt; rt, tt) in d^2/s.
    gk_windows : sequence of (float, float)
        Green-Kubo plateau windows, in s.
    fit_window : sequence of two floats
        MSD-slope fit window, in s.
    r_range : sequence of two floats
        Range of the walkers' initial r, in d.
    r_window : sequence of two floats
        Only bins inside it (d) are kept.
    n_boot : int
        Bootstrap resamples per CI.

    Returns
    -------
    pandas.DataFrame
        One row per (method, window, quantity, bin): seed, method, window ("T0-T1" in s), quantity (D_rr, D_tt, D_rt
        or phi_min_exact), bin, est, lo, hi, truth (D in d^2/s, phi in degrees).
    """
    D = np.asarray(D, dtype=np.float64)
    tr = synthetic.random_walk(n_grains=n_grains, n_frames=n_frames, frame_dt=frame_dt, D=D, r_range=r_range,
                               wheel_radius=40.0, v_profile=lambda r: 0.2 * np.exp(-0.15 * r), seed=seed,
                               ou_tau=ou_tau, flow_at="mid")
    edges = pprof.bin_edges(tr.r, 1.0)
    prof = pprof.velocity_profile(tr, edges=edges)
    flow = pprof.velocity_profile(tr, bin_width=AnalysisParameters.flow_bin_width)  # as couette analyze removes it
    keep = int(np.ceil(fit_window[1] / frame_dt)) + 1
    res = pmsd.compute_msd(tr, edges=edges, profile=flow, max_lag=keep, keep_lag=keep)
    samples = pdiff.bootstrap_tensors(res, fit_window, n_boot, seed)
    diff = pdiff.diffusivity_table(res, fit_window, prof, samples=samples)
    ok = (edges[:-1] >= r_window[0] - 1e-9) & (edges[1:] <= r_window[1] + 1e-9)
    rows = []

    def add(method, window, tab, comps):
        f = expected_factor(method, window, ou_tau, frame_dt)
        truth = dict(rr=f * D[0, 0], tt=f * D[1, 1], rt=f * D[0, 1])
        for c in comps:
            for b in np.nonzero(ok)[0]:
                rows.append(dict(seed=seed, method=method, window=f"{window[0]:g}-{window[1]:g}", quantity=f"D_{c}",
                                 bin=int(b), est=tab[f"D_{c}"].iloc[b], lo=tab[f"D_{c}_lo"].iloc[b],
                                 hi=tab[f"D_{c}_hi"].iloc[b], truth=truth[c]))

    add("msd", fit_window, diff, ("rr", "tt", "rt"))
    phi = pang.phi_min_table(diff, samples=samples)
    phi_true = float(pang.phi_min_exact(D[0, 0], D[1, 1], D[0, 1]))
    for b in np.nonzero(ok)[0]:
        rows.append(dict(seed=seed, method="phi_min", window=f"{fit_window[0]:g}-{fit_window[1]:g}",
                         quantity="phi_min_exact", bin=int(b), est=phi["phi_min_exact_deg"].iloc[b],
                         lo=phi["phi_min_exact_lo"].iloc[b], hi=phi["phi_min_exact_hi"].iloc[b], truth=phi_true))
    L = int(np.ceil(max(w[1] for w in gk_windows) / frame_dt)) + 1
    vac = pgk.compute_vacf(tr, edges=edges, profile=flow, max_lag=L, keep_lag=L)
    for w in gk_windows:
        add("gk", w, pgk.green_kubo_table(vac, w, prof, n_boot, seed), ("rr", "tt", "rt"))
    return pd.DataFrame(rows)


def summarise(trials: pd.DataFrame) -> pd.DataFrame:
    """Pool trials per (method, window, quantity): bias and CI coverage.

    Parameters
    ----------
    trials : pandas.DataFrame
        Rows of `trial`, several seeds concatenated.

    Returns
    -------
    pandas.DataFrame
        One row per (method, window, quantity): n_trials, truth, mean (of the per-trial bin means), se (its standard
        error), z = (mean - truth)/se, coverage (fraction of (trial, bin) CIs holding the truth), n_ci (finite CIs).
        truth, mean and se in d^2/s for D, degrees for phi_min.
    """
    out = []
    for key, g in trials.groupby(["method", "window", "quantity"], sort=False):
        per = g.groupby("seed")["est"].mean()
        n = per.size
        mean = per.mean()
        se = per.std(ddof=1) / np.sqrt(n) if n > 1 else np.nan
        truth = g["truth"].iloc[0]
        fin = np.isfinite(g["lo"]) & np.isfinite(g["hi"])
        cov = ((g["lo"] <= truth) & (truth <= g["hi"]))[fin].mean() if fin.any() else np.nan
        out.append(dict(method=key[0], window=key[1], quantity=key[2], n_trials=n, truth=truth, mean=mean, se=se,
                        z=(mean - truth) / se if se > 0 else np.nan, coverage=cov, n_ci=int(fin.sum())))
    return pd.DataFrame(out)
