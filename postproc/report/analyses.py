"""The report's own analyses of the main run: the paper's random walk, the force network, the events."""
from __future__ import annotations

import math
import os

import numpy as np
import pandas as pd

from .. import angles as pang
from .. import chain_diffusion
from .. import contacts as C
from .. import events as E
from .. import forces as F
from .. import paper as P
from .. import vortices as V
from ..models import fit_step_constants, paper_walk_fields, random_walk
from ..models.calibrate import model_diffusivity
from .runs import RunData


def run_walk(run: RunData, n_walkers: int = 40_000, tau: float = 1.0, seed: int = 0, t_max_cap: float = 600.0) -> dict:
    """The paper's random walk with the run's measured v(r) (profile.csv) and c1, c2 fitted to its D(r).

    c1, c2 come from fit_step_constants on the bins r_lo >= 2 d (the paper's walk disagrees with data for r < 2 d);
    when the fit fails, from the local estimate c = sqrt(2 tau median(D/shear rate)). Walkers start uniformly in
    [0, r_top) d in the data's bins; lags go up to the data's longest (at most t_max_cap).

    Parameters
    ----------
    run : RunData
        The main run (its profile, diffusivity and MSD tables).
    n_walkers : int
        Number of walkers.
    tau : float
        The walk's step time, in s.
    seed : int
        Seed of the walk.
    t_max_cap : float
        Longest lag, in s.

    Returns
    -------
    dict
        msd (the walk's msd table), diff (its diffusivity table with the data's flow removal, D in d^2/s), diff_rt
        ({flow removal: table}), phi_min (its phi_min table, deg), c1, c2 (d s^1/2), how (text), tau (s),
        n_walkers, flow_removal_phi, table (diff_rt's tables stacked).
    """
    prof_csv = str(run.path / "analysis" / "profile.csv") if (run.path / "analysis" / "profile.csv").exists() else None
    if prof_csv is None:
        prof_csv = os.path.join(os.environ.get("TMPDIR", "/tmp"), f"couette_report_profile_{os.getpid()}.csv")
        run.profile.to_csv(prof_csv, index=False)
    d = run.diff
    bw = run.bin_width
    ok = np.isfinite(d["D_rr"]) & np.isfinite(d["D_tt"])
    r_top = float(d.loc[ok, "r_hi"].max()) if ok.any() else 10.0
    r_top = min(r_top, 10.0)
    r_top = max(bw, bw * math.floor(r_top / bw + 1e-9))
    fw = run.fit_window
    try:
        fit = fit_step_constants(d, profile="table", profile_csv=prof_csv, tau=tau, fit_window=fw)
        c1, c2 = float(fit["c1"]), float(fit["c2"])
        how = "c1, c2 fitted to this run's D(r) at r ≥ 2 d (moment solver)"
        if not (np.isfinite(c1) and np.isfinite(c2) and c1 > 0 and c2 > 0):
            raise ValueError("non-positive fit")
    except Exception as exc:  # noqa: BLE001
        g = d["shear_rate"].to_numpy(float)
        sel = ok & (g > 0) & (d["r_lo"] >= 2 - 1e-9)
        sel = sel if sel.any() else ok & (g > 0)
        c1 = float(np.sqrt(2 * tau * np.median(d.loc[sel, "D_rr"] / g[sel]))) if sel.any() else P.C1
        c2 = float(np.sqrt(2 * tau * np.median(d.loc[sel, "D_tt"] / g[sel]))) if sel.any() else P.C2
        how = f"c = sqrt(2τ median(D/γ̇)) (fit failed: {exc})"
    fields = paper_walk_fields("table", c1=c1, c2=c2, tau=tau, profile_csv=prof_csv)
    t_data = float(run.msd["t"].max()) if run.msd is not None else 100.0
    n_steps = max(int(min(t_data, t_max_cap) // tau), int(math.ceil(fw[1] / tau)))
    msd = random_walk(fields, n_walkers=n_walkers, n_steps=n_steps, tau=tau, r0_range=(0.0, r_top), bin_width=bw,
                      seed=seed)
    diff = model_diffusivity(msd, fields, fw, run.flow_removal)
    diff_rt = {m: model_diffusivity(msd, fields, fw, m) for m in dict.fromkeys(("initial", run.flow_removal))}
    table = pd.concat([t.assign(flow_removal=m) for m, t in diff_rt.items()], ignore_index=True)
    pm = pang.phi_min_table(diff)
    return dict(msd=msd, diff=diff, diff_rt=diff_rt, phi_min=pm, c1=c1, c2=c2, how=how, tau=tau,
                n_walkers=n_walkers, flow_removal_phi=run.flow_removal, table=table)


def chain_analysis(run: RunData) -> dict:
    """Strong-network orientation from the contact dump and its verdict against phi_min and D_rt.

    Uses postproc.forces (orientation_vs_r, orientation_vs_time, chain_diffusion_verdict).

    Parameters
    ----------
    run : RunData
        The main run (its directory's contacts.dump, phi_min, diffusivity and walk).

    Returns
    -------
    dict
        chains_r, chains_t (orientation tables, angles in degrees from r-hat toward theta-hat), summary, verdict,
        contacts (RunContacts); or {"error": reason} when there is no dump or the analysis fails.
    """
    if not (run.path / "contacts.dump").exists():
        return dict(error=f"no contacts.dump in {run.path}")
    try:
        rc = C.load_run_contacts(str(run.path))
        chains_r = F.orientation_vs_r(rc.table, run.bin_width)
        chains_t = F.orientation_vs_time(rc.table)
        summ = F.summary(chains_t)
        walk_tab = run.walk.get("table") if run.walk else None
        verdict = chain_diffusion.chain_diffusion_verdict(run.phi_min, chains_r, run.diff, walk_tab, r_min=2.0,
                                                          r_max=chain_diffusion.annulus_gap(run.meta))
        return dict(chains_r=chains_r, chains_t=chains_t, summary=summ, verdict=verdict, contacts=rc)
    except Exception as exc:  # noqa: BLE001
        return dict(error=f"postproc.forces failed: {type(exc).__name__}: {exc}")


def events_analysis(run: RunData) -> dict:
    """Vortex census (25 s windows) and Lévy tail fits (5 s windows, 2.5 < r < 6.5 d) from postproc.vortices / events.

    A part that fails leaves its reason under "vortex_error" or "levy_error".

    Parameters
    ----------
    run : RunData
        The main run (its trajectory and velocity profile).

    Returns
    -------
    dict
        vortex_window_s (s), vortex_detections, vortex_tracks (vortices.vortex_census tables), n_windows, levy (the
        events.levy_tail_table), or the error entries.
    """
    out = {}
    try:
        tr = run.tracks()
        T = (tr.n_frames - 1) * tr.frame_dt
        w = 25.0 if T > 25.0 else max(tr.frame_dt, T / 2)
        det, vt = V.vortex_census(tr, w, profile=run.flow)
        out.update(vortex_window_s=w, vortex_detections=det, vortex_tracks=vt,
                   n_windows=len(range(0, tr.n_frames - int(round(w / tr.frame_dt)), max(1, int(round(5.0 / tr.frame_dt))))))
    except Exception as exc:  # noqa: BLE001
        out["vortex_error"] = f"{type(exc).__name__}: {exc}"
    try:
        out["levy"] = E.levy_tail_table(run.tracks(), windows_s=(5.0,), profile=run.flow, n_boot=50)
    except Exception as exc:  # noqa: BLE001
        out["levy_error"] = f"{type(exc).__name__}: {exc}"
    return out
