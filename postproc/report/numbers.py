"""The report's numbers table: each paper number (postproc.paper) beside the simulated one with its 95% CI."""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from .. import paper as P
from ..profile import fit_profile
from ..shear_scaling import fit_shear_scaling
from ..tables import Z95, band_rows, diffusive_band, in_flow, resolvable, rows_of_bins
from .bin_means import mean_with_ci, pooled, resampled, slope_ratio_ci
from .number_rows import DIFFUSIVE_BAND, DIFFUSIVE_NOTE, NUMBERS_COLUMNS
from .number_rows import row as _row
from .numbers_beyond_d import _angle_rows, _event_rows, _walk_rows

__all__ = ["NUMBERS_COLUMNS", "numbers_table"]


def _profile_fit_ci(profile, V0, n_boot=200, seed=0):
    """Percentile 95% CIs of the fit_profile parameters from a parametric bootstrap of v_theta (its standard
    errors), refitting with postproc.profile.fit_profile each time."""
    rng = np.random.default_rng(seed)
    v = profile["v_theta"].to_numpy(float)
    e = np.nan_to_num(profile["v_theta_err"].to_numpy(float))
    keys = ("exp_a", "exp_b", "gauss_a", "gauss_b", "gauss_c", "tail_a", "tail_b")
    samp = {k: [] for k in keys}
    p = profile.copy()
    for _ in range(n_boot):
        p["v_theta"] = v + e * rng.standard_normal(v.size)
        f = fit_profile(p, v0=V0)
        for k in keys:
            samp[k].append(f[k])
    out = {}
    for k in keys:
        a = np.asarray(samp[k], float)
        a = a[np.isfinite(a)]
        out[k] = (float(np.quantile(a, 0.025)), float(np.quantile(a, 0.975))) if a.size >= 10 else (np.nan, np.nan)
    return out


BAND_R_MAX = 7.5  # d: the paper's exponential fit to v_theta(r) (Fig. 2) covers r < 7.5 d


DIFFUSIVE_NOTE_GK = DIFFUSIVE_BAND + ("; CI from the Green-Kubo bootstrap's joint resamples of the bins (from the "
                                     "per-bin CIs as independent when the analysis has no diffusivity_gk_boot.csv)")


def _k(fits, comp, method="msd"):
    r = fits[(fits["method"] == method) & (fits["component"] == comp)]
    if not len(r):
        return np.nan, np.nan
    return float(r["k"].iloc[0]), float(r["k_err"].iloc[0])


def _ratio_ci(a, sa, b, sb):
    if not (np.isfinite(a) and np.isfinite(b)) or b == 0:
        return np.nan, np.nan, np.nan
    q = a / b
    s = abs(q) * math.sqrt((sa / a) ** 2 + (sb / b) ** 2) if np.isfinite(sa) and np.isfinite(sb) and a else np.nan
    return q, q - Z95 * s, q + Z95 * s



def _setup_rows(runs: list) -> list:
    """The experiment (§II, §III.A): grains, cell, wheel speed, frames."""
    R = []
    main = runs[0]
    der = main.scene.get("derived", {})
    R.append(_row("grains (flowing disks)", P.text("n_grains"), main.n_grains, where="scene.json", units="disks",
                  note="bidisperse 3 small : 1 large as the paper"))
    if der:
        R.append(_row("small : large ratio", P.text("small_large"), der.get("n_small", np.nan) / max(der.get("n_large", 1), 1),
                      where="scene.json", units="n_S/n_L"))
        R.append(_row("d_L / d_S", P.text("d_ratio"), der.get("d_large", np.nan) / der.get("d_small", np.nan),
                      where="scene.json"))
    R.append(_row("wheel radius R_i", P.text("R_i"), main.wheel_radius or np.nan, units="d", where="run.yaml",
                  note="smaller cell than the paper's (cost)"))
    R.append(_row("outer ring R_o", P.text("R_o"), main.ring_radius or np.nan, units="d", where="run.yaml"))
    R.append(_row("wheel speed V_0 at f = 1 mHz", P.text("V0"), main.V0, units="d/s", where="run.yaml",
                  note=f"paper clock mapped onto the simulated wheel; f = {main.f_mhz:g} mHz"))
    R.append(_row("wheel frequencies of the runs", P.text("wheel_frequencies"),
                  ", ".join(f"{r_.f_mhz:g}" for r_ in runs), units="mHz", where="scene.json",
                  note=f"{len(runs)} run(s); frame rates {', '.join(f'{1 / r_.frame_dt:.3g}' for r_ in runs)} Hz"))
    rev = main.timing.get("shear", {}).get("revolutions", np.nan)
    R.append(_row("transient before measuring", P.text("transient"), rev, units="wheel revolutions",
                  where="timing.shear.json", note="shear stage until the chunk-mean torque is steady"))
    R.append(_row("frame rate", P.text("frame_rate"), 1 / main.frame_dt, units="Hz (paper clock)",
                  where="analysis.json"))
    R.append(_row("frames per run", P.text("frames"), main.n_frames, units="frames", where="analysis.json"))
    if main.wheel_radius:
        revs = (main.n_frames - 1) * main.frame_dt * main.V0 / (2 * math.pi * float(main.wheel_radius))
        R.append(_row("production length", P.text("production"), revs, units="wheel revolutions",
                      where="analysis.json, run.yaml"))
    return R


def _profile_rows(runs: list) -> list:
    """The velocity profile (Figs. 2, 3; Eq. 9's window as the paper applies it: upper cutoff only when V0 > d/Δt)."""
    R = []
    main = runs[0]

    prof = main.profile.copy()
    prof["resolvable"] = resolvable(prof, main.V0, main.frame_dt)
    fit = fit_profile(prof, v0=main.V0)
    ci = _profile_fit_ci(prof, main.V0)
    for k, paper, name in (("exp_a", P.text("exp_a"), "exponential fit amplitude (v/V0, r < 7.5 d)"),
                           ("exp_b", P.text("exp_b"), "exponential fit decay rate"),
                           ("gauss_a", P.text("gauss_a"), "gaussian fit amplitude"),
                           ("gauss_b", P.text("gauss_b"), "gaussian fit linear coefficient"),
                           ("gauss_c", P.text("gauss_c"), "gaussian fit quadratic coefficient")):
        R.append(_row(name, paper, fit[k], *ci[k], units={"exp_b": "1/d", "gauss_b": "1/d", "gauss_c": "1/d²"}.get(k, ""),
                      where="Fig. 2; profile.csv", note=f"{fit['n_fit']} resolvable bins with 0 ≤ r < 7.5 d (grains in the "
                      "notches, r < 0, move with the wheel and are left out); CI: parametric bootstrap of v_θ"))
    pooled = []
    for run in runs:
        p = run.profile.copy()
        keep = resolvable(p, run.V0, run.frame_dt)
        p["v_theta"] = p["v_theta"] / run.V0
        pooled.append(p[keep])
    pooled = pd.concat(pooled, ignore_index=True)
    tail = fit_profile(pooled, tail_r_min=3.0)
    rt = pooled[(pooled["r_mid"] >= 3) & (pooled["v_theta"] > 0)]
    tail_lo = tail_hi = np.nan
    if len(rt) >= 3:
        A = np.column_stack([rt["r_mid"], np.ones(len(rt))])
        y = np.log(rt["v_theta"].to_numpy(float))
        coef, res, *_ = np.linalg.lstsq(A, y, rcond=None)
        s2 = float(((y - A @ coef) ** 2).sum() / max(len(y) - 2, 1))
        se = math.sqrt(s2 * np.linalg.inv(A.T @ A)[0, 0])
        tail_lo, tail_hi = tail["tail_b"] - Z95 * se, tail["tail_b"] + Z95 * se
    tail_note = f"{len(runs)} run(s), {len(rt)} resolvable bins with r ≥ 3 d and v > 0; CI ±1.96 SE"
    if not np.isfinite(tail["tail_b"]):
        tail_note += "; not measurable: too few such bins (a longer run or slower frames resolve the tail, Fig. 3)"
    R.append(_row("v_θ tail decay rate (several frame rates)", P.text("tail_b"), tail["tail_b"], tail_lo, tail_hi, "1/d",
                  "Fig. 3; profile.csv of every run", tail_note))
    R.append(_row("resolvable velocity, lower limit (1/N)(1/20)(d/Δt)", P.text("v_min_resolvable"),
                  float(prof["v_min_resolvable"].iloc[0]), units="d/s", where="Eq. 9; profile.csv"))
    R.append(_row("resolvable velocity, upper limit 0.1 d/Δt", P.text("v_max_resolvable"),
                  float(prof["v_max_resolvable"].iloc[0]), units="d/s", where="Eq. 9; profile.csv"))
    v = (prof["v_theta"] / main.V0).to_numpy(float)
    r = prof["r_mid"].to_numpy(float)
    band = np.nan
    ok = np.isfinite(v) & (v > 0)
    below = np.nonzero(ok & (v < 0.1))[0]
    if below.size and below[0] > 0 and ok[below[0] - 1]:
        j = below[0]
        band = float(np.interp(np.log(0.1), [np.log(v[j]), np.log(v[j - 1])], [r[j], r[j - 1]]))
    R.append(_row("shear band thickness (r where v_θ = 0.1 V0)", P.text("band_thickness"), band, units="d",
                  where="Fig. 2; profile.csv", note="definition ours: paper says 'nominal ~5 d'"))
    return R


def _msd_rows(runs: list) -> list:
    """MSD and VACF (Figs. 4-7)."""
    R = []
    main = runs[0]
    R.append(_row("MSD fit window", P.text("fit_window"), f"{main.fit_window[0]:g}–{main.fit_window[1]:g} s", units="s",
                  where="analysis.json"))
    vac = main.vacf
    if vac is not None and len(vac):
        m, (lo, hi) = band_rows(vac)
        for col, name in (("c_rr", "radial"), ("c_tt", "tangential")):
            c = m[col].to_numpy(float)
            t = m["t"].to_numpy(float)
            z = np.nonzero(c <= 0)[0]
            R.append(_row(f"velocity decorrelation time ({name}, {lo:g}<r<{hi:g} d)", P.text("decorrelation_s"), t[z[0]] if z.size else np.nan,
                          units="s", where="Fig. 5; vacf.csv", note="first lag with C(t) ≤ 0"
                          + ("" if z.size else "; never within the run")))
    d = main.diff
    rm = 0.5 * (d["r_lo"] + d["r_hi"])
    for comp, name in (("tt", "D_θθ"), ("rr", "D_rr")):
        col = d[f"D_{comp}"]
        R.append(_row(f"r of maximum {name}", P.text("r_max_D"), float(rm[col.idxmax()]) if col.notna().any() else np.nan,
                      units="d", where="Fig. 6, 12; diffusivity.csv", note="bin centre"))
    return R


def _shear_rows(runs: list) -> list:
    """D against the local shear rate (Figs. 8, 9; §III.B)."""
    R = []
    main = runs[0]
    fits = main.shear_fits
    for comp, paper, name in (("tt", P.text("k_tt_1mHz"), "D_θθ/γ̇ (one run, f = 1 mHz)"), ("rr", P.text("k_rr_1mHz"), "D_rr/γ̇ (one run, f = 1 mHz)")):
        k, ke = _k(fits, comp)
        R.append(_row(name, paper, k, k - Z95 * ke, k + Z95 * ke, "d²", "Fig. 8; shear_fits.csv",
                      "least squares through 0, r ≥ 2 d; CI ±1.96 SE"))
    d = main.diff  # Fig. 9B's constant: D/γ̇ per bin, averaged over the bins of the profile's exponential part
    band = (d["r_lo"] >= 2 - 1e-9) & (0.5 * (d["r_lo"] + d["r_hi"]) < BAND_R_MAX) & (d["shear_rate"] > 0)
    for comp, paper, name in (("tt", P.text("k_tt_1mHz"), "D_θθ/γ̇, mean over bins 2 ≤ r < 7.5 d"),
                              ("rr", P.text("k_rr_1mHz"), "D_rr/γ̇, mean over bins 2 ≤ r < 7.5 d")):
        per = pd.DataFrame({k: d[f"D_{comp}{s}"] / d["shear_rate"] for k, s in (("x", ""), ("x_lo", "_lo"), ("x_hi", "_hi"))})
        per["r_lo"] = d["r_lo"]
        R.append(_row(name, paper, *mean_with_ci(per, "x", band, resampled(main.boot, d, f"D_{comp}/shear")), "d²",
                      "Figs. 8, 9B; diffusivity.csv",
                      f"{int(band.sum())} bins, each D/γ̇ weighted alike (the through-0 slope weights the large γ̇ "
                      "near the wheel); CI from the bootstrap's joint resamples of the bins (per-bin CIs as independent "
                      "without diffusivity_boot.csv), γ̇ taken as exact"))
    allrows, stacked = pooled(runs)  # every run's bins, with their joint resamples stacked (runs independent)
    pf = fit_shear_scaling(allrows, samples=stacked)
    pf.insert(0, "method", "msd")
    kt, kte = _k(pf, "tt")
    kr, kre = _k(pf, "rr")
    src = pf.set_index("component")["k_err_from"].map({"resamples": "; SE from the runs' joint resamples",
                                                        "residuals": "; SE of the residuals"}).fillna("")
    for c, k, ke in (("tt", kt, kte), ("rr", kr, kre)):
        R.append(_row(f"D_{'θθ' if c == 'tt' else 'rr'}/γ̇ (all runs)", P.text(f"k_{c}_all"), k, k - Z95 * ke, k + Z95 * ke,
                      "d²", "Fig. 9; diffusivity.csv", f"{len(runs)} run(s) pooled, r ≥ 2 d{src.get(c, '')}"))
    joint = slope_ratio_ci(allrows, stacked) if np.isfinite(kr) and kr != 0 else None
    ratio = (kt / kr, *joint) if joint else _ratio_ci(kt, kte, kr, kre)
    R.append(_row("D_θθ/D_rr", P.text("D_ratio"), *ratio, "", "Fig. 9", "ratio of the pooled slopes"
                  + ("; CI from the bootstrap's joint resamples" if joint else "")))
    med = pf.set_index("component")["ratio_median"]
    R.append(_row("magnitude D/(d² γ̇), radial … tangential", P.text("magnitude"), f"{med['rr']:.3g}–{med['tt']:.3g}", units="d²",
                  where="§III.B; diffusivity.csv", note="medians of D/γ̇ over r ≥ 2 d, all runs"))
    return R


def _drt_rows(runs: list) -> list:
    """The off-diagonal D_rθ (Figs. 10, 18)."""
    R = []
    main = runs[0]
    d = main.diff
    far = in_flow(d, main.meta, 2.0)
    ratio = (d.loc[far, "D_rt"].abs() / d.loc[far, "D_rr"]).median() if far.any() else np.nan
    R.append(_row("|D_rθ| / D_rr", P.text("D_rt_over_D_rr"), float(ratio), units="", where="Fig. 10; diffusivity.csv",
                  note="median over r ≥ 2 d"))
    band = d.loc[diffusive_band(d, main.meta, 3.0), "r_lo"]  # r >= 3 d out to the first caged bin
    m_, lo_, hi_ = mean_with_ci(d, "D_rt", rows_of_bins(d, band), resampled(main.boot, d, "D_rt"))
    R.append(_row("D_rθ away from the wheel (diffusive bins r ≥ 3 d, MSD)", P.text("D_rt_sign"), m_, lo_, hi_, "d²/s",
                  "Fig. 10; diffusivity.csv", DIFFUSIVE_NOTE))
    gk = main.gk
    if gk is not None:
        m_, lo_, hi_ = mean_with_ci(gk, "D_rt", rows_of_bins(gk, band), resampled(main.gk_boot, gk, "D_rt"))
        R.append(_row("D_rθ away from the wheel (diffusive bins r ≥ 3 d, cross-correlation)", P.text("D_rt_sign"), m_,
                      lo_, hi_, "d²/s", "Fig. 18; diffusivity_gk.csv",
                      DIFFUSIVE_NOTE_GK))
    return R


def _green_kubo_rows(runs: list) -> list:
    """Green–Kubo against the MSD slopes (Figs. 5, 17)."""
    R = []
    main = runs[0]
    d, gk = main.diff, main.gk
    if gk is not None:
        R.append(_row("Green–Kubo plateau window", P.text("gk_window"),
                      f"{gk['gk_t0'].iloc[0]:.3g}–{gk['gk_t1'].iloc[0]:.3g} s", units="s", where="diffusivity_gk.csv",
                      note="the paper's window when the run reaches it, else detected"))
        mm = d.merge(gk, on=["r_lo", "r_hi"], suffixes=("", "_gk"))
        for comp, name in (("tt", "D_θθ"), ("rr", "D_rr")):
            q = mm[f"D_{comp}_gk"] / mm[f"D_{comp}"]
            sel = mm["r_lo"] >= 2 - 1e-9
            R.append(_row(f"Green–Kubo / MSD {name}, r ≥ 2 d (median)", P.text("gk_agree"), float(q[sel].median()),
                          where="Fig. 17", note="ratio per bin"))
            R.append(_row(f"Green–Kubo / MSD {name}, next to the wheel", P.text("gk_near_tt") if comp == "tt" else P.text("gk_near_rr"),
                          float(q.iloc[0]) if len(q) else np.nan, where="Fig. 17",
                          note=f"bin {mm['r_lo'].iloc[0]:g}–{mm['r_hi'].iloc[0]:g} d" if len(mm) else ""))
    return R


SECTIONS = (_setup_rows, _profile_rows, _msd_rows, _shear_rows, _drt_rows, _walk_rows, _angle_rows, _green_kubo_rows, _event_rows)


def numbers_table(runs: list, figures: list | None = None) -> pd.DataFrame:
    """The paper's numbers (postproc.paper) beside the simulated ones, one function per paper section, in order.

    simulated_value is a number where one exists (NaN when it cannot be measured here, with the reason in note);
    ci_lo/ci_hi are 95% intervals (bootstrap over grains, or ±1.96 standard errors as noted).

    Parameters
    ----------
    runs : list of RunData
        The runs; the first is the main run, all of them feed the multi-run rows.
    figures : list of dict, optional
        The figure records of build_figures (unused by the rows; accepted for the report's call).

    Returns
    -------
    pandas.DataFrame
        NUMBERS_COLUMNS: quantity, paper_value, simulated_value, ci_lo, ci_hi (in the row's units), units, where,
        note.
    """
    return pd.DataFrame([row for section in SECTIONS for row in section(runs)], columns=NUMBERS_COLUMNS)
