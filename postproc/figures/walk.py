"""Figs. 11, 12 of the paper: the random walk with the measured v(r) over the data (MSDs in d², D in d²/s).

Each function draws into the axes it is given."""
from __future__ import annotations

from .. import paper as P
from ..tables import mid
from ._style import (
    RR_COLOR,
    TT_COLOR,
    FigureUnavailable,
    _below,
    _errbar,
    _log,
    _note,
    _title,
)
from .msd import _msd_panels


def walk_msd_over_data(run, *, axs) -> None:
    """Fig. 11: the random walk's MSDs (dashed, walk with this run's measured v(r) and fitted c1, c2) over the

    data's MSDs (thin solid), radial top, tangential bottom, same flow removal as the data.

    Parameters
    ----------
    run : RunData
        The run with its random walk (run.walk: msd, c1, c2 in d s^1/2) and msd.csv.
    axs : numpy.ndarray of matplotlib.axes.Axes
        Radial (top) and tangential (bottom) MSDs, d^2 against s.
    """
    walk = getattr(run, "walk", None)
    if walk is None or walk.get("msd") is None:
        raise FigureUnavailable("random walk not run: " + str((walk or {}).get("error", "no walk")))
    fig = axs[0, 0].figure
    _msd_panels(run, axs, False, walk=walk["msd"])
    _title(fig, 11, f"random walk (dashed) over the data (solid), {run.label}")
    for ax in axs[:, 0]:
        ax.set_ylim(bottom=0)
        ax.set_xlim(left=0)
    _below(fig, f"walk: v(r) = measured profile, L_r = c1 γ̇^½, L_θ = c2 γ̇^½, τ = 1 s; "
                f"c1 = {walk['c1']:.3g}, c2 = {walk['c2']:.3g}\n({walk['how']}); paper: c1 = {P.text('c1')}, c2 = {P.text('c2')}")


def d_profile_data_and_walk(run, *, ax) -> None:
    """Fig. 12: D_rr(r), D_θθ(r) from the data (points, 95% CIs) and from the random walk (lines).


    Parameters
    ----------
    run : RunData
        The run: diffusivity.csv and run.walk's diffusivity table (d^2/s).
    ax : matplotlib.axes.Axes
        D against r (d), data and walk.
    """
    walk = getattr(run, "walk", None)
    fig = ax.figure
    _title(fig, 12, f"D vs r: data and random walk ({run.label})")
    d = run.diff
    r = mid(d)
    for comp, c, mk, name in (("tt", TT_COLOR, "o", "D_θθ"), ("rr", RR_COLOR, "s", "D_rr")):
        _errbar(ax, r, d[f"D_{comp}"], d[f"D_{comp}_lo"], d[f"D_{comp}_hi"], fmt=mk, color=c, ms=6,
                label=f"{name} data")
        if walk is not None and walk.get("diff") is not None:
            w = walk["diff"]
            ax.plot(mid(w), w[f"D_{comp}"], "-" if comp == "tt" else "--", color=c, lw=1.8, label=f"{name} walk")
    ax.axvspan(0, 2, color="0.9", zorder=0, label="r < 2 d (paper: walk overestimates)")
    _log(ax, "y")
    ax.set_xlabel("r (d)")
    ax.set_ylabel("D (d²/s)")
    ax.legend(loc="upper right")
    if walk is None or walk.get("diff") is None:
        _note(ax, "random walk not available: " + str((walk or {}).get("error", "")))
