"""The report's numbers beyond the diffusion tensor: the paper's random walk, φ_min and the force chains, flights
and vortices (§§IV-VI; Figs. 11-16, 19, 20), each paper number beside the simulated one with its 95% CI."""
from __future__ import annotations

import numpy as np
import pandas as pd

from .. import paper as P
from ..tables import Z95, diffusive_band, in_flow, rows_of_bins
from .bin_means import mean_with_ci, resampled
from .number_rows import DIFFUSIVE_NOTE
from .number_rows import row as _row


def _walk_rows(runs: list) -> list:
    """The paper's random walk with the measured v(r) (Figs. 11, 12, 16, 18)."""
    R = []
    main = runs[0]
    d = main.diff
    w = main.walk
    if w and w.get("diff") is not None:
        R.append(_row("walk c1", P.text("c1"), w["c1"], units="d s^½", where="Fig. 11; walk/", note=w["how"]))
        R.append(_row("walk c2", P.text("c2"), w["c2"], units="d s^½", where="Fig. 11; walk/", note=w["how"]))
        R.append(_row("walk D_θ/D_r = (c2/c1)²", P.text("walk_D_ratio"), (w["c2"] / w["c1"]) ** 2, where="Fig. 11"))
        wd = w["diff"].copy()
        key = d[["r_lo", "D_rr", "D_tt"]].assign(r_lo=d["r_lo"].round(9))
        wd["r_lo"] = wd["r_lo"].round(9)
        mm = key.merge(wd[["r_lo", "D_rr", "D_tt"]], on="r_lo", suffixes=("", "_walk"))
        for region, sel in (("r < 2 d", mm["r_lo"] < 2 - 1e-9), ("r ≥ 2 d", mm["r_lo"] >= 2 - 1e-9)):
            dev = pd.concat([(mm.loc[sel, "D_rr_walk"] / mm.loc[sel, "D_rr"] - 1).abs(),
                             (mm.loc[sel, "D_tt_walk"] / mm.loc[sel, "D_tt"] - 1).abs()])
            R.append(_row(f"walk vs data D, {region}: median |D_walk/D_data − 1|",
                          P.text("walk_near") if region == "r < 2 d" else P.text("walk_far"),
                          float(dev.median()) if len(dev) else np.nan, where="Fig. 12; walk/diffusivity.csv"))
        for mode, tab in w["diff_rt"].items():
            m_, lo_, hi_ = mean_with_ci(tab, "D_rt", tab["r_lo"] >= 0)
            R.append(_row(f"walk D_rθ (flow removal '{mode}')", P.text("walk_D_rt_sign"), m_, lo_, hi_, "d²/s",
                          "Fig. 18; walk/", "mean over bins; CI from the walk's MC errors; θ̂ along the wheel's "
                          "motion, so the shear coupling makes ⟨Δr Δs⟩ < 0 with 'initial' removal (paper's sign: §VI)"))
        wp = w["phi_min"]
        R.append(_row("walk φ_min (mean over r)", P.text("walk_phi_min"), float(np.nanmean(wp["phi_min_deg"])), units="deg",
                      where="Fig. 16; walk/", note=f"flow removal '{w['flow_removal_phi']}'"))
    else:
        R.append(_row("walk c1, c2", P.text("c1_c2"), note=f"random walk not run: {(w or {}).get('error', '')}",
                      where="Fig. 11"))
    return R


def _angle_rows(runs: list) -> list:
    """φ_min and the force chains (Figs. 13-16)."""
    R = []
    main = runs[0]
    pm = main.phi_min
    if pm is not None and len(pm):
        pm = pm[in_flow(pm, main.meta)]  # the grains in the flow (not those sitting in the notches)
    if pm is not None and len(pm):
        first = pm.iloc[0]
        R.append(_row(f"φ_min next to the wheel ({first['r_lo']:g}<r<{first['r_hi']:g} d)", P.text("phi_min_near"),
                      first["phi_min_deg"], first["phi_min_lo"], first["phi_min_hi"], "deg", "Fig. 15; phi_min.csv",
                      "parabola fit ±30°; CI bootstrap over grains"))
        m_, lo_, hi_ = mean_with_ci(pm.rename(columns={"phi_min_deg": "phi"}).assign(
            phi_lo=pm["phi_min_lo"], phi_hi=pm["phi_min_hi"]), "phi",
            rows_of_bins(pm, main.diff.loc[diffusive_band(main.diff, main.meta, 3.0), "r_lo"]),
            resampled(main.boot, main.diff, "phi_min"))
        R.append(_row("φ_min away from the wheel (mean over the diffusive bins r ≥ 3 d)", P.text("phi_min_far"),
                      m_, lo_, hi_, "deg", "Fig. 15, 16; phi_min.csv", DIFFUSIVE_NOTE))
    ch = main.chains or {}
    if "verdict" in ch:
        v = ch["verdict"]
        s = ch["summary"]
        R.append(_row("force-chain mean angle from r̂ (time mean)", P.text("chain_angle"), s["phi_mean_deg"],
                      s["phi_mean_deg"] - s["phi_std_deg"], s["phi_mean_deg"] + s["phi_std_deg"], "deg",
                      "Fig. 13; contacts.dump", f"strong-network fabric over {s['n_blocks']} snapshots; "
                                                "interval: ±1 std over time (paper: fluctuates strongly)"))
        R.append(_row("force-chain angle pooled over r ≥ 2 d", P.text("chain_angle"), v["chain_deg"], *v["chain_ci"], "deg",
                      "Fig. 13, 15; contacts.dump", "inverse-variance pool of the r bins; CI widened by their spread "
                      "(Birge ratio, Student t; postproc.chain_diffusion)"))
        R.append(_row("φ_min pooled over the diffusive bins r ≥ 2 d vs chain angle", P.text("phi_min_vs_chain"), v["phi_min_deg"],
                      *v["phi_min_ci"], "deg", "Fig. 15", f"verdict: {v['verdict']}; φ_min > 0: {v['phi_min_positive']}, "
                                                         f"at chain angle: {v['phi_min_at_chain']}, D_rθ < 0: {v['drt_negative']}"))
    else:
        R.append(_row("force-chain mean angle from r̂", P.text("chain_angle"), where="Fig. 13",
                      note="not measured: " + ch.get("error", "force-network analysis not run")))
    return R


def _event_rows(runs: list) -> list:
    """Lévy-like flights and vortices (Figs. 19, 20; postproc.events)."""
    R = []
    main = runs[0]
    ev = main.events or {}
    lv = ev.get("levy")
    if lv is not None and len(lv):
        for comp in ("theta", "r"):
            row = lv[lv["component"] == comp]
            if len(row):
                x = row.iloc[0]
                a, se = float(x["alpha"]), float(x["alpha_se"])
                R.append(_row(f"displacement tail exponent α ({'tangential' if comp == 'theta' else 'radial'}, 5 s windows)",
                              P.text("levy_alpha"), a, a - Z95 * se, a + Z95 * se, "",
                              "Fig. 19; postproc.events", f"2.5 < r < 6.5 d; power law: {bool(x['power_law'])}, "
                              f"Lévy (α < 3): {bool(x['levy'])}; KS p = {float(x['ks_p']):.2g}; n_tail = {int(x['n_tail'])}"))
    else:
        R.append(_row("Lévy-like flights", P.text("levy"), where="Fig. 19",
                      note="not measured: " + ev.get("levy_error", ev.get("error", "events analysis not run"))))
    vt = ev.get("vortex_tracks")
    if vt is not None:
        nw = max(int(ev.get("n_windows", 0)), 1)
        R.append(_row("vortices per 25 s window", P.text("vortex_rate"), len(ev["vortex_detections"]) / nw, units="1/window",
                      where="Fig. 20; postproc.events",
                      note=f"{len(vt)} linked vortices in {nw} windows of {ev['vortex_window_s']:g} s (step 5 s)"))
        if len(vt):
            R.append(_row("vortex size (grains, max over its life)", P.text("vortex_size"), float(vt["n_grains_max"].median()),
                          float(vt["n_grains_max"].min()), float(vt["n_grains_max"].max()), "grains", "Fig. 20",
                          "median; interval: min–max over vortices"))
            R.append(_row("vortex lifetime", P.text("vortex_lifetime"), float(vt["lifetime_s"].median()), float(vt["lifetime_s"].min()),
                          float(vt["lifetime_s"].max()), "s", "Fig. 20", "median; interval: min–max over vortices"))
    else:
        R.append(_row("vortices", P.text("vortices"), where="Fig. 20",
                      note="not measured: " + ev.get("vortex_error", ev.get("error", "events analysis not run"))))
    return R
