"""One figure per figure of Utter & Behringer, PRE 69, 031308 (2004), drawn from `couette analyze` tables.

Every ``fig_<label>`` returns a matplotlib Figure (Agg backend, nothing shown); <label> is the paper's
LaTeX label with '-' written '_' (Fig. 2 ``VvsR`` -> fig_VvsR, Fig. 3 ``VvsR-1mHzXXs`` ->
fig_VvsR_1mHzXXs, ...). FIGURES lists them in the paper's order: (number, label, function name,
caption). Units as the analysis: r = R - R_i in mean diameters d from the wheel surface, t in paper
seconds, D in d^2/s, shear rate in 1/s, angles in degrees from r-hat toward theta-hat. The paper's
fits and lines (shared/paper/numbers.md) are overlaid in grey, labelled "paper".

Single-run figures take a run object (postproc.report.RunData: attributes name, label, V0 (d/s),
f_mhz, frame_dt (s), n_frames and the analysis tables profile, profile_fit, msd, diff, gk, vacf,
angles, phi_min, shear_fits as DataFrames or None, and .walk for the random walk). Multi-run
figures (Figs. 3, 9, 16) take a list of runs and say on the figure when only one was given.
"""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

#: The paper's numbers used as overlays (numbers.md).
PAPER = dict(
    V0=0.28, exp=(1.071, 0.521), gauss=(0.925, 0.284, 0.0534), tail_b=1.25, fit_r_max=7.5,
    k_tt_1mHz=0.200, k_rr_1mHz=0.108, k_tt_all=0.223, k_rr_all=0.108, fit_window=(5.0, 30.0),
    decorrelation_s=4.0, gk_window=(85.0, 185.0), chain_angle=(20.0, 30.0), c1=0.48, c2=0.66,
    pixels_per_d=20.0, levy_r=(4.0, 5.0),
)

FIGURES = [
    (1, "expt-schematic", "fig_expt_schematic", "The simulated cell: wheel, ring and grains, coloured by mean speed"),
    (2, "VvsR", "fig_VvsR", "v_θ(r)/V0, linear and log, with exponential and gaussian fits (r < 7.5 d)"),
    (3, "VvsR-1mHzXXs", "fig_VvsR_1mHzXXs", "v_θ(r) per frame rate and the resolvable-velocity window (Eq. 9)"),
    (4, "TRdff-l2", "fig_TRdff_l2", "MSD vs t for 2 < r < 3 d with linear fits for t < 30 s"),
    (5, "autocorr", "fig_autocorr", "Velocity autocorrelation for 2 < r < 3 d and its running integral"),
    (6, "Rdff-alllayers", "fig_Rdff_alllayers", "MSDs for every initial-r bin, linear axes"),
    (7, "Rdff-all-log", "fig_Rdff_all_log", "MSDs for every initial-r bin, log-log, slope-1 line"),
    (8, "DvsShearRate", "fig_DvsShearRate", "D vs local shear rate (one run)"),
    (9, "DvsShear-all3-both", "fig_DvsShear_all3_both", "D and D/γ̇ vs γ̇ for every run given (r > 2 d)"),
    (10, "Drt", "fig_Drt", "Off-diagonal D_rθ(r)"),
    (11, "simdata", "fig_simdata", "Random-walk MSDs (measured v(r)) over the data"),
    (12, "DvsR-all", "fig_DvsR_all", "D(r): data vs random walk"),
    (13, "stress-chains-auto", "fig_stress_chains_auto", "Force chains and their mean orientation"),
    (14, "diffvsangle", "fig_diffvsangle", "D_φφ(φ) per bin with its minimum"),
    (15, "dffangVSr", "fig_dffangVSr", "φ_min(r) (one run) against the force-chain angle"),
    (16, "dffangVSr-all", "fig_dffangVSr_all", "φ_min(r) for every run given and for the random walk"),
    (17, "dff-crr", "fig_dff_crr", "Green–Kubo D_rr, D_θθ vs MSD-slope D"),
    (18, "dffRT-crr", "fig_dffRT_crr", "D_rθ from the velocity cross-correlation, MSD slopes and the walk"),
    (19, "levy", "fig_levy", "Lévy-like trajectories at the band's edge"),
    (20, "vortex", "fig_vortex", "Transient vortices in 25 s of trajectories"),
]

PAPER_STYLE = dict(color="0.45", lw=1.6, zorder=1)
RR_COLOR, TT_COLOR, RT_COLOR = "tab:blue", "tab:red", "tab:green"

plt.rcParams.update({"font.size": 10.5, "axes.titlesize": 11, "legend.fontsize": 8.5, "figure.dpi": 110,
                     "savefig.dpi": 110, "axes.grid": True, "grid.alpha": 0.25})


# ----------------------------------------------------------------------------- helpers

def _fig(ncols=1, nrows=1, w=6.4, h=4.4, **kw):
    fig, ax = plt.subplots(nrows, ncols, figsize=(w * ncols if ncols > 1 else w, h * nrows), squeeze=False,
                           layout="constrained", **kw)
    fig._couette_tight = False  # constrained layout already fits the axes; _below() asks for a tight box
    return fig, ax


def _log(ax, which="both"):
    """Log axes without the crowded minor-tick labels matplotlib puts on spans under a decade."""
    from matplotlib.ticker import LogLocator, NullFormatter

    for name in ("x", "y") if which == "both" else (which,):
        axis = getattr(ax, f"{name}axis")
        getattr(ax, f"set_{name}scale")("log")
        axis.set_major_locator(LogLocator(base=10, numticks=12))
        axis.set_minor_formatter(NullFormatter())


def _below(fig, text):
    """A note under the axes (kept inside the saved PNG by bbox_inches='tight')."""
    fig._couette_tight = True
    fig.text(0.5, -0.005, text, ha="center", va="top", fontsize=8.5,
             bbox=dict(boxstyle="round", fc="lightyellow", ec="0.6", alpha=0.9))


def resolvable(profile, V0, frame_dt):
    """Bins whose |v_θ| the paper's Eq. 9 calls resolvable: >= (1/N)(1/20)(d/Δt), and <= 0.1 d/Δt only when the
    wheel's surface speed exceeds d/Δt (paper §III.A: otherwise the upper cutoff is 'not necessary')."""
    v = np.abs(profile["v_theta"].to_numpy(float))
    lo = profile["v_min_resolvable"].to_numpy(float)
    hi = profile["v_max_resolvable"].to_numpy(float)
    need_upper = V0 * frame_dt > 1.0
    return np.isfinite(v) & (v >= lo) & ((v <= hi) | (not need_upper))


def _title(fig, number, text):
    import textwrap

    t = f"Fig. {number} analogue — {text}"
    fig.suptitle(textwrap.fill(t, width=max(40, int(fig.get_figwidth() * 10))), fontsize=11.5)


def _note(ax, text, loc="lower left"):
    pos = {"lower left": (0.02, 0.03, "left", "bottom"), "upper right": (0.98, 0.97, "right", "top"),
           "upper left": (0.02, 0.97, "left", "top"), "lower right": (0.98, 0.03, "right", "bottom")}[loc]
    ax.text(pos[0], pos[1], text, transform=ax.transAxes, ha=pos[2], va=pos[3], fontsize=8.5,
            bbox=dict(boxstyle="round", fc="lightyellow", ec="0.6", alpha=0.9), zorder=10)


def _one_run_note(ax, runs, loc="upper right"):
    if len(runs) == 1:
        _note(ax, "only one run given: the paper compares several\n"
                  "(sweep runs pass more RUN_DIRs to `couette report`)", loc=loc)


def _bins(df):
    """Sorted unique (r_lo, r_hi) pairs of a tidy table."""
    return sorted(set(zip(df["r_lo"].round(9), df["r_hi"].round(9))))


def _sel_bin(df, lo, hi):
    return df[(df["r_lo"].round(9) == round(lo, 9)) & (df["r_hi"].round(9) == round(hi, 9))]


def _band_rows(df, r_a=2.0, r_b=3.0):
    """Rows of the bin covering r_a < r < r_b (the bin whose centre is nearest (r_a + r_b)/2)."""
    bins = _bins(df)
    if not bins:
        return df.iloc[0:0], (np.nan, np.nan)
    mid = 0.5 * (r_a + r_b)
    lo, hi = min(bins, key=lambda b: abs(0.5 * (b[0] + b[1]) - mid))
    return _sel_bin(df, lo, hi).sort_values("t" if "t" in df else "r_lo"), (lo, hi)


def _tag(run):
    """Short legend name of a run: its report tag (R1, R2, ...) or its name."""
    return getattr(run, "tag", None) or run.name


def _run_colors(n):
    return [plt.get_cmap("tab10")(i % 10) for i in range(max(n, 1))]


def _colors(n, cmap="viridis"):
    cm = plt.get_cmap(cmap)
    return [cm(x) for x in np.linspace(0.0, 0.9, max(n, 1))]


def _errbar(ax, x, y, lo, hi, **kw):
    y = np.asarray(y, float)
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    yerr = np.vstack([np.where(np.isfinite(lo), y - lo, 0), np.where(np.isfinite(hi), hi - y, 0)])
    yerr = np.clip(yerr, 0, None)
    return ax.errorbar(x, y, yerr=yerr, capsize=2.5, **kw)


def _mid(df):
    return 0.5 * (df["r_lo"].to_numpy(float) + df["r_hi"].to_numpy(float))


def _missing(ax, text):
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center", fontsize=10, wrap=True,
            bbox=dict(boxstyle="round", fc="mistyrose", ec="0.5"))
    ax.set_xticks([])
    ax.set_yticks([])


def placeholder(number, label, reason) -> plt.Figure:
    """A figure saying which paper figure is missing and why (optional module absent or failing)."""
    fig, ax = _fig(w=6.4, h=3.2)
    ax = ax[0, 0]
    ax.axis("off")
    ax.text(0.5, 0.55, f"Fig. {number} ({label}) not drawn", ha="center", va="center", fontsize=14,
            transform=ax.transAxes)
    ax.text(0.5, 0.3, reason, ha="center", va="center", fontsize=9.5, transform=ax.transAxes, wrap=True)
    return fig


def _profile_v(run):
    p = run.profile
    ok = np.isfinite(p["v_theta"].to_numpy(float))
    return p[ok]


# ----------------------------------------------------------------------------- Fig. 1

def fig_expt_schematic(run, tracks=None) -> plt.Figure:
    """Fig. 1 analogue: grains at the first frame (circles to scale), coloured by each grain's mean
    tangential speed over the run (log colour scale, d/s); the wheel (r = 0) and the ring drawn as circles."""
    from matplotlib.collections import EllipseCollection
    from matplotlib.colors import LogNorm

    fig, axs = _fig(w=6.4, h=6.0)
    ax = axs[0, 0]
    _title(fig, 1, "simulated cell (first frame)")
    if tracks is None:
        _missing(ax, "no trajectory readable")
        return fig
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
    return fig


# ----------------------------------------------------------------------------- Fig. 2

def fig_VvsR(run) -> plt.Figure:
    """Fig. 2: v_θ/V0 vs r, (A) linear, (B) log, with this run's exponential and gaussian fits (r < 7.5 d)
    and the paper's 1.071 exp(-0.521 r), 0.925 exp(-0.284 r - 0.0534 r²)."""
    from .profile import fit_profile

    fig, axs = _fig(2, 1, w=5.6, h=4.4)
    _title(fig, 2, f"mean tangential velocity ({run.label})")
    p = _profile_v(run)
    V0 = run.V0
    r = p["r_mid"].to_numpy(float)
    v = p["v_theta"].to_numpy(float) / V0
    e = p["v_theta_err"].to_numpy(float) / V0
    prof = run.profile.copy()
    prof["resolvable"] = resolvable(prof, V0, run.frame_dt)
    fit = fit_profile(prof, v0=V0)
    rr = np.linspace(0, max(PAPER["fit_r_max"], np.nanmax(r) if r.size else 1), 200)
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
        a, b = PAPER["exp"]
        ax.plot(rr, a * np.exp(-b * rr), "--", **PAPER_STYLE, label="paper exp: 1.071 exp(-0.521 r)")
        a, b, c = PAPER["gauss"]
        ax.plot(rr, a * np.exp(-b * rr - c * rr ** 2), ":", **PAPER_STYLE, label="paper gauss: 0.925 exp(-0.284 r - 0.0534 r²)")
        ax.axvline(PAPER["fit_r_max"], color="0.7", lw=0.8, ls="-.")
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
    return fig


# ----------------------------------------------------------------------------- Fig. 3

def fig_VvsR_1mHzXXs(runs) -> plt.Figure:
    """Fig. 3: v_θ/V0 vs r for every run (frame rates 1/Δt), (A) all bins, (B) only bins inside each run's
    resolvable window (1/N)(1/20)(d/Δt) <= v <= 0.1 d/Δt (Eq. 9, drawn as bands), with a line ∝ exp(-1.25 r)."""
    fig, axs = _fig(2, 1, w=5.6, h=4.6)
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
        a = np.exp(np.mean(np.log(v[ok]) + PAPER["tail_b"] * r[ok]))
        r2 = rr[rr >= 2]
        axs[0, 1].plot(r2, a * np.exp(-PAPER["tail_b"] * r2), "--", **PAPER_STYLE,
                       label="paper tail ∝ exp(-1.25 r) (anchored on r ≥ 3 d)")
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
    return fig


# ----------------------------------------------------------------------------- Figs. 4-7

def _msd_fit(t, y, t1):
    ok = np.isfinite(y) & (t <= t1 + 1e-9) & (t > 0)
    if ok.sum() < 2:
        return None
    return np.polyfit(t[ok], y[ok], 1)


def fig_TRdff_l2(run) -> plt.Figure:
    """Fig. 4: <(RΔθ)²> and <Δr²> vs t for grains starting at 2 < r < 3 d; dotted lines: linear fits t < 30 s."""
    fig, axs = _fig(w=6.4, h=4.6)
    ax = axs[0, 0]
    m, (lo, hi) = _band_rows(run.msd)
    _title(fig, 4, f"MSD for {lo:g} < r < {hi:g} d ({run.label})")
    t = m["t"].to_numpy(float)
    t1 = PAPER["fit_window"][1]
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
    return fig


def _msd_panels(run, log: bool, number, walk=None):
    fig, axs = _fig(1, 2, w=7.0, h=3.6, sharex=True)
    bins = [b for b in _bins(run.msd)]
    cols = _colors(len(bins))
    marks = "os^vDPX*<>"
    for i, (b, c) in enumerate(zip(bins, cols)):
        m = _sel_bin(run.msd, *b).sort_values("t")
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
    return fig, axs


def fig_Rdff_alllayers(run) -> plt.Figure:
    """Fig. 6: radial (top) and tangential (bottom) MSDs for every initial-r bin, linear axes."""
    fig, axs = _msd_panels(run, False, 6)
    _title(fig, 6, f"MSDs at different distances from the wheel ({run.label})")
    for ax in axs[:, 0]:
        ax.set_ylim(bottom=0)
        ax.set_xlim(left=0)
    return fig


def fig_Rdff_all_log(run) -> plt.Figure:
    """Fig. 7: the MSDs of Fig. 6 on log-log axes with a slope-1 (diffusive) line."""
    fig, axs = _msd_panels(run, True, 7)
    _title(fig, 7, f"MSDs, log-log ({run.label})")
    return fig


def fig_autocorr(run) -> plt.Figure:
    """Fig. 5: velocity autocorrelation C(t)/C(0) for 2 < r < 3 d, radial and tangential (A), and the
    running Green–Kubo integrals D(t) (d²/s) with the plateau window used (B)."""
    fig, axs = _fig(2, 1, w=5.6, h=4.4)
    vac = run.vacf
    if vac is None or not len(vac):
        _title(fig, 5, "velocity autocorrelation")
        _missing(axs[0, 0], "no vacf table")
        return fig
    m, (lo, hi) = _band_rows(vac)
    _title(fig, 5, f"velocity autocorrelation, {lo:g} < r < {hi:g} d ({run.label})")
    t = m["t"].to_numpy(float)
    ax = axs[0, 0]
    for col, c, name in (("c_rr", RR_COLOR, "radial"), ("c_tt", TT_COLOR, "tangential")):
        y = m[col].to_numpy(float)
        ax.plot(t, y / y[0], "o-", color=c, ms=3, label=f"{name} (C(0) = {y[0]:.2g} d²/s²)")
    ax.axhline(0, color="k", lw=0.8)
    ax.axvline(PAPER["decorrelation_s"], **PAPER_STYLE, ls="--", label="paper: decorrelated within ~4 s")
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
        g = _sel_bin(gk, lo, hi)
        for col, c in (("D_rr", RR_COLOR), ("D_tt", TT_COLOR)):
            if len(g):
                ax.hlines(g[col].iloc[0], t0, t1, color=c, lw=2.5)
    ax.axvspan(*PAPER["gk_window"], color="0.6", alpha=0.15, label="paper's window 85–185 s")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("running integral D(t) (d²/s)")
    ax.set_title("(B) cumulative sum (Green–Kubo)")
    ax.set_xlim(0, max(t.max() if t.size else 1, 10))
    ax.legend(loc="lower right")
    return fig


# ----------------------------------------------------------------------------- Figs. 8-10

def _shear_k(run, comp, method="msd"):
    sf = run.shear_fits
    if sf is None:
        return np.nan, np.nan
    row = sf[(sf["method"] == method) & (sf["component"] == comp)]
    if not len(row):
        return np.nan, np.nan
    return float(row["k"].iloc[0]), float(row["k_err"].iloc[0])


def fig_DvsShearRate(run) -> plt.Figure:
    """Fig. 8: D_θθ and D_rr vs local shear rate γ̇ (log-log, one run) with this run's D = k γ̇ fits (r > 2 d)
    and the paper's D_θθ = 0.200 γ̇ (solid), D_rr = 0.108 γ̇ (dashed)."""
    fig, axs = _fig(w=6.4, h=4.8)
    ax = axs[0, 0]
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
    ax.plot(gg, PAPER["k_tt_1mHz"] * gg, "-", **PAPER_STYLE, label="paper D_θθ = 0.200 γ̇")
    ax.plot(gg, PAPER["k_rr_1mHz"] * gg, "--", **PAPER_STYLE, label="paper D_rr = 0.108 γ̇")
    _log(ax)
    ax.set_xlabel("local shear rate γ̇ (1/s)")
    ax.set_ylabel("D (d²/s)")
    ax.legend(loc="upper left")
    _note(ax, "error bars: 95% bootstrap over grains", "lower right")
    return fig


def fig_DvsShear_all3_both(runs) -> plt.Figure:
    """Fig. 9: (A) D vs γ̇ for r > 2 d for every run (wheel frequencies), (B) D/γ̇ (d²) vs γ̇ with the
    paper's D_θθ = 0.223 γ̇ (solid) and D_rr = 0.108 γ̇ (dashed)."""
    fig, axs = _fig(2, 1, w=5.6, h=4.6)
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
    axs[0, 0].plot(gg, PAPER["k_tt_all"] * gg, "-", **PAPER_STYLE, label="paper 0.223 γ̇")
    axs[0, 0].plot(gg, PAPER["k_rr_all"] * gg, "--", **PAPER_STYLE, label="paper 0.108 γ̇")
    axs[0, 1].axhline(PAPER["k_tt_all"], ls="-", **PAPER_STYLE, label="paper D_θθ/γ̇ = 0.223")
    axs[0, 1].axhline(PAPER["k_rr_all"], ls="--", **PAPER_STYLE, label="paper D_rr/γ̇ = 0.108")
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
    return fig


def fig_Drt(run) -> plt.Figure:
    """Fig. 10: D_rθ(r) from MSD slopes with 95% CIs, beside D_rr/10 for the 'order of magnitude below' scale."""
    fig, axs = _fig(w=6.4, h=4.4)
    ax = axs[0, 0]
    _title(fig, 10, f"off-diagonal diffusivity D_rθ ({run.label})")
    d = run.diff
    r = _mid(d)
    _errbar(ax, r, d["D_rt"], d["D_rt_lo"], d["D_rt_hi"], fmt="o", color=RT_COLOR, ms=6, label="D_rθ (MSD slopes)")
    ax.plot(r, d["D_rr"] / 10, ":", color=RR_COLOR, label="D_rr / 10 (scale)")
    ax.plot(r, -d["D_rr"] / 10, ":", color=RR_COLOR)
    ax.axhline(0, color="k", lw=0.8)
    ax.set_xlabel("r (d)")
    ax.set_ylabel("D_rθ (d²/s)")
    ax.legend(loc="upper right")
    _note(ax, "paper: |D_rθ| ≈ D_rr/10, negative away from the wheel", "lower right")
    return fig


# ----------------------------------------------------------------------------- Figs. 11-12 (random walk)

def fig_simdata(run) -> plt.Figure:
    """Fig. 11: the random walk's MSDs (dashed, walk with this run's measured v(r) and fitted c1, c2) over the
    data's MSDs (thin solid), radial top, tangential bottom, same flow removal as the data."""
    walk = getattr(run, "walk", None)
    if walk is None or walk.get("msd") is None:
        return placeholder(11, "simdata", "random walk not run: " + str((walk or {}).get("error", "no walk")))
    fig, axs = _msd_panels(run, False, 11, walk=walk["msd"])
    _title(fig, 11, f"random walk (dashed) over the data (solid), {run.label}")
    for ax in axs[:, 0]:
        ax.set_ylim(bottom=0)
        ax.set_xlim(left=0)
    _below(fig, f"walk: v(r) = measured profile, L_r = c1 γ̇^½, L_θ = c2 γ̇^½, τ = 1 s; "
                f"c1 = {walk['c1']:.3g}, c2 = {walk['c2']:.3g}\n({walk['how']}); paper: c1 = 0.48, c2 = 0.66")
    return fig


def fig_DvsR_all(run) -> plt.Figure:
    """Fig. 12: D_rr(r), D_θθ(r) from the data (points, 95% CIs) and from the random walk (lines)."""
    walk = getattr(run, "walk", None)
    fig, axs = _fig(w=6.4, h=4.6)
    ax = axs[0, 0]
    _title(fig, 12, f"D vs r: data and random walk ({run.label})")
    d = run.diff
    r = _mid(d)
    for comp, c, mk, name in (("tt", TT_COLOR, "o", "D_θθ"), ("rr", RR_COLOR, "s", "D_rr")):
        _errbar(ax, r, d[f"D_{comp}"], d[f"D_{comp}_lo"], d[f"D_{comp}_hi"], fmt=mk, color=c, ms=6,
                label=f"{name} data")
        if walk is not None and walk.get("diff") is not None:
            w = walk["diff"]
            ax.plot(_mid(w), w[f"D_{comp}"], "-" if comp == "tt" else "--", color=c, lw=1.8, label=f"{name} walk")
    ax.axvspan(0, 2, color="0.9", zorder=0, label="r < 2 d (paper: walk overestimates)")
    _log(ax, "y")
    ax.set_xlabel("r (d)")
    ax.set_ylabel("D (d²/s)")
    ax.legend(loc="upper right")
    if walk is None or walk.get("diff") is None:
        _note(ax, "random walk not available: " + str((walk or {}).get("error", "")))
    return fig


# ----------------------------------------------------------------------------- Figs. 14-16 (angles)

def fig_diffvsangle(run) -> plt.Figure:
    """Fig. 14: D_φφ(φ) (d²/s) per initial-r bin, φ from r̂ toward θ̂, minimum φ_min marked by filled circles."""
    fig, axs = _fig(w=6.4, h=4.6)
    ax = axs[0, 0]
    _title(fig, 14, f"D along an axis at angle φ from r̂ ({run.label})")
    a = run.angles
    pm = run.phi_min
    bins = _bins(a)
    from .angles import d_phiphi

    for b, c in zip(bins, _colors(len(bins))):
        s = _sel_bin(a, *b).sort_values("phi_deg")
        ax.plot(s["phi_deg"], s["D_phiphi"], "-", color=c, label=f"{b[0]:g}–{b[1]:g} d")
        ax.fill_between(s["phi_deg"], s["D_phiphi_lo"], s["D_phiphi_hi"], color=c, alpha=0.12)
        p = _sel_bin(pm, *b)
        dd = _sel_bin(run.diff, *b)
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
    return fig


def _phi_min_series(ax, pm, color, marker, label, exact=False, shift=0.0):
    col = "phi_min_exact" if exact else "phi_min"
    r = _mid(pm) + shift
    _errbar(ax, r, pm[f"{col}_deg"], pm[f"{col}_lo"], pm[f"{col}_hi"], fmt=marker, color=color, ms=6, label=label)


def fig_dffangVSr(run, chain_angle=None) -> plt.Figure:
    """Fig. 15: φ_min(r) (degrees) with 95% CIs; the force-chain mean angle (this run's if measured, and the
    paper's 20-30°) as bands."""
    fig, axs = _fig(w=6.4, h=4.4)
    ax = axs[0, 0]
    _title(fig, 15, f"angle of minimum diffusivity vs r ({run.label})")
    _phi_min_series(ax, run.phi_min, "k", "o", "φ_min (parabola fit, paper's method)")
    r = _mid(run.phi_min)
    ax.plot(r + 0.12, run.phi_min["phi_min_exact_deg"], "x", color="tab:purple", ms=7,
            label="φ_min (tensor minor axis, shifted +0.12 d)")
    ax.axhspan(*PAPER["chain_angle"], color="0.8", alpha=0.6, label="paper: force-chain angle 20–30°")
    if chain_angle is not None and np.isfinite(chain_angle.get("phi", np.nan)):
        lo, hi = chain_angle.get("lo", np.nan), chain_angle.get("hi", np.nan)
        ax.axhline(chain_angle["phi"], color="tab:orange", lw=2, label=f"simulated chain angle {chain_angle['phi']:.3g}°")
        if np.isfinite(lo) and np.isfinite(hi):
            ax.axhspan(lo, hi, color="tab:orange", alpha=0.15)
    ax.axhline(0, color="k", lw=0.8)
    ax.set_ylim(-90, 90)
    ax.set_yticks(np.arange(-90, 91, 30))
    ax.set_xlabel("r (d)")
    ax.set_ylabel("φ_min (degrees from r̂)")
    ax.legend(loc="lower right")
    if chain_angle is None:
        _note(ax, "simulated force-chain angle not available (see report)", "upper left")
    return fig


def fig_dffangVSr_all(runs) -> plt.Figure:
    """Fig. 16: φ_min(r) for every run given, resolvable bins only, and for the random walk (open circles,
    linear fit), as the paper."""
    fig, axs = _fig(w=6.8, h=4.6)
    ax = axs[0, 0]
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
            r, y = _mid(wp), wp["phi_min_deg"].to_numpy(float)
            ax.plot(r, y, "o", mfc="none", color="k", ms=8, label=f"random walk ({w['flow_removal_phi']} removal)")
            ok = np.isfinite(y)
            if ok.sum() >= 2:
                p = np.polyfit(r[ok], y[ok], 1)
                ax.plot(r, np.polyval(p, r), "-", color="k", lw=1, label="walk: linear fit")
    ax.axhspan(*PAPER["chain_angle"], color="0.8", alpha=0.6, label="paper: force-chain angle 20–30°")
    ax.axhline(0, color="k", lw=0.8)
    ax.set_ylim(-90, 90)
    ax.set_yticks(np.arange(-90, 91, 30))
    ax.set_xlabel("r (d)")
    ax.set_ylabel("φ_min (degrees from r̂)")
    ax.legend(loc="lower right", fontsize=7.5)
    _one_run_note(ax, runs)
    return fig


# ----------------------------------------------------------------------------- Figs. 17-18 (Green-Kubo)

def fig_dff_crr(run) -> plt.Figure:
    """Fig. 17: D_rr, D_θθ from Green–Kubo integrals (points, 95% CIs) with the MSD-slope D(r) as lines
    (solid tangential, dashed radial)."""
    fig, axs = _fig(w=6.4, h=4.6)
    ax = axs[0, 0]
    gk = run.gk
    _title(fig, 17, f"Green–Kubo vs MSD diffusivities ({run.label})")
    d = run.diff
    for comp, c, mk, ls, name in (("tt", TT_COLOR, "o", "-", "D_θθ"), ("rr", RR_COLOR, "s", "--", "D_rr")):
        _errbar(ax, _mid(gk), gk[f"D_{comp}"], gk[f"D_{comp}_lo"], gk[f"D_{comp}_hi"], fmt=mk, color=c, ms=6,
                label=f"{name} Green–Kubo")
        ax.plot(_mid(d), d[f"D_{comp}"], ls, color=c, lw=1.5, label=f"{name} MSD slope")
    _log(ax, "y")
    ax.set_xlabel("r (d)")
    ax.set_ylabel("D (d²/s)")
    ax.legend(loc="upper right")
    if "gk_t0" in gk:
        _note(ax, f"plateau window {gk['gk_t0'].iloc[0]:.3g}–{gk['gk_t1'].iloc[0]:.3g} s (paper: 85–185 s)")
    return fig


def fig_dffRT_crr(run) -> plt.Figure:
    """Fig. 18: D_rθ(r) from the symmetrised velocity cross-correlation (points, 95% CIs), from MSD slopes
    (squares) and from the random walk with the measured v(r) (line)."""
    fig, axs = _fig(w=6.4, h=4.6)
    ax = axs[0, 0]
    _title(fig, 18, f"D_rθ from cross-correlation, MSD and walk ({run.label})")
    gk, d = run.gk, run.diff
    _errbar(ax, _mid(gk), gk["D_rt"], gk["D_rt_lo"], gk["D_rt_hi"], fmt="o", color=RT_COLOR, ms=6,
            label="cross-correlation (Green–Kubo)")
    _errbar(ax, _mid(d) + 0.08, d["D_rt"], d["D_rt_lo"], d["D_rt_hi"], fmt="s", color="tab:brown", ms=5,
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
            ax.plot(_mid(wd), np.clip(y, -span, span), "-" if mode == "initial" else ":", color="k", lw=1.5,
                    label=f"random walk, flow removal '{mode}'")
            big = np.abs(y) > span
            if big.any():
                off.append(f"walk '{mode}' off scale (clipped) at r = {', '.join(f'{x:g}' for x in _mid(wd)[big])} d: "
                           f"D_rθ down to {y[big].min():.2g} d²/s" if y[big].min() < 0 else
                           f"walk '{mode}' off scale (clipped) up to {y[big].max():.2g} d²/s")
    ax.set_ylim(-span, span)
    ax.axhline(0, color="k", lw=0.8)
    ax.set_xlabel("r (d)")
    ax.set_ylabel("D_rθ (d²/s)")
    ax.legend(loc="upper right")
    _below(fig, "paper: data negative away from the wheel; walk always positive (its sign convention, §VI); "
                "here θ̂ is along the wheel's motion\n" + "\n".join(off))
    return fig


# ----------------------------------------------------------------------------- optional (other modules)

def optional_figure(module: str, func: str, number: int, label: str, *args, **kw):
    """Call ``postproc.<module>.<func>(*args, **kw)`` if importable; returns (Figure, None) or (placeholder, reason)."""
    import importlib

    try:
        mod = importlib.import_module(f"postproc.{module}")
    except Exception as exc:  # noqa: BLE001 - any import failure is reported, never fatal
        reason = f"postproc.{module} not importable ({type(exc).__name__}: {exc})"
        return placeholder(number, label, reason), reason
    fn = getattr(mod, func, None)
    if fn is None:
        reason = f"postproc.{module} has no {func}() yet"
        return placeholder(number, label, reason), reason
    try:
        fig = fn(*args, **kw)
    except Exception as exc:  # noqa: BLE001
        reason = f"postproc.{module}.{func} failed: {type(exc).__name__}: {exc}"
        return placeholder(number, label, reason), reason
    if not isinstance(fig, plt.Figure):
        reason = f"postproc.{module}.{func} returned {type(fig).__name__}, not a Figure"
        return placeholder(number, label, reason), reason
    return fig, None
