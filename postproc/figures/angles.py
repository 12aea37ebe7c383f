"""Figs. 14-16 of the paper: D_φφ(φ) (d²/s) and the angle of minimum diffusivity φ_min(r) (degrees from r̂ toward θ̂).

Each function draws into the axes it is given."""
from __future__ import annotations

import numpy as np

from .. import paper as P
from ..tables import bins as r_bins
from ..tables import diffusive_band, mid, resolvable, sel_bin
from ._style import (
    _below,
    _colors,
    _errbar,
    _log,
    _note,
    _one_run_note,
    _run_colors,
    _tag,
    _title,
)


def d_phiphi_vs_angle(run, *, ax) -> None:
    """Fig. 14: D_φφ(φ) (d²/s) per initial-r bin, φ from r̂ toward θ̂, minimum φ_min marked by filled circles.


    Parameters
    ----------
    run : RunData
        The run: angles.csv (D_phiphi in d^2/s per phi in degrees) and phi_min.csv.
    ax : matplotlib.axes.Axes
        D_phiphi against phi, one curve per bin.
    """
    fig = ax.figure
    _title(fig, 14, f"D along an axis at angle φ from r̂ ({run.label})")
    a = run.angles
    pm = run.phi_min
    bins = r_bins(a)
    from ..angles import d_phiphi

    for b, c in zip(bins, _colors(len(bins))):
        s = sel_bin(a, *b).sort_values("phi_deg")
        ax.plot(s["phi_deg"], s["D_phiphi"], "-", color=c, label=f"{b[0]:g}–{b[1]:g} d")
        ax.fill_between(s["phi_deg"], s["D_phiphi_lo"], s["D_phiphi_hi"], color=c, alpha=0.12)
        p = sel_bin(pm, *b)
        dd = sel_bin(run.diff, *b)
        if len(p) and np.isfinite(p["phi_min_deg"].iloc[0]) and len(dd):
            ph = float(p["phi_min_deg"].iloc[0])
            ax.plot([ph], d_phiphi(dd["D_rr"].iloc[0], dd["D_tt"].iloc[0], dd["D_rt"].iloc[0], [ph]).ravel(),
                    "o", color=c, ms=8, mec="k")
    _log(ax, "y")
    ax.set_xlabel("φ (degrees from r̂ toward θ̂)")
    ax.set_ylabel("D_φφ (d²/s)")
    ax.set_xlim(-90, 90)
    ax.set_xticks(np.arange(-90, 91, 30))
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), title="initial r")
    _below(fig, "filled circles: φ_min (parabola within ±30° of the minimum, as the paper); bands: 95% CI")


def _phi_min_series(ax, pm, color, marker, label, exact=False, shift=0.0):
    col = "phi_min_exact" if exact else "phi_min"
    r = mid(pm) + shift
    _errbar(ax, r, pm[f"{col}_deg"], pm[f"{col}_lo"], pm[f"{col}_hi"], fmt=marker, color=color, ms=6, label=label)


def phi_min_profile(run, chain_angle=None, *, ax) -> None:
    """Fig. 15: φ_min(r) (degrees) with 95% CIs; the force-chain mean angle (this run's if measured, and the

    paper's 20-30°) as bands; the diffusive bins from 3 d (postproc.tables.diffusive_band) shaded.

    Parameters
    ----------
    run : RunData
        The run whose phi_min.csv (degrees per r bin in d) is drawn.
    chain_angle : dict, optional
        The simulated force-chain angle: phi, lo, hi in degrees from r-hat.
    ax : matplotlib.axes.Axes
        phi_min against r, -90 to 90 degrees.
    """
    fig = ax.figure
    _title(fig, 15, f"angle of minimum diffusivity vs r ({run.label})")
    _phi_min_series(ax, run.phi_min, "k", "o", "φ_min (parabola fit, paper's method)")
    r = mid(run.phi_min)
    ax.plot(r + 0.12, run.phi_min["phi_min_exact_deg"], "x", color="tab:purple", ms=7,
            label="φ_min (tensor minor axis, shifted +0.12 d)")
    ax.axhspan(*P.CHAIN_ANGLE, color="0.8", alpha=0.6, label=f"paper: force-chain angle {P.text('chain_angle')}°")
    if chain_angle is not None and np.isfinite(chain_angle.get("phi", np.nan)):
        lo, hi = chain_angle.get("lo", np.nan), chain_angle.get("hi", np.nan)
        ax.axhline(chain_angle["phi"], color="tab:orange", lw=2, label=f"simulated chain angle {chain_angle['phi']:.3g}°")
        if np.isfinite(lo) and np.isfinite(hi):
            ax.axhspan(lo, hi, color="tab:orange", alpha=0.15, label="its 95% CI (with the bins' spread)")
    ax.axhline(0, color="k", lw=0.8)
    band = run.diff[diffusive_band(run.diff, run.meta, 3.0)] if run.diff is not None else None
    if band is not None and len(band):  # the bins the far-field φ_min averages; beyond them the MSDs are caged
        ax.axvspan(band["r_lo"].min(), band["r_hi"].max(), color="tab:green", alpha=0.1,
                   label="diffusive bins (the far-field mean)")
    ax.set_ylim(-90, 90)
    ax.set_yticks(np.arange(-90, 91, 30))
    ax.set_xlabel("r (d)")
    ax.set_ylabel("φ_min (degrees from r̂)")
    ax.legend(loc="upper right", fontsize=7)
    if chain_angle is None:
        _note(ax, "simulated force-chain angle not available (see report)", "upper left")


def phi_min_all_runs(runs, *, ax) -> None:
    """Fig. 16: φ_min(r) for every run given, resolvable bins only, and for the random walk (open circles,

    linear fit), as the paper.

    Parameters
    ----------
    runs : list of RunData
        Every run given (phi_min.csv and profile.csv of each) and the main run's walk.
    ax : matplotlib.axes.Axes
        phi_min (degrees) against r (d) for all of them.
    """
    fig = ax.figure
    _title(fig, 16, "φ_min vs r for every run and the random walk")
    cols = _run_colors(len(runs))
    marks = "s^Dv<>P"
    for i, (run, c) in enumerate(zip(runs, cols)):
        pm = run.phi_min.copy()
        res = dict(zip(run.profile["r_lo"].round(9), resolvable(run.profile, run.V0, run.frame_dt)))
        keep = np.array([res.get(x, True) for x in pm["r_lo"].round(9)], bool)
        _phi_min_series(ax, pm[keep], c, marks[i % 7], shift=0.08 * (i - (len(runs) - 1) / 2), label=f"{_tag(run)} (f = {run.f_mhz:g} mHz, 1/Δt = {1 / run.frame_dt:.3g} Hz)")
        w = getattr(run, "walk", None)
        if w is not None and w.get("phi_min") is not None and i == 0:
            wp = w["phi_min"]
            r, y = mid(wp), wp["phi_min_deg"].to_numpy(float)
            ax.plot(r, y, "o", mfc="none", color="k", ms=8, label=f"random walk ({w['flow_removal_phi']} removal)")
            ok = np.isfinite(y)
            if ok.sum() >= 2:
                p = np.polyfit(r[ok], y[ok], 1)
                ax.plot(r, np.polyval(p, r), "-", color="k", lw=1, label="walk: linear fit")
    ax.axhspan(*P.CHAIN_ANGLE, color="0.8", alpha=0.6, label=f"paper: force-chain angle {P.text('chain_angle')}°")
    ax.axhline(0, color="k", lw=0.8)
    ax.set_ylim(-90, 90)
    ax.set_yticks(np.arange(-90, 91, 30))
    ax.set_xlabel("r (d)")
    ax.set_ylabel("φ_min (degrees from r̂)")
    ax.legend(loc="lower right", fontsize=7.5)
    _one_run_note(ax, runs)
