"""Figs. 1-3 of the paper: the cell, the mean tangential velocity v_θ(r)/V0 and its resolvable window (Eq. 9).

r in d from the wheel surface, velocities in d/s (V0 the wheel's surface speed); each function draws into the axes it is given."""
from __future__ import annotations

import numpy as np

from .. import paper as P
from ..tables import resolvable
from ._style import (
    PAPER_STYLE,
    _log,
    _missing,
    _note,
    _one_run_note,
    _run_colors,
    _tag,
    _title,
)


def _profile_v(run):
    p = run.profile
    ok = np.isfinite(p["v_theta"].to_numpy(float))
    return p[ok]


def cell_snapshot(run, tracks=None, *, ax) -> None:
    """Fig. 1 analogue: grains at the first frame (circles to scale), coloured by each grain's mean

    tangential speed over the run (log colour scale, d/s); the wheel (r = 0) and the ring drawn as circles.

    Parameters
    ----------
    run : RunData
        The run (its sense and ring_radius).
    tracks : Tracks, optional
        Its trajectory (R in d, theta in rad, frame_dt in s); a note when None.
    ax : matplotlib.axes.Axes
        Receives the cell, x and y in d, equal aspect.
    """
    from matplotlib.collections import EllipseCollection
    from matplotlib.colors import LogNorm

    fig = ax.figure
    _title(fig, 1, "simulated cell (first frame)")
    if tracks is None:
        _missing(ax, "no trajectory readable")
        return
    Ri = tracks.wheel_radius
    R0 = tracks.R[0]
    th0 = tracks.theta[0] * getattr(run, "sense", 1)
    x, y = R0 * np.cos(th0), R0 * np.sin(th0)
    dth = np.nan_to_num(tracks.theta[-1] - tracks.theta[0])
    T = (tracks.n_frames - 1) * tracks.frame_dt
    speed = np.abs(np.nanmean(tracks.R, axis=0) * dth / max(T, 1e-12))
    speed = np.clip(speed, 1e-4, None)
    dia = np.where(np.isfinite(tracks.diameter), tracks.diameter, 1.0)
    ec = EllipseCollection(dia, dia, np.zeros_like(dia), units="xy", offsets=np.column_stack([x, y]),
                           transOffset=ax.transData, cmap="viridis", norm=LogNorm(vmin=max(speed.min(), 1e-4),
                                                                                  vmax=max(speed.max(), 2e-4)),
                           edgecolors="none")
    ec.set_array(speed)
    ax.add_collection(ec)
    tt = np.linspace(0, 2 * np.pi, 400)
    ax.plot(Ri * np.cos(tt), Ri * np.sin(tt), color="k", lw=1.5, label="wheel surface (r = 0)")
    ring = getattr(run, "ring_radius", None)
    if ring:
        ax.plot(ring * np.cos(tt), ring * np.sin(tt), color="0.4", lw=1.5, label="outer ring")
    lim = (ring or np.nanmax(R0)) * 1.05
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_aspect("equal")
    ax.set_xlabel("x (d)")
    ax.set_ylabel("y (d)")
    ax.legend(loc="upper right")
    fig.colorbar(ec, ax=ax, shrink=0.8, label="grain's mean tangential speed (d/s)")
    _note(ax, f"{tracks.n_grains} grains; paper: ~40,000 disks, R_i = 44.6 d, R_o = 110.9 d")


def velocity_profile(run, *, axs) -> None:
    """Fig. 2: v_θ/V0 vs r, (A) linear, (B) log, with this run's exponential and gaussian fits (r < 7.5 d)

    and the paper's 1.071 exp(-0.521 r), 0.925 exp(-0.284 r - 0.0534 r²).

    Parameters
    ----------
    run : RunData
        The run: profile.csv (r_mid in d, v_theta in d/s) and V0 (d/s).
    axs : numpy.ndarray of matplotlib.axes.Axes
        Two panels, linear (A) and log (B) v_theta/V0.
    """
    from ..profile import fit_profile

    fig = axs[0, 0].figure
    _title(fig, 2, f"mean tangential velocity ({run.label})")
    p = _profile_v(run)
    V0 = run.V0
    r = p["r_mid"].to_numpy(float)
    v = p["v_theta"].to_numpy(float) / V0
    e = p["v_theta_err"].to_numpy(float) / V0
    prof = run.profile.copy()
    prof["resolvable"] = resolvable(prof, V0, run.frame_dt)
    fit = fit_profile(prof, v0=V0)
    rr = np.linspace(0, max(P.value("fit_r_max"), np.nanmax(r) if r.size else 1), 200)
    res = resolvable(p, V0, run.frame_dt)
    for k, ax in enumerate(axs[0]):
        ax.errorbar(r[res], v[res], yerr=e[res], fmt="^", color="k", ms=5, capsize=2, label="simulation", zorder=5)
        if (~res).any():
            ax.plot(r[~res], v[~res], "^", mfc="none", color="k", ms=5, label="simulation, not resolvable (Eq. 9)")
        rs = rr[rr <= (np.nanmax(r) if r.size else rr[-1]) + 0.5]
        if np.isfinite(fit["exp_a"]):
            ax.plot(rs, fit["exp_a"] * np.exp(-fit["exp_b"] * rs), "--", color="tab:blue",
                    label=f"exp fit: {fit['exp_a']:.3g} exp(-{fit['exp_b']:.3g} r)")
        if np.isfinite(fit["gauss_a"]):
            ax.plot(rs, fit["gauss_a"] * np.exp(-fit["gauss_b"] * rs - fit["gauss_c"] * rs ** 2), "-",
                    color="tab:orange", label=f"gauss fit: {fit['gauss_a']:.3g} exp(-{fit['gauss_b']:.3g} r "
                                              f"{'-' if fit['gauss_c'] >= 0 else '+'} {abs(fit['gauss_c']):.3g} r²)")
        a, b = P.EXP_FIT
        ax.plot(rr, a * np.exp(-b * rr), "--", **PAPER_STYLE, label=f"paper exp: {P.text('exp_a')} exp(-{P.text('exp_b')} r)")
        a, b, c = P.GAUSS_FIT
        ax.plot(rr, a * np.exp(-b * rr - c * rr ** 2), ":", **PAPER_STYLE, label=f"paper gauss: {P.text('gauss_a')} exp(-{P.text('gauss_b')} r - {P.text('gauss_c')} r²)")
        ax.axvline(P.value("fit_r_max"), color="0.7", lw=0.8, ls="-.")
        ax.set_xlabel("r (d)")
        ax.set_ylabel("v_θ / V0")
        ax.set_xlim(0, rr[-1])
        if k == 1:
            _log(ax, "y")
            pos = v[np.isfinite(v) & (v > 0)]
            lo = min(pos.min() if pos.size else 1e-3, 0.5 * run.profile["v_min_resolvable"].iloc[0] / V0)
            ax.set_ylim(max(lo * 0.5, 1e-5), 2)
            ax.set_title("(B) log scale")
        else:
            ax.set_ylim(-0.05, 1.15)
            ax.set_title("(A) linear scale")
    h, l = axs[0, 0].get_legend_handles_labels()
    fig.legend(h, l, loc="outside lower center", ncol=3, fontsize=8.5)
    _note(axs[0, 1], f"V0 = {V0:.3g} d/s (f = {run.f_mhz:g} mHz); fits over resolvable bins (Eq. 9), r < 7.5 d",
          "upper right")


def velocity_profiles_by_frame_rate(runs, *, axs) -> None:
    """Fig. 3: v_θ/V0 vs r for every run (frame rates 1/Δt), (A) all bins, (B) only bins inside each run's

    resolvable window (1/N)(1/20)(d/Δt) <= v <= 0.1 d/Δt (Eq. 9, drawn as bands), with a line ∝ exp(-1.25 r).

    Parameters
    ----------
    runs : list of RunData
        Every run given; each run's frame rate is 1/frame_dt (Hz).
    axs : numpy.ndarray of matplotlib.axes.Axes
        Panels (A) all bins and (B) resolvable bins only.
    """
    fig = axs[0, 0].figure
    _title(fig, 3, "velocity profile vs frame rate and the resolvable window")
    cols = _run_colors(len(runs))
    allr, allv = [], []
    for run, c in zip(runs, cols):
        p = _profile_v(run)
        r = p["r_mid"].to_numpy(float)
        v = p["v_theta"].to_numpy(float) / run.V0
        res = resolvable(p, run.V0, run.frame_dt)
        lab = f"{_tag(run)}: 1/Δt = {1 / run.frame_dt:.3g} Hz, N = {run.n_frames}, f = {run.f_mhz:g} mHz"
        axs[0, 0].plot(r, np.abs(v), "o-", color=c, ms=4, label=lab)
        axs[0, 1].plot(r[res], v[res], "o", color=c, ms=5, label=lab)
        lo = run.profile["v_min_resolvable"].iloc[0] / run.V0
        hi = run.profile["v_max_resolvable"].iloc[0] / run.V0
        axs[0, 1].axhspan(lo, min(hi, 10), color=c, alpha=0.08)
        for ax in axs[0]:
            ax.axhline(lo, color=c, lw=0.8, ls=":")
            if hi < 2:
                ax.axhline(hi, color=c, lw=0.8, ls="--")
        allr.append(r[res])
        allv.append(v[res])
    r = np.concatenate(allr) if allr else np.array([])
    v = np.concatenate(allv) if allv else np.array([])
    rmax = max(float(np.nanmax([run.profile["r_hi"].max() for run in runs])), 8.0)
    rr = np.linspace(0, rmax, 100)
    ok = np.isfinite(v) & (v > 0) & (r >= 3)
    if ok.sum() >= 1:  # paper's tail slope, anchored at the resolvable tail data (geometric mean)
        a = np.exp(np.mean(np.log(v[ok]) + P.value("tail_b") * r[ok]))
        r2 = rr[rr >= 2]
        axs[0, 1].plot(r2, a * np.exp(-P.value("tail_b") * r2), "--", **PAPER_STYLE,
                       label=f"paper tail ∝ exp(-{P.text('tail_b')} r) (anchored on r ≥ 3 d)")
    if ok.sum() >= 2:
        sl, ic = np.polyfit(r[ok], np.log(v[ok]), 1)
        axs[0, 1].plot(rr, np.exp(ic + sl * rr), "-", color="k", lw=1,
                       label=f"simulated tail: exp({sl:.3g} r), all runs, r ≥ 3 d")
    for k, ax in enumerate(axs[0]):
        _log(ax, "y")
        ax.set_xlabel("r (d)")
        ax.set_ylabel("|v_θ| / V0" if k == 0 else "v_θ / V0")
        ax.set_xlim(0, rmax)
    axs[0, 0].set_title("(A) all bins; dotted/dashed: Eq. 9 limits", fontsize=10)
    axs[0, 1].set_title("(B) resolvable bins (bands: Eq. 9 windows)", fontsize=10)
    h, l = axs[0, 1].get_legend_handles_labels()
    fig.legend(h, l, loc="outside lower center", ncol=2, fontsize=8.5)
    _one_run_note(axs[0, 1], runs)
