"""Figs. 4-7 of the paper: mean squared displacements (d²) against lag t (s), and the velocity autocorrelation (Fig. 5).

Each function draws into the axes it is given."""
from __future__ import annotations

import numpy as np

from .. import paper as P
from ..tables import band_rows, sel_bin
from ..tables import bins as r_bins
from ._style import (
    PAPER_STYLE,
    RR_COLOR,
    TT_COLOR,
    _colors,
    _log,
    _missing,
    _note,
    _title,
)


def _msd_fit(t, y, t1):
    ok = np.isfinite(y) & (t <= t1 + 1e-9) & (t > 0)
    if ok.sum() < 2:
        return None
    return np.polyfit(t[ok], y[ok], 1)


def msd_in_band(run, *, ax) -> None:
    """Fig. 4: <(RΔθ)²> and <Δr²> vs t for grains starting at 2 < r < 3 d; dotted lines: linear fits t < 30 s.


    Parameters
    ----------
    run : RunData
        The run whose msd.csv (t in s, MSDs in d^2) is drawn for its 2 < r < 3 d bin.
    ax : matplotlib.axes.Axes
        One panel: the two MSDs and their fits against t.
    """
    fig = ax.figure
    m, (lo, hi) = band_rows(run.msd)
    _title(fig, 4, f"MSD for {lo:g} < r < {hi:g} d ({run.label})")
    t = m["t"].to_numpy(float)
    t1 = P.value("fit_window")[1]
    for col, c, name in (("msd_tt", TT_COLOR, "tangential ⟨(RΔθ)²⟩"), ("msd_rr", RR_COLOR, "radial ⟨Δr²⟩")):
        y = m[col].to_numpy(float)
        ax.plot(t, y, "o", color=c, ms=3.5, label=name)
        p = _msd_fit(t, y, t1)
        if p is not None:
            tt = np.linspace(0, min(t.max(), t1), 50)
            ax.plot(tt, np.polyval(p, tt), ":", color="k", lw=1.5)
            ax.text(tt[-1], np.polyval(p, tt[-1]), f"  slope/2 = {p[0] / 2:.3g} d²/s", color=c, fontsize=8.5,
                    va="center")
    ax.axvline(t1, color="0.7", lw=0.8, ls="-.")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("mean squared displacement (d²)")
    ax.legend(loc="upper left")
    ax.set_xlim(0, t.max() if t.size else 1)
    ax.set_ylim(bottom=0)
    _note(ax, "dotted: linear fits for t < 30 s (as the paper); mean flow removed", "lower right")


def _msd_panels(run, axs, log: bool, walk=None):
    """Radial (top) and tangential (bottom) MSDs of every initial-r bin into the two axes; walk: dashed lines."""
    bins = [b for b in r_bins(run.msd)]
    cols = _colors(len(bins))
    marks = "os^vDPX*<>"
    for i, (b, c) in enumerate(zip(bins, cols)):
        m = sel_bin(run.msd, *b).sort_values("t")
        m = m[m["t"] > 0] if log else m
        t = m["t"].to_numpy(float)
        for ax, col in ((axs[0, 0], "msd_rr"), (axs[1, 0], "msd_tt")):
            y = m[col].to_numpy(float)
            if log:
                y = np.where(y > 0, y, np.nan)
            ax.plot(t, y, "-", color=c, lw=1.0 if walk is not None else 1.6, marker=marks[i % len(marks)], ms=4,
                    markevery=0.15,
                    label=f"{b[0]:g}–{b[1]:g} d" + (" (data)" if walk is not None else ""))
            if walk is not None:
                w = walk[(walk["r_lo"].round(9) == b[0]) & (walk["flow_removal"] == run.flow_removal)].sort_values("t")
                if len(w):
                    ax.plot(w["t"], w[col], "--", color=c, lw=2.0)
    for ax, name in ((axs[0, 0], "radial ⟨Δr²⟩ (d²)"), (axs[1, 0], "tangential ⟨(RΔθ)²⟩ (d²)")):
        ax.set_ylabel(name)
        if log:
            _log(ax)
    axs[1, 0].set_xlabel("t (s)")
    if log:
        for ax, col in ((axs[0, 0], "msd_rr"), (axs[1, 0], "msd_tt")):
            m = run.msd[run.msd["t"] > 0]
            y = m[col].to_numpy(float)
            y = y[y > 0]
            if y.size:
                t = np.array([m["t"].min(), m["t"].max()])
                y0 = np.nanmedian(y) / np.nanmedian(m["t"])
                ax.plot(t, y0 * t, "-", color="k", lw=2.2, label="slope 1 (diffusive)")
    axs[0, 0].legend(loc="upper left", ncol=2, title="initial r")
    if walk is not None:
        axs[0, 0].plot([], [], "--", color="0.3", lw=2, label="random walk")
        axs[0, 0].legend(loc="upper left", ncol=2, title="initial r")


def msd_by_layer(run, *, axs) -> None:
    """Fig. 6: radial (top) and tangential (bottom) MSDs for every initial-r bin, linear axes.


    Parameters
    ----------
    run : RunData
        The run: msd.csv, one curve per initial-r bin (d), MSDs in d^2 against t in s.
    axs : numpy.ndarray of matplotlib.axes.Axes
        Radial MSDs on top, tangential below, linear axes.
    """
    fig = axs[0, 0].figure
    _msd_panels(run, axs, False)
    _title(fig, 6, f"MSDs at different distances from the wheel ({run.label})")
    for ax in axs[:, 0]:
        ax.set_ylim(bottom=0)
        ax.set_xlim(left=0)


def msd_by_layer_log(run, *, axs) -> None:
    """Fig. 7: the MSDs of Fig. 6 on log-log axes with a slope-1 (diffusive) line.


    Parameters
    ----------
    run : RunData
        Same run tables as msd_by_layer (msd.csv, d^2 against s).
    axs : numpy.ndarray of matplotlib.axes.Axes
        The top and bottom panels, now log-log.
    """
    fig = axs[0, 0].figure
    _msd_panels(run, axs, True)
    _title(fig, 7, f"MSDs, log-log ({run.label})")


def velocity_autocorrelation(run, *, axs) -> None:
    """Fig. 5: velocity autocorrelation C(t)/C(0) for 2 < r < 3 d, radial and tangential (A), and the

    running Green–Kubo integrals D(t) (d²/s) with the plateau window used (B).

    Parameters
    ----------
    run : RunData
        The run: vacf.csv (lag t in s) and diffusivity_gk.csv (D in d^2/s).
    axs : numpy.ndarray of matplotlib.axes.Axes
        (A) C(t)/C(0), (B) running Green-Kubo D(t).
    """
    fig = axs[0, 0].figure
    vac = run.vacf
    if vac is None or not len(vac):
        _title(fig, 5, "velocity autocorrelation")
        _missing(axs[0, 0], "no vacf table")
        return
    m, (lo, hi) = band_rows(vac)
    _title(fig, 5, f"velocity autocorrelation, {lo:g} < r < {hi:g} d ({run.label})")
    t = m["t"].to_numpy(float)
    ax = axs[0, 0]
    for col, c, name in (("c_rr", RR_COLOR, "radial"), ("c_tt", TT_COLOR, "tangential")):
        y = m[col].to_numpy(float)
        ax.plot(t, y / y[0], "o-", color=c, ms=3, label=f"{name} (C(0) = {y[0]:.2g} d²/s²)")
    ax.axhline(0, color="k", lw=0.8)
    ax.axvline(P.value("decorrelation_s"), **PAPER_STYLE, ls="--", label="paper: decorrelated within ~4 s")
    ax.set_xlim(0, min(t.max(), 40) if t.size else 1)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("⟨v(0) v(t)⟩ / ⟨v²⟩")
    ax.set_title("(A) autocorrelation")
    ax.legend(loc="upper right")
    ax = axs[0, 1]
    for col, c, name in (("D_rr_run", RR_COLOR, "radial"), ("D_tt_run", TT_COLOR, "tangential")):
        ax.plot(t, m[col], "-", color=c, label=f"{name}: Δt Σ C")
    gk = run.gk
    if gk is not None and "gk_t0" in gk:
        t0, t1 = float(gk["gk_t0"].iloc[0]), float(gk["gk_t1"].iloc[0])
        ax.axvspan(t0, t1, color="0.85", label=f"plateau window used: {t0:.3g}–{t1:.3g} s")
        g = sel_bin(gk, lo, hi)
        for col, c in (("D_rr", RR_COLOR), ("D_tt", TT_COLOR)):
            if len(g):
                ax.hlines(g[col].iloc[0], t0, t1, color=c, lw=2.5)
    ax.axvspan(*P.value("gk_window"), color="0.6", alpha=0.15, label=f"paper's window {P.text('gk_window').split(' (')[0]}")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("running integral D(t) (d²/s)")
    ax.set_title("(B) cumulative sum (Green–Kubo)")
    ax.set_xlim(0, max(t.max() if t.size else 1, 10))
    ax.legend(loc="lower right")
