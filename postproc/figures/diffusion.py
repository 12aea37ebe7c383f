"""Figs. 8-10, 17, 18 of the paper: D (d²/s) against the local shear rate (1/s), D_rθ(r), Green–Kubo against MSD slopes.

Each function draws into the axes it is given."""
from __future__ import annotations

import numpy as np

from .. import paper as P
from ..tables import mid
from ._style import (
    PAPER_STYLE,
    RR_COLOR,
    RT_COLOR,
    TT_COLOR,
    _below,
    _errbar,
    _log,
    _note,
    _one_run_note,
    _tag,
    _title,
)


def _shear_k(run, comp, method="msd"):
    sf = run.shear_fits
    if sf is None:
        return np.nan, np.nan
    row = sf[(sf["method"] == method) & (sf["component"] == comp)]
    if not len(row):
        return np.nan, np.nan
    return float(row["k"].iloc[0]), float(row["k_err"].iloc[0])


def d_vs_shear_rate(run, *, ax) -> None:
    """Fig. 8: D_θθ and D_rr vs local shear rate γ̇ (log-log, one run) with this run's D = k γ̇ fits (r > 2 d)

    and the paper's D_θθ = 0.200 γ̇ (solid), D_rr = 0.108 γ̇ (dashed).

    Parameters
    ----------
    run : RunData
        The run: diffusivity.csv (D in d^2/s, shear_rate in 1/s) and shear_fits.csv.
    ax : matplotlib.axes.Axes
        Log-log D against shear rate.
    """
    fig = ax.figure
    _title(fig, 8, f"D vs local shear rate ({run.label})")
    d = run.diff
    g = d["shear_rate"].to_numpy(float)
    near = d["r_lo"].to_numpy(float) < 2 - 1e-9
    for comp, c, mk, name in (("tt", TT_COLOR, "o", "D_θθ"), ("rr", RR_COLOR, "s", "D_rr")):
        y = d[f"D_{comp}"].to_numpy(float)
        ok = np.isfinite(y) & (g > 0)
        _errbar(ax, g[ok & ~near], y[ok & ~near], d[f"D_{comp}_lo"][ok & ~near], d[f"D_{comp}_hi"][ok & ~near],
                fmt=mk, color=c, ms=6, label=f"{name}, r ≥ 2 d")
        if (ok & near).any():
            ax.plot(g[ok & near], y[ok & near], mk, mfc="none", color=c, ms=7, label=f"{name}, r < 2 d (dragged)")
        k, ke = _shear_k(run, comp)
        gg = np.geomspace(max(np.nanmin(g[g > 0]) if (g > 0).any() else 1e-3, 1e-6) / 2,
                          (np.nanmax(g) if (g > 0).any() else 1) * 2, 20)
        if np.isfinite(k):
            ax.plot(gg, k * gg, "-" if comp == "tt" else "--", color=c, lw=1,
                    label=f"fit {name} = ({k:.3g} ± {ke:.2g}) γ̇ d²")
    gp = g[np.isfinite(g) & (g > 0)]
    gg = np.geomspace(gp.min() / 2, gp.max() * 2, 20) if gp.size else np.geomspace(1e-3, 1, 20)
    ax.plot(gg, P.value("k_tt_1mHz") * gg, "-", **PAPER_STYLE, label=f"paper D_θθ = {P.text('k_tt_1mHz')} γ̇")
    ax.plot(gg, P.value("k_rr_1mHz") * gg, "--", **PAPER_STYLE, label=f"paper D_rr = {P.text('k_rr_1mHz')} γ̇")
    _log(ax)
    ax.set_xlabel("local shear rate γ̇ (1/s)")
    ax.set_ylabel("D (d²/s)")
    ax.legend(loc="upper left")
    _note(ax, "error bars: 95% bootstrap over grains", "lower right")


def d_vs_shear_rate_all_runs(runs, *, axs) -> None:
    """Fig. 9: (A) D vs γ̇ for r > 2 d for every run (wheel frequencies), (B) D/γ̇ (d²) vs γ̇ with the

    paper's D_θθ = 0.223 γ̇ (solid) and D_rr = 0.108 γ̇ (dashed).

    Parameters
    ----------
    runs : list of RunData
        Every run given, one colour per wheel frequency f_mhz (mHz).
    axs : numpy.ndarray of matplotlib.axes.Axes
        (A) D in d^2/s and (B) D/shear rate in d^2, against shear rate (1/s).
    """
    fig = axs[0, 0].figure
    _title(fig, 9, "D and D/γ̇ over all runs (r > 2 d)")
    marks = "o^sDvP*X"
    allg, ally = {"rr": [], "tt": []}, {"rr": [], "tt": []}
    for i, run in enumerate(runs):
        d = run.diff
        d = d[d["r_lo"] >= 2 - 1e-9]
        g = d["shear_rate"].to_numpy(float)
        for comp, c, name in (("tt", TT_COLOR, "D_θθ"), ("rr", RR_COLOR, "D_rr")):
            y = d[f"D_{comp}"].to_numpy(float)
            ok = np.isfinite(y) & (g > 0)
            lab = f"{name}, {_tag(run)} (f = {run.f_mhz:g} mHz)"
            _errbar(axs[0, 0], g[ok], y[ok], d[f"D_{comp}_lo"][ok], d[f"D_{comp}_hi"][ok], fmt=marks[i % 8],
                    color=c, ms=5, alpha=0.85, label=lab)
            _errbar(axs[0, 1], g[ok], y[ok] / g[ok], d[f"D_{comp}_lo"][ok] / g[ok], d[f"D_{comp}_hi"][ok] / g[ok],
                    fmt=marks[i % 8], color=c, ms=5, alpha=0.85, label=lab)
            allg[comp].append(g[ok])
            ally[comp].append(y[ok])
    gall = np.concatenate(allg["tt"] + allg["rr"]) if allg["tt"] else np.array([1e-3, 1e-1])
    gg = np.geomspace(max(gall.min() / 2, 1e-7), gall.max() * 2, 20) if gall.size else np.geomspace(1e-3, 1, 5)
    for comp, c, ls in (("tt", TT_COLOR, "-"), ("rr", RR_COLOR, "--")):
        g = np.concatenate(allg[comp]) if allg[comp] else np.array([])
        y = np.concatenate(ally[comp]) if ally[comp] else np.array([])
        if g.size:
            k = (g * y).sum() / (g * g).sum()
            axs[0, 0].plot(gg, k * gg, ls, color=c, lw=1)
            axs[0, 1].axhline(k, color=c, ls=ls, lw=1, label=f"simulated D_{comp}/γ̇ = {k:.3g} d² (all runs)")
    axs[0, 0].plot(gg, P.value("k_tt_all") * gg, "-", **PAPER_STYLE, label=f"paper {P.text('k_tt_all')} γ̇")
    axs[0, 0].plot(gg, P.value("k_rr_all") * gg, "--", **PAPER_STYLE, label=f"paper {P.text('k_rr_all')} γ̇")
    axs[0, 1].axhline(P.value("k_tt_all"), ls="-", **PAPER_STYLE, label=f"paper D_θθ/γ̇ = {P.text('k_tt_all')}")
    axs[0, 1].axhline(P.value("k_rr_all"), ls="--", **PAPER_STYLE, label=f"paper D_rr/γ̇ = {P.text('k_rr_all')}")
    for ax in axs[0]:
        _log(ax, "x")
        ax.set_xlabel("local shear rate γ̇ (1/s)")
    _log(axs[0, 0], "y")
    axs[0, 0].set_ylabel("D (d²/s)")
    axs[0, 1].set_ylabel("D / γ̇ (d²)")
    axs[0, 1].set_ylim(bottom=0)
    axs[0, 0].set_title("(A) D vs γ̇")
    axs[0, 1].set_title("(B) D/γ̇ vs γ̇")
    h0, l0 = axs[0, 0].get_legend_handles_labels()
    h1, l1 = axs[0, 1].get_legend_handles_labels()
    keep = [(h, l) for h, l in zip(h0 + h1, l0 + l1) if not l.startswith("paper 0.")]
    seen = {}
    for h, l in keep:
        seen.setdefault(l, h)
    fig.legend(list(seen.values()), list(seen.keys()), loc="outside lower center", ncol=3, fontsize=8)
    _one_run_note(axs[0, 1], runs)


def d_rt_profile(run, *, ax) -> None:
    """Fig. 10: D_rθ(r) from MSD slopes with 95% CIs, beside D_rr/10 for the 'order of magnitude below' scale.


    Parameters
    ----------
    run : RunData
        The run whose diffusivity.csv gives D_rt and D_rr (d^2/s) per r bin (d).
    ax : matplotlib.axes.Axes
        D_rt(r) with its CIs.
    """
    fig = ax.figure
    _title(fig, 10, f"off-diagonal diffusivity D_rθ ({run.label})")
    d = run.diff
    r = mid(d)
    _errbar(ax, r, d["D_rt"], d["D_rt_lo"], d["D_rt_hi"], fmt="o", color=RT_COLOR, ms=6, label="D_rθ (MSD slopes)")
    ax.plot(r, d["D_rr"] / 10, ":", color=RR_COLOR, label="D_rr / 10 (scale)")
    ax.plot(r, -d["D_rr"] / 10, ":", color=RR_COLOR)
    ax.axhline(0, color="k", lw=0.8)
    ax.set_xlabel("r (d)")
    ax.set_ylabel("D_rθ (d²/s)")
    ax.legend(loc="upper right")
    _note(ax, "paper: |D_rθ| ≈ D_rr/10, negative away from the wheel", "lower right")


def green_kubo_vs_msd(run, *, ax) -> None:
    """Fig. 17: D_rr, D_θθ from Green–Kubo integrals (points, 95% CIs) with the MSD-slope D(r) as lines

    (solid tangential, dashed radial).

    Parameters
    ----------
    run : RunData
        The run: diffusivity_gk.csv against diffusivity.csv (d^2/s, r in d).
    ax : matplotlib.axes.Axes
        Green-Kubo points and MSD-slope lines against r.
    """
    fig = ax.figure
    gk = run.gk
    _title(fig, 17, f"Green–Kubo vs MSD diffusivities ({run.label})")
    d = run.diff
    for comp, c, mk, ls, name in (("tt", TT_COLOR, "o", "-", "D_θθ"), ("rr", RR_COLOR, "s", "--", "D_rr")):
        _errbar(ax, mid(gk), gk[f"D_{comp}"], gk[f"D_{comp}_lo"], gk[f"D_{comp}_hi"], fmt=mk, color=c, ms=6,
                label=f"{name} Green–Kubo")
        ax.plot(mid(d), d[f"D_{comp}"], ls, color=c, lw=1.5, label=f"{name} MSD slope")
    _log(ax, "y")
    ax.set_xlabel("r (d)")
    ax.set_ylabel("D (d²/s)")
    ax.legend(loc="upper right")
    if "gk_t0" in gk:
        _note(ax, f"plateau window {gk['gk_t0'].iloc[0]:.3g}–{gk['gk_t1'].iloc[0]:.3g} s (paper: {P.text('gk_window').split(' (')[0]})")


def d_rt_cross_correlation(run, *, ax) -> None:
    """Fig. 18: D_rθ(r) from the symmetrised velocity cross-correlation (points, 95% CIs), from MSD slopes

    (squares) and from the random walk with the measured v(r) (line).

    Parameters
    ----------
    run : RunData
        The run: diffusivity_gk.csv, diffusivity.csv and its walk (D_rt in d^2/s).
    ax : matplotlib.axes.Axes
        D_rt(r) three ways.
    """
    fig = ax.figure
    _title(fig, 18, f"D_rθ from cross-correlation, MSD and walk ({run.label})")
    gk, d = run.gk, run.diff
    _errbar(ax, mid(gk), gk["D_rt"], gk["D_rt_lo"], gk["D_rt_hi"], fmt="o", color=RT_COLOR, ms=6,
            label="cross-correlation (Green–Kubo)")
    _errbar(ax, mid(d) + 0.08, d["D_rt"], d["D_rt_lo"], d["D_rt_hi"], fmt="s", color="tab:brown", ms=5,
            mfc="none", label="MSD slopes (Fig. 10)")
    vals = np.concatenate([gk[c].to_numpy(float) for c in ("D_rt_lo", "D_rt_hi")]
                          + [d[c].to_numpy(float) for c in ("D_rt_lo", "D_rt_hi")])
    vals = vals[np.isfinite(vals)]
    span = max(np.abs(vals).max(), 1e-12) * 1.3 if vals.size else 1.0
    w = getattr(run, "walk", None)
    off = []
    if w is not None and w.get("diff_rt") is not None:
        for mode, wd in w["diff_rt"].items():
            y = wd["D_rt"].to_numpy(float)
            ax.plot(mid(wd), np.clip(y, -span, span), "-" if mode == "initial" else ":", color="k", lw=1.5,
                    label=f"random walk, flow removal '{mode}'")
            big = np.abs(y) > span
            if big.any():
                off.append(f"walk '{mode}' off scale (clipped) at r = {', '.join(f'{x:g}' for x in mid(wd)[big])} d: "
                           f"D_rθ down to {y[big].min():.2g} d²/s" if y[big].min() < 0 else
                           f"walk '{mode}' off scale (clipped) up to {y[big].max():.2g} d²/s")
    ax.set_ylim(-span, span)
    ax.axhline(0, color="k", lw=0.8)
    ax.set_xlabel("r (d)")
    ax.set_ylabel("D_rθ (d²/s)")
    ax.legend(loc="upper right")
    _below(fig, "paper: data negative away from the wheel; walk always positive (its sign convention, §VI); "
                "here θ̂ is along the wheel's motion\n" + "\n".join(off))
