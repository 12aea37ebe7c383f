"""`couette report RUN_DIR [RUN_DIR ...] --out DIR`: the paper's figures and numbers beside the simulated ones.

Writes into DIR:
  report.md      one section per figure of Utter & Behringer (2004), Figs. 1-20 in the paper's order,
                 each with its PNG, what was simulated and what is overlaid from the paper; a table of
                 the paper's numbers (shared/paper/numbers.md) beside the simulated ones with 95% CIs;
                 which figures are missing and why (an optional module absent or failing is reported,
                 never fatal)
  figures/*.png  fig02_VvsR.png, ... (postproc.plots)
  numbers.csv    quantity, paper_value, simulated_value, ci_lo, ci_hi, units, where, note
  walk/<run>/    the random walk run with each main run's measured v(r) (msd.csv, diffusivity.csv, walk.json)
  cross_engine_<run>.csv, figures/cross_engine_<run>.png
                 with --cross-engine LAMMPS_RUN_DIR LIGGGHTS_RUN_DIR (repeatable): the section "Second engine:
                 LAMMPS vs LIGGGHTS", v_theta(r), D_rr(r), D_tt(r) of both engines bin by bin with z per bin and
                 each engine's loop throughput (postproc.cross_engine)

Every run directory holds run.yaml, scene.json, traj.dcd, system.data, contacts.dump, timing.*.json and
analysis/ (the tables of `couette analyze`). The first RUN_DIR is the main run (single-run figures);
the multi-run figures (Fig. 3 frame rates, Fig. 9 wheel rates, Fig. 16 phi_min) use every run given.
Units: r in d from the wheel surface, t in paper s, D in d^2/s, shear rate in 1/s, angles in degrees
from r-hat toward theta-hat.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import re
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

TABLES = ("profile", "profile_fit", "msd", "diffusivity", "diffusivity_gk", "vacf", "angles", "phi_min",
          "shear_fits")
NUMBERS_COLUMNS = ["quantity", "paper_value", "simulated_value", "ci_lo", "ci_hi", "units", "where", "note"]
Z95 = 1.959964


# ----------------------------------------------------------------------------- runs


@dataclass
class RunData:
    """One run directory and its analysis tables (None where a table is absent)."""

    path: Path
    name: str
    meta: dict
    scene: dict
    analysis: dict
    tables: dict
    timing: dict = field(default_factory=dict)
    walk: dict | None = None
    chains: dict | None = None
    events: dict | None = None
    tag: str = ""
    _tracks: object = None

    # tables by the names plots.py uses
    profile = property(lambda s: s.tables.get("profile"))
    profile_fit = property(lambda s: s.tables.get("profile_fit"))
    msd = property(lambda s: s.tables.get("msd"))
    diff = property(lambda s: s.tables.get("diffusivity"))
    gk = property(lambda s: s.tables.get("diffusivity_gk"))
    vacf = property(lambda s: s.tables.get("vacf"))
    angles = property(lambda s: s.tables.get("angles"))
    phi_min = property(lambda s: s.tables.get("phi_min"))
    shear_fits = property(lambda s: s.tables.get("shear_fits"))

    @property
    def V0(self) -> float:
        """The paper-clock wheel surface speed, d/s."""
        v = self.meta.get("wheel_speed_d_per_s") or self.scene.get("derived", {}).get("paper_v0_d_per_s")
        return float(v) if v else 0.28

    @property
    def f_mhz(self) -> float:
        return float(self.scene.get("config", {}).get("drive", {}).get("paper_frequency_mhz", float("nan")))

    @property
    def frame_dt(self) -> float:
        return float(self.analysis.get("frame_dt") or self.meta.get("frame_dt"))

    @property
    def n_frames(self) -> int:
        return int(self.analysis.get("n_frames") or self.scene.get("derived", {}).get("production_frames", 0) + 1)

    @property
    def n_grains(self) -> int:
        return int(self.analysis.get("n_grains") or self.meta.get("n_flow", 0))

    @property
    def flow_removal(self) -> str:
        return str(self.analysis.get("flow_removal", "current"))

    @property
    def fit_window(self) -> tuple:
        return tuple(self.analysis.get("fit_window", (5.0, 30.0)))

    @property
    def bin_width(self) -> float:
        return float(self.analysis.get("bin_width", 1.0))

    @property
    def sense(self) -> int:
        return int(self.meta.get("sense", 1))

    @property
    def ring_radius(self):
        return self.meta.get("ring_radius")

    @property
    def wheel_radius(self):
        return self.meta.get("wheel_radius")

    @property
    def label(self) -> str:
        return f"{self.name}, f = {self.f_mhz:g} mHz, 1/Δt = {1 / self.frame_dt:.3g} Hz"

    def tracks(self):
        """The run's trajectory as postproc Tracks (flowing grains, lengths in d), read once."""
        if self._tracks is None:
            from . import io as pio

            m = self.meta
            self._tracks = pio.read_tracks(
                _abs(self.path, m.get("trajectory", "traj.dcd")), _abs(self.path, m.get("topology", "system.data")),
                center=m["center"], wheel_radius=m["wheel_radius"], frame_dt=m["frame_dt"],
                diameter=m.get("diameter", 1.0), sense=int(m.get("sense", 1)), types=m.get("flow_types"))
        return self._tracks


def _abs(base: Path, p: str) -> str:
    return p if os.path.isabs(p) else str(base / p)


def _run_name(path: Path) -> str:
    parts = path.resolve().parts
    if "results" in parts:
        i = len(parts) - 1 - parts[::-1].index("results")
        rest = parts[i + 1:]
        if rest:
            return "/".join(rest)
    return path.resolve().name


def load_run(path, analysis_dir=None) -> RunData:
    """Read a run directory (run.yaml, scene.json, timing.*.json, analysis/*.csv); missing pieces are None/{}."""
    import yaml

    path = Path(path)
    if not path.is_dir():
        raise FileNotFoundError(f"run: no such directory {path}")
    if not (path / "run.yaml").exists():
        raise FileNotFoundError(f"run: {path} has no run.yaml (give a run directory made by `couette render`)")
    meta = yaml.safe_load((path / "run.yaml").read_text()) or {}
    scene = json.loads((path / "scene.json").read_text()) if (path / "scene.json").exists() else {}
    adir = Path(analysis_dir) if analysis_dir else path / "analysis"
    if not (adir / "diffusivity.csv").exists():
        raise FileNotFoundError(f"run: {adir} has no diffusivity.csv (run `couette analyze --config "
                                f"{path / 'run.yaml'} --out {adir}` first)")
    analysis = json.loads((adir / "analysis.json").read_text()) if (adir / "analysis.json").exists() else {}
    tables = {}
    for t in TABLES:
        f = adir / f"{t}.csv"
        tables[t] = pd.read_csv(f) if f.exists() else None
    timing = {}
    for f in sorted(path.glob("timing.*.json")):
        try:
            timing[f.stem.split(".", 1)[1]] = json.loads(f.read_text())
        except (ValueError, OSError):
            pass
    run = RunData(path=path, name=_run_name(path), meta=meta, scene=scene, analysis=analysis, tables=tables,
                  timing=timing)
    _fill_missing_tables(run)
    return run


def _fill_missing_tables(run: RunData):
    """Tables an older `couette analyze` did not write (vacf, profile_fit, shear_fits): computed here with the
    analysis modules' own functions (VACF from the trajectory)."""
    from . import diffusion as pdiff
    from . import profile as pprof

    if run.tables.get("profile_fit") is None and run.profile is not None:
        run.tables["profile_fit"] = pd.DataFrame([pprof.fit_profile(run.profile)])
    if run.tables.get("shear_fits") is None:
        fits = pdiff.fit_shear_scaling(run.diff)
        fits.insert(0, "method", "msd")
        parts = [fits]
        if run.gk is not None:
            g = pdiff.fit_shear_scaling(run.gk)
            g.insert(0, "method", "green_kubo")
            parts.append(g)
        run.tables["shear_fits"] = pd.concat(parts, ignore_index=True)
    if run.tables.get("vacf") is None:
        try:
            from . import greenkubo as pgk

            tr = run.tracks()
            edges = np.r_[run.profile["r_lo"].to_numpy(), run.profile["r_hi"].to_numpy()[-1]]
            keep = int(np.ceil(185.0 / tr.frame_dt)) + 1
            vac = pgk.compute_vacf(tr, edges=edges, profile=run.profile, flow_removal=run.flow_removal, keep_lag=keep)
            run.tables["vacf"] = vac.table()
        except Exception as exc:  # noqa: BLE001
            run.tables["vacf"] = None
            run.analysis.setdefault("report_notes", []).append(f"VACF not computed: {exc}")


# ----------------------------------------------------------------------------- random walk


def run_walk(run: RunData, n_walkers: int = 40_000, tau: float = 1.0, seed: int = 0, t_max_cap: float = 600.0) -> dict:
    """The paper's random walk with the run's measured v(r) (profile.csv) and c1, c2 fitted to its D(r).

    c1, c2 (d s^1/2): fit_step_constants on the bins r_lo >= 2 d (the paper's walk disagrees with data
    for r < 2); when the fit fails, the local estimate c = sqrt(2 tau median(D/shear rate)). Walkers start
    uniformly in [0, r_top) d in the data's bins; lags up to the data's longest (at most t_max_cap s).
    Returns dict(msd, diff (the data's flow removal), diff_rt {mode: table}, phi_min, c1, c2, how, table).
    """
    from . import angles as pang
    from .models import fit_step_constants, paper_walk_fields, random_walk
    from .models.calibrate import model_diffusivity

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
        c1 = float(np.sqrt(2 * tau * np.median(d.loc[sel, "D_rr"] / g[sel]))) if sel.any() else 0.48
        c2 = float(np.sqrt(2 * tau * np.median(d.loc[sel, "D_tt"] / g[sel]))) if sel.any() else 0.66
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


# ----------------------------------------------------------------------------- force network (optional)


def chain_analysis(run: RunData) -> dict:
    """Strong-network orientation from the contact dump (postproc.forces, imported lazily) and its verdict
    against phi_min and D_rt (forces.chain_diffusion_verdict). Returns {} plus 'error' when unavailable."""
    try:
        from . import forces as F
    except Exception as exc:  # noqa: BLE001
        return dict(error=f"postproc.forces not importable ({type(exc).__name__}: {exc})")
    if not (run.path / "contacts.dump").exists():
        return dict(error=f"no contacts.dump in {run.path}")
    try:
        rc = F.load_run_contacts(str(run.path))
        chains_r = F.orientation_vs_r(rc.table, run.bin_width)
        chains_t = F.orientation_vs_time(rc.table)
        summ = F.summary(chains_t)
        walk_tab = run.walk.get("table") if run.walk else None
        try:  # the item-3 verdict as network_plots states it, else straight from forces
            from .network_plots import item3_verdict

            verdict = item3_verdict(run.phi_min, chains_r, run.diff, walk_tab, r_min=2.0)
        except ImportError:
            verdict = F.chain_diffusion_verdict(run.phi_min, chains_r, run.diff, walk_tab, r_min=2.0)
        # mean strong-chain angle over the bins with r >= 2 d, inverse-variance pooled (the verdict's)
        return dict(chains_r=chains_r, chains_t=chains_t, summary=summ, verdict=verdict, contacts=rc)
    except Exception as exc:  # noqa: BLE001
        return dict(error=f"postproc.forces failed: {type(exc).__name__}: {exc}")


# ----------------------------------------------------------------------------- figures


def events_analysis(run: RunData) -> dict:
    """Vortex census (25 s windows) and Lévy tail fits (5 s windows, 2.5 < r < 6.5 d) from postproc.events,
    imported lazily; {'error': ...} when unavailable."""
    try:
        from . import events as E
    except Exception as exc:  # noqa: BLE001
        return dict(error=f"postproc.events not importable ({type(exc).__name__}: {exc})")
    out = {}
    try:
        tr = run.tracks()
        T = (tr.n_frames - 1) * tr.frame_dt
        w = 25.0 if T > 25.0 else max(tr.frame_dt, T / 2)
        det, vt = E.vortex_census(tr, w, profile=run.profile)
        out.update(vortex_window_s=w, vortex_detections=det, vortex_tracks=vt,
                   n_windows=len(range(0, tr.n_frames - int(round(w / tr.frame_dt)), max(1, int(round(5.0 / tr.frame_dt))))))
    except Exception as exc:  # noqa: BLE001
        out["vortex_error"] = f"{type(exc).__name__}: {exc}"
    try:
        out["levy"] = E.levy_tail_table(run.tracks(), windows_s=(5.0,), profile=run.profile, n_boot=50)
    except Exception as exc:  # noqa: BLE001
        out["levy_error"] = f"{type(exc).__name__}: {exc}"
    return out


def _network_fig(number, label, func, args_fn):
    """Figs. 13, 19, 20 from postproc.network_plots (another module, imported lazily): a placeholder and the
    reason when it is missing, lacks `func`, its inputs are unavailable, or it fails."""
    from . import plots

    try:
        args, kw = args_fn()
    except Exception as exc:  # noqa: BLE001
        reason = f"inputs for network_plots.{func} unavailable: {type(exc).__name__}: {exc}"
        return plots.placeholder(number, label, reason), reason
    return plots.optional_figure("network_plots", func, number, label, *args, **kw)


def _chains_args(run):
    ch = run.chains or {}
    if "contacts" not in ch:
        raise RuntimeError(ch.get("error", "force-network analysis not run"))
    blocks = ch["chains_t"]["block"].to_numpy()
    return (ch["contacts"],), dict(block=int(blocks[len(blocks) // 2]) if len(blocks) else 0, chains_t=ch["chains_t"])


def build_figures(runs: list, out: Path, only=None, dpi: int = 110) -> list:
    """Draw every figure (or those whose label or number is in `only`) into out/figures at `dpi`; returns one
    dict per paper figure (number, label, func, caption, file, status real | placeholder | skipped, note, seconds)."""
    import matplotlib.pyplot as plt

    from . import plots

    main = runs[0]
    figdir = out / "figures"
    figdir.mkdir(parents=True, exist_ok=True)
    tracks = None
    tracks_err = None
    try:
        tracks = main.tracks()
    except Exception as exc:  # noqa: BLE001
        tracks_err = f"trajectory not readable: {exc}"
    chain_angle = None
    if main.chains and "verdict" in main.chains:
        v = main.chains["verdict"]
        chain_angle = dict(phi=v.get("chain_deg", np.nan), lo=v.get("chain_ci", [np.nan])[0],
                           hi=v.get("chain_ci", [np.nan, np.nan])[1])
    calls = {
        "fig_expt_schematic": lambda: plots.fig_expt_schematic(main, tracks),
        "fig_VvsR_1mHzXXs": lambda: plots.fig_VvsR_1mHzXXs(runs),
        "fig_DvsShear_all3_both": lambda: plots.fig_DvsShear_all3_both(runs),
        "fig_dffangVSr_all": lambda: plots.fig_dffangVSr_all(runs),
        "fig_dffangVSr": lambda: plots.fig_dffangVSr(main, chain_angle),
    }
    T = (main.n_frames - 1) * main.frame_dt

    def tracks_or_raise():
        if tracks is None:
            raise RuntimeError(tracks_err or "no trajectory")
        return tracks

    optional = {
        "fig_stress_chains_auto": ("fig_stress_chains", lambda: _chains_args(main)),
        "fig_levy": ("fig_levy", lambda: ((tracks_or_raise(),), dict(duration_s=min(1000.0, T)))),
        "fig_vortex": ("fig_vortex", lambda: ((tracks_or_raise(),), dict(
            profile=main.profile, **({"detections": main.events["vortex_detections"]}
                                     if main.events and main.events.get("vortex_detections") is not None else {})))),
    }
    records = []
    for number, label, func, caption in plots.FIGURES:
        fname = f"fig{number:02d}_{label.replace('-', '_')}.png"
        rec = dict(number=number, label=label, func=func, caption=caption, file=f"figures/{fname}",
                   status="real", note="")
        if only and label not in only and str(number) not in only:
            rec.update(status="skipped", note="not requested (--figures)")
            records.append(rec)
            continue
        t0 = time.perf_counter()
        try:
            if func in optional:
                fig, reason = _network_fig(number, label, *optional[func])
                if reason:
                    rec.update(status="placeholder", note=reason)
            elif func in calls:
                fig = calls[func]()
            else:
                fig = getattr(plots, func)(main)
            if func == "fig_expt_schematic" and tracks is None:
                rec.update(status="placeholder", note=tracks_err or "no trajectory")
            if func in ("fig_simdata",) and not (main.walk and main.walk.get("msd") is not None):
                rec.update(status="placeholder", note=(main.walk or {}).get("error", "random walk not run"))
        except Exception as exc:  # noqa: BLE001 - one broken figure must not stop the report
            reason = f"{func} failed: {type(exc).__name__}: {exc}"
            fig = plots.placeholder(number, label, reason)
            rec.update(status="placeholder", note=reason, traceback=traceback.format_exc())
        fig.savefig(figdir / fname, dpi=dpi, bbox_inches="tight" if getattr(fig, "_couette_tight", True) else None)
        plt.close(fig)
        rec["seconds"] = time.perf_counter() - t0
        records.append(rec)
    ch = main.chains or {}
    if "chains_r" in ch and (not only or "stress-chains-auto" in only or "13" in only):  # supplementary: chain angle vs r and vs time (network_plots.fig_chain_angles)
        rec = dict(number=13, label="stress-chains-auto (angles)", func="fig_chain_angles",
                   caption="Strong-network orientation vs r and vs time (supplement to Fig. 13)",
                   file="figures/fig13b_chain_angles.png", status="real", note="", supplement=True)
        fig, reason = _network_fig(13, "chain angles", "fig_chain_angles", lambda: ((ch["chains_r"], ch["chains_t"]), {}))
        if reason:
            rec.update(status="placeholder", note=reason)
        fig.savefig(figdir / "fig13b_chain_angles.png", dpi=dpi, bbox_inches="tight")
        plt.close(fig)
        records.insert(next(i for i, r in enumerate(records) if r["number"] == 13) + 1, rec)
    return records


# ----------------------------------------------------------------------------- numbers


def _row(quantity, paper, sim=np.nan, lo=np.nan, hi=np.nan, units="", where="", note=""):
    return dict(quantity=quantity, paper_value=paper, simulated_value=sim, ci_lo=lo, ci_hi=hi, units=units,
                where=where, note=note)


def _profile_fit_ci(profile, V0, n_boot=200, seed=0):
    """Percentile 95% CIs of the fit_profile parameters from a parametric bootstrap of v_theta (its standard
    errors), refitting with postproc.profile.fit_profile each time."""
    from .profile import fit_profile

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


def _band_row(df, lo=2.0, hi=3.0):
    from .plots import _band_rows

    return _band_rows(df, lo, hi)


def _mean_with_ci(df, col, sel):
    """Mean of df[col] over sel with the CI from the per-bin 95% CIs (independent bins)."""
    x = df.loc[sel, col].to_numpy(float)
    se = (df.loc[sel, f"{col}_hi"].to_numpy(float) - df.loc[sel, f"{col}_lo"].to_numpy(float)) / (2 * Z95)
    ok = np.isfinite(x)
    if not ok.any():
        return np.nan, np.nan, np.nan
    m = float(x[ok].mean())
    s = float(np.sqrt(np.nansum(se[ok] ** 2)) / ok.sum())
    return m, m - Z95 * s, m + Z95 * s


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


def numbers_table(runs: list, figures: list | None = None) -> pd.DataFrame:
    """The paper's numbers (numbers.md, one or more rows each) beside the simulated ones, NUMBERS_COLUMNS.

    simulated_value is a number where one exists (NaN when it cannot be measured here, with the reason in
    note); ci_lo/ci_hi are 95% intervals (bootstrap over grains, or ±1.96 standard errors as noted).
    """
    from . import diffusion as pdiff
    from .profile import fit_profile

    main = runs[0]
    R = []
    der = main.scene.get("derived", {})
    cfg = main.scene.get("config", {})
    R.append(_row("grains (flowing disks)", "~40,000", main.n_grains, where="scene.json", units="disks",
                  note="bidisperse 3 small : 1 large as the paper"))
    if der:
        R.append(_row("small : large ratio", "3 : 1", der.get("n_small", np.nan) / max(der.get("n_large", 1), 1),
                      where="scene.json", units="n_S/n_L"))
        R.append(_row("d_L / d_S", "0.50/0.42 = 1.19", der.get("d_large", np.nan) / der.get("d_small", np.nan),
                      where="scene.json"))
    R.append(_row("wheel radius R_i", "44.6", main.wheel_radius or np.nan, units="d", where="run.yaml",
                  note="smaller cell than the paper's (cost)"))
    R.append(_row("outer ring R_o", "110.9", main.ring_radius or np.nan, units="d", where="run.yaml"))
    R.append(_row("wheel speed V_0 at f = 1 mHz", "0.28", main.V0, units="d/s", where="run.yaml",
                  note=f"paper clock mapped onto the simulated wheel; f = {main.f_mhz:g} mHz"))
    R.append(_row("wheel frequencies of the runs", "0.1–10 mHz (three rates in Fig. 9)",
                  ", ".join(f"{r_.f_mhz:g}" for r_ in runs), units="mHz", where="scene.json",
                  note=f"{len(runs)} run(s); frame rates {', '.join(f'{1 / r_.frame_dt:.3g}' for r_ in runs)} Hz"))
    rev = main.timing.get("shear", {}).get("revolutions", np.nan)
    R.append(_row("transient before measuring", "≥ 1 revolution", rev, units="wheel revolutions",
                  where="timing.shear.json", note="shear stage until the chunk-mean torque is steady"))
    R.append(_row("frame rate", "up to 7.5 (1.08 in Fig. 2)", 1 / main.frame_dt, units="Hz (paper clock)",
                  where="analysis.json"))
    R.append(_row("frames per run", "~1500 (1080 in Fig. 2)", main.n_frames, units="frames", where="analysis.json"))
    if main.wheel_radius:
        revs = (main.n_frames - 1) * main.frame_dt * main.V0 / (2 * math.pi * float(main.wheel_radius))
        R.append(_row("production length", "1 revolution (Fig. 2 run)", revs, units="wheel revolutions",
                      where="analysis.json, run.yaml"))

    # profile (Fig. 2, 3): Eq. 9's window as the paper applies it (upper cutoff only when V0 > d/Δt)
    from .plots import resolvable

    prof = main.profile.copy()
    prof["resolvable"] = resolvable(prof, main.V0, main.frame_dt)
    fit = fit_profile(prof, v0=main.V0)
    ci = _profile_fit_ci(prof, main.V0)
    for k, paper, name in (("exp_a", "1.071", "exponential fit amplitude (v/V0, r < 7.5 d)"),
                           ("exp_b", "0.521", "exponential fit decay rate"),
                           ("gauss_a", "0.925", "gaussian fit amplitude"),
                           ("gauss_b", "0.284", "gaussian fit linear coefficient"),
                           ("gauss_c", "0.0534", "gaussian fit quadratic coefficient")):
        R.append(_row(name, paper, fit[k], *ci[k], units={"exp_b": "1/d", "gauss_b": "1/d", "gauss_c": "1/d²"}.get(k, ""),
                      where="Fig. 2; profile.csv", note=f"{fit['n_fit']} resolvable bins; CI: parametric bootstrap of v_θ"))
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
    R.append(_row("v_θ tail decay rate (several frame rates)", "1.25", tail["tail_b"], tail_lo, tail_hi, "1/d",
                  "Fig. 3; profile.csv of every run", tail_note))
    R.append(_row("resolvable velocity, lower limit (1/N)(1/20)(d/Δt)", "5e-5 (N = 1080, 1.08 Hz)",
                  float(prof["v_min_resolvable"].iloc[0]), units="d/s", where="Eq. 9; profile.csv"))
    R.append(_row("resolvable velocity, upper limit 0.1 d/Δt", "0.108 (1.08 Hz)",
                  float(prof["v_max_resolvable"].iloc[0]), units="d/s", where="Eq. 9; profile.csv"))
    v = (prof["v_theta"] / main.V0).to_numpy(float)
    r = prof["r_mid"].to_numpy(float)
    band = np.nan
    ok = np.isfinite(v) & (v > 0)
    below = np.nonzero(ok & (v < 0.1))[0]
    if below.size and below[0] > 0 and ok[below[0] - 1]:
        j = below[0]
        band = float(np.interp(np.log(0.1), [np.log(v[j]), np.log(v[j - 1])], [r[j], r[j - 1]]))
    R.append(_row("shear band thickness (r where v_θ = 0.1 V0)", "~5 (paper exp fit: 4.4)", band, units="d",
                  where="Fig. 2; profile.csv", note="definition ours: paper says 'nominal ~5 d'"))

    # MSD and VACF (Figs. 4-7)
    R.append(_row("MSD fit window", "5–30 s", f"{main.fit_window[0]:g}–{main.fit_window[1]:g} s", units="s",
                  where="analysis.json"))
    vac = main.vacf
    if vac is not None and len(vac):
        m, (lo, hi) = _band_row(vac)
        for col, name in (("c_rr", "radial"), ("c_tt", "tangential")):
            c = m[col].to_numpy(float)
            t = m["t"].to_numpy(float)
            z = np.nonzero(c <= 0)[0]
            R.append(_row(f"velocity decorrelation time ({name}, {lo:g}<r<{hi:g} d)", "~4", t[z[0]] if z.size else np.nan,
                          units="s", where="Fig. 5; vacf.csv", note="first lag with C(t) ≤ 0"
                          + ("" if z.size else "; never within the run")))
    d = main.diff
    rm = 0.5 * (d["r_lo"] + d["r_hi"])
    for comp, name in (("tt", "D_θθ"), ("rr", "D_rr")):
        col = d[f"D_{comp}"]
        R.append(_row(f"r of maximum {name}", "≈ 2", float(rm[col.idxmax()]) if col.notna().any() else np.nan,
                      units="d", where="Fig. 6, 12; diffusivity.csv", note="bin centre"))

    # D vs shear rate (Figs. 8, 9)
    fits = main.shear_fits
    for comp, paper, name in (("tt", "0.200", "D_θθ/γ̇ (one run, f = 1 mHz)"), ("rr", "0.108", "D_rr/γ̇ (one run, f = 1 mHz)")):
        k, ke = _k(fits, comp)
        R.append(_row(name, paper, k, k - Z95 * ke, k + Z95 * ke, "d²", "Fig. 8; shear_fits.csv",
                      "least squares through 0, r ≥ 2 d; CI ±1.96 SE"))
    allrows = pd.concat([r_.diff for r_ in runs], ignore_index=True)
    pf = pdiff.fit_shear_scaling(allrows)
    pf.insert(0, "method", "msd")
    kt, kte = _k(pf, "tt")
    kr, kre = _k(pf, "rr")
    R.append(_row("D_θθ/γ̇ (all runs)", "0.223", kt, kt - Z95 * kte, kt + Z95 * kte, "d²", "Fig. 9; diffusivity.csv",
                  f"{len(runs)} run(s) pooled, r ≥ 2 d"))
    R.append(_row("D_rr/γ̇ (all runs)", "0.108", kr, kr - Z95 * kre, kr + Z95 * kre, "d²", "Fig. 9; diffusivity.csv",
                  f"{len(runs)} run(s) pooled, r ≥ 2 d"))
    R.append(_row("D_θθ/D_rr", "≈ 2", *_ratio_ci(kt, kte, kr, kre), "", "Fig. 9", "ratio of the pooled slopes"))
    med = pf.set_index("component")["ratio_median"]
    R.append(_row("magnitude D/(d² γ̇), radial … tangential", "0.1–0.2", f"{med['rr']:.3g}–{med['tt']:.3g}", units="d²",
                  where="§III.B; diffusivity.csv", note="medians of D/γ̇ over r ≥ 2 d, all runs"))

    # D_rt (Fig. 10, 18)
    far = d["r_lo"] >= 2 - 1e-9
    ratio = (d.loc[far, "D_rt"].abs() / d.loc[far, "D_rr"]).median() if far.any() else np.nan
    R.append(_row("|D_rθ| / D_rr", "~0.1", float(ratio), units="", where="Fig. 10; diffusivity.csv",
                  note="median over r ≥ 2 d"))
    m_, lo_, hi_ = _mean_with_ci(d, "D_rt", d["r_lo"] >= 3 - 1e-9)
    R.append(_row("D_rθ away from the wheel (r ≥ 3 d, MSD)", "negative", m_, lo_, hi_, "d²/s",
                  "Fig. 10; diffusivity.csv", "mean over bins; CI from the per-bin bootstrap CIs"))
    gk = main.gk
    if gk is not None:
        m_, lo_, hi_ = _mean_with_ci(gk, "D_rt", gk["r_lo"] >= 3 - 1e-9)
        R.append(_row("D_rθ away from the wheel (r ≥ 3 d, cross-correlation)", "negative", m_, lo_, hi_, "d²/s",
                      "Fig. 18; diffusivity_gk.csv", "mean over bins; CI from the per-bin bootstrap CIs"))

    # random walk (Figs. 11, 12, 16, 18)
    w = main.walk
    if w and w.get("diff") is not None:
        R.append(_row("walk c1", "0.48", w["c1"], units="d s^½", where="Fig. 11; walk/", note=w["how"]))
        R.append(_row("walk c2", "0.66", w["c2"], units="d s^½", where="Fig. 11; walk/", note=w["how"]))
        R.append(_row("walk D_θ/D_r = (c2/c1)²", "1.9", (w["c2"] / w["c1"]) ** 2, where="Fig. 11"))
        wd = w["diff"].copy()
        key = d[["r_lo", "D_rr", "D_tt"]].assign(r_lo=d["r_lo"].round(9))
        wd["r_lo"] = wd["r_lo"].round(9)
        mm = key.merge(wd[["r_lo", "D_rr", "D_tt"]], on="r_lo", suffixes=("", "_walk"))
        for region, sel in (("r < 2 d", mm["r_lo"] < 2 - 1e-9), ("r ≥ 2 d", mm["r_lo"] >= 2 - 1e-9)):
            dev = pd.concat([(mm.loc[sel, "D_rr_walk"] / mm.loc[sel, "D_rr"] - 1).abs(),
                             (mm.loc[sel, "D_tt_walk"] / mm.loc[sel, "D_tt"] - 1).abs()])
            R.append(_row(f"walk vs data D, {region}: median |D_walk/D_data − 1|",
                          "large (walk overestimates)" if region == "r < 2 d" else "small (very good agreement)",
                          float(dev.median()) if len(dev) else np.nan, where="Fig. 12; walk/diffusivity.csv"))
        for mode, tab in w["diff_rt"].items():
            m_, lo_, hi_ = _mean_with_ci(tab, "D_rt", tab["r_lo"] >= 0)
            R.append(_row(f"walk D_rθ (flow removal '{mode}')", "always positive", m_, lo_, hi_, "d²/s",
                          "Fig. 18; walk/", "mean over bins; CI from the walk's MC errors; θ̂ along the wheel's "
                          "motion, so the shear coupling makes ⟨Δr Δs⟩ < 0 with 'initial' removal (paper's sign: §VI)"))
        wp = w["phi_min"]
        R.append(_row("walk φ_min (mean over r)", "≤ 0", float(np.nanmean(wp["phi_min_deg"])), units="deg",
                      where="Fig. 16; walk/", note=f"flow removal '{w['flow_removal_phi']}'"))
    else:
        R.append(_row("walk c1, c2", "0.48, 0.66", note=f"random walk not run: {(w or {}).get('error', '')}",
                      where="Fig. 11"))

    # phi_min (Figs. 14-16)
    pm = main.phi_min
    if pm is not None and len(pm):
        first = pm.iloc[0]
        R.append(_row(f"φ_min next to the wheel ({first['r_lo']:g}<r<{first['r_hi']:g} d)", "≈ 0",
                      first["phi_min_deg"], first["phi_min_lo"], first["phi_min_hi"], "deg", "Fig. 15; phi_min.csv",
                      "parabola fit ±30°; CI bootstrap over grains"))
        m_, lo_, hi_ = _mean_with_ci(pm.rename(columns={"phi_min_deg": "phi"}).assign(
            phi_lo=pm["phi_min_lo"], phi_hi=pm["phi_min_hi"]), "phi", pm["r_lo"] >= 3 - 1e-9)
        R.append(_row("φ_min away from the wheel (mean over r ≥ 3 d)", "rising toward the chain angle (20–30)",
                      m_, lo_, hi_, "deg", "Fig. 15, 16; phi_min.csv", "CI from the per-bin CIs"))
    ch = main.chains or {}
    if "verdict" in ch:
        v = ch["verdict"]
        s = ch["summary"]
        R.append(_row("force-chain mean angle from r̂ (time mean)", "20–30", s["phi_mean_deg"],
                      s["phi_mean_deg"] - s["phi_std_deg"], s["phi_mean_deg"] + s["phi_std_deg"], "deg",
                      "Fig. 13; contacts.dump", f"strong-network fabric over {s['n_blocks']} snapshots; "
                                                "interval: ±1 std over time (paper: fluctuates strongly)"))
        R.append(_row("force-chain angle pooled over r ≥ 2 d", "20–30", v["chain_deg"], *v["chain_ci"], "deg",
                      "Fig. 13, 15; contacts.dump", "postproc.forces.chain_diffusion_verdict"))
        R.append(_row("φ_min pooled over r ≥ 2 d vs chain angle", "φ_min → chain angle", v["phi_min_deg"],
                      *v["phi_min_ci"], "deg", "Fig. 15", f"verdict: {v['verdict']}; φ_min > 0: {v['phi_min_positive']}, "
                                                         f"at chain angle: {v['phi_min_at_chain']}, D_rθ < 0: {v['drt_negative']}"))
    else:
        R.append(_row("force-chain mean angle from r̂", "20–30", where="Fig. 13",
                      note="not measured: " + ch.get("error", "force-network analysis not run")))

    # Green-Kubo (Figs. 5, 17)
    if gk is not None:
        R.append(_row("Green–Kubo plateau window", "85–185 s (after a ~5 s transient)",
                      f"{gk['gk_t0'].iloc[0]:.3g}–{gk['gk_t1'].iloc[0]:.3g} s", units="s", where="diffusivity_gk.csv",
                      note="the paper's window when the run reaches it, else detected"))
        mm = d.merge(gk, on=["r_lo", "r_hi"], suffixes=("", "_gk"))
        for comp, name in (("tt", "D_θθ"), ("rr", "D_rr")):
            q = mm[f"D_{comp}_gk"] / mm[f"D_{comp}"]
            sel = mm["r_lo"] >= 2 - 1e-9
            R.append(_row(f"Green–Kubo / MSD {name}, r ≥ 2 d (median)", "≈ 1 (agree)", float(q[sel].median()),
                          where="Fig. 17", note="ratio per bin"))
            R.append(_row(f"Green–Kubo / MSD {name}, next to the wheel", "≠ 1 for D_θθ only" if comp == "tt" else "≈ 1",
                          float(q.iloc[0]) if len(q) else np.nan, where="Fig. 17",
                          note=f"bin {mm['r_lo'].iloc[0]:g}–{mm['r_hi'].iloc[0]:g} d" if len(mm) else ""))

    # Lévy-like flights and vortices (Figs. 19, 20; postproc.events)
    ev = main.events or {}
    lv = ev.get("levy")
    if lv is not None and len(lv):
        for comp in ("theta", "r"):
            row = lv[lv["component"] == comp]
            if len(row):
                x = row.iloc[0]
                a, se = float(x["alpha"]), float(x["alpha_se"])
                R.append(_row(f"displacement tail exponent α ({'tangential' if comp == 'theta' else 'radial'}, 5 s windows)",
                              "Lévy needs 2 < α < 3 (paper: too few flights to tell)", a, a - Z95 * se, a + Z95 * se, "",
                              "Fig. 19; postproc.events", f"2.5 < r < 6.5 d; power law: {bool(x['power_law'])}, "
                              f"Lévy (α < 3): {bool(x['levy'])}; KS p = {float(x['ks_p']):.2g}; n_tail = {int(x['n_tail'])}"))
    else:
        R.append(_row("Lévy-like flights", "r ≈ 4–5 d; trajectories over 1000 s, 5 s smoothing", where="Fig. 19",
                      note="not measured: " + ev.get("levy_error", ev.get("error", "events analysis not run"))))
    vt = ev.get("vortex_tracks")
    if vt is not None:
        nw = max(int(ev.get("n_windows", 0)), 1)
        R.append(_row("vortices per 25 s window", "rare, transient", len(ev["vortex_detections"]) / nw, units="1/window",
                      where="Fig. 20; postproc.events",
                      note=f"{len(vt)} linked vortices in {nw} windows of {ev['vortex_window_s']:g} s (step 5 s)"))
        if len(vt):
            R.append(_row("vortex size (grains, max over its life)", "10–20 grains rearranging", float(vt["n_grains_max"].median()),
                          float(vt["n_grains_max"].min()), float(vt["n_grains_max"].max()), "grains", "Fig. 20",
                          "median; interval: min–max over vortices"))
            R.append(_row("vortex lifetime", "transient", float(vt["lifetime_s"].median()), float(vt["lifetime_s"].min()),
                          float(vt["lifetime_s"].max()), "s", "Fig. 20", "median; interval: min–max over vortices"))
    else:
        R.append(_row("vortices", "rare, transient; 25 s windows; 10–20 grains", where="Fig. 20",
                      note="not measured: " + ev.get("vortex_error", ev.get("error", "events analysis not run"))))
    return pd.DataFrame(R, columns=NUMBERS_COLUMNS)


# ----------------------------------------------------------------------------- page


def _fmt(x):
    if isinstance(x, str):
        return x
    if x is None or (isinstance(x, float) and not np.isfinite(x)):
        return "—"
    if isinstance(x, (bool, np.bool_)):
        return str(bool(x))
    if isinstance(x, (int, np.integer)):
        return f"{int(x):,}"
    ax = abs(float(x))
    if ax != 0 and (ax < 1e-3 or ax >= 1e5):
        return f"{float(x):.3g}"
    return f"{float(x):.4g}"


def _md_escape(s: str) -> str:
    return str(s).replace("|", "\\|")


def cross_engine_section(pairs, out: Path, dpi: int = 110) -> list:
    """Compare each (LAMMPS run dir, LIGGGHTS run dir) pair (postproc.cross_engine.compare_pair), write
    out/cross_engine_<run>.csv and out/figures/cross_engine_<run>.png; returns one record per pair (the
    compare_pair dict plus name, csv, file, and error when the figure failed). A pair that cannot be read raises."""
    import matplotlib.pyplot as plt

    from . import cross_engine as xe

    records, seen = [], set()
    for a, b in pairs or []:
        a, b = Path(a), Path(b)
        for d in (a, b):
            if not d.is_dir():
                raise FileNotFoundError(f"--cross-engine: no such directory {d}")
        rec = xe.compare_pair(a, b)
        name = _run_name(a)
        slug = re.sub(r"[^A-Za-z0-9_.~-]+", "_", name)
        while slug in seen:
            slug += "_"
        seen.add(slug)
        rec.update(name=name, twin=_run_name(b), csv=f"cross_engine_{slug}.csv", file=f"figures/cross_engine_{slug}.png")
        rec["table"].to_csv(out / rec["csv"], index=False)
        (out / "figures").mkdir(parents=True, exist_ok=True)
        try:
            fig = xe.figure(rec["table"], title=f"{name} (LAMMPS) vs {rec['twin']} (LIGGGHTS): error bars 1σ; "
                                                f"z = (LIGGGHTS − LAMMPS) / √(σ_a² + σ_b²), grey bands |z| ≤ 1, 2")
        except Exception as exc:  # noqa: BLE001 - the tables and numbers still go into the report
            from . import plots

            rec["error"] = f"figure failed: {type(exc).__name__}: {exc}"
            fig = plots.placeholder(0, "cross-engine", rec["error"])
        fig.savefig(out / rec["file"], dpi=dpi, bbox_inches="tight" if getattr(fig, "_couette_tight", True) else None)
        plt.close(fig)
        records.append(rec)
    for k, group in enumerate(xe.seed_groups([r["dirs"]["lammps"] for r in records])):
        # several seeds of one scene: compare the engines' seed ensembles
        members = [records[i] for i in group]
        ens = xe.compare_ensembles([(r["dirs"]["lammps"], r["dirs"]["liggghts"]) for r in members],
                                   loaded=[r["runs"] for r in members])  # each trajectory read once
        tag = "" if k == 0 else f"_{k + 1}"
        ens.update(kind="ensemble", name=", ".join(r["name"] for r in members), csv=f"cross_engine_ensemble{tag}.csv",
                   file=f"figures/cross_engine_ensemble{tag}.png")
        ens["table"].to_csv(out / ens["csv"], index=False)
        fig = xe.figure(ens["table"], title=f"seed ensembles ({len(members)} runs per engine), LAMMPS vs LIGGGHTS: mean "
                                            "over seeds, error bars 1σ of the mean (run-to-run scatter); z per bin")
        fig.savefig(out / ens["file"], dpi=dpi)
        plt.close(fig)
        records.append(ens)
    return records


def _cross_engine_markdown(records: list) -> list:
    """Lines of the report's "Second engine: LAMMPS vs LIGGGHTS" section."""
    from . import cross_engine as xe

    def z2(x):
        return "—" if x is None else f"{x:.2f}"

    def mega(x):
        return "—" if not x else f"{x / 1e6:.3g}"

    L = ["## Second engine: LAMMPS vs LIGGGHTS", "",
         "The same scene (preset and overrides) rendered for LAMMPS and for LIGGGHTS 3.8.0 and analysed the same "
         "way. The two runs are statistically independent (each engine packs its own grains from the same seed), "
         "so per r bin z = (LIGGGHTS − LAMMPS) / √(σ_LAMMPS² + σ_LIGGGHTS²), σ the 1σ error: the standard error "
         "over grains for v_θ, the bootstrap 95% CI half-width / 1.96 for D. Engines that agree have "
         "|z| ≤ 1 in ~68% and |z| ≤ 2 in ~95% of the bins, mean z² ≈ 1. In this section's figures the error "
         "bars are 1σ (not 95% CIs). Throughput: atom-steps per wall second over every stage's loops, from the "
         "engines' own `Loop time` lines in log.*.lammps.", ""]
    for rec in records:
        if rec.get("kind") == "ensemble":
            L += _ensemble_markdown(rec, z2, mega)
            continue
        L += [f"### `{rec['name']}` (LAMMPS) vs `{rec['twin']}` (LIGGGHTS)", "",
              f"Per-bin values, errors and z: [{rec['csv']}]({rec['csv']}).", ""]
        if rec.get("time_blocks"):
            L += [f"Errors here are per bin the larger of the over-grains error and the standard error over "
                  f"{rec['time_blocks']} contiguous time blocks of each run (each block analysed on its own): the "
                  "over-grains errors miss the time correlation and drift of a run.", ""]
        if rec["scene_differences"]:
            L += [f"**The two scenes differ** beyond run.engine and run.ranks: "
                  + ", ".join(f"`{k}`" for k in rec["scene_differences"]) + ".", ""]
        L += ["| quantity | units | bins | within 1σ | within 2σ | max \\|z\\| | mean z² |", "|---|---|---|---|---|---|---|"]
        for q, (label, units, _) in xe.QUANTITIES.items():
            s = rec["summary"][q]
            L.append(f"| {label} | {units} | {s['bins']} | {s['within_1sigma']} | {s['within_2sigma']} | "
                     f"{z2(s['max_abs_z'])} | {z2(s['mean_z2'])} |")
        L += ["", "| engine | run | ranks | atoms | loop steps | loop time (s) | M atom-steps/s | M atom-steps/s per rank |",
              "|---|---|---|---|---|---|---|---|"]
        per_rank = {}
        for eng, run in (("lammps", rec["name"]), ("liggghts", rec["twin"])):
            t = rec["throughput"][eng]
            rate, ranks = t["atom_steps_per_s"], t["ranks"]
            per_rank[eng] = rate / ranks if rate and ranks else None
            L.append(f"| {xe.ENGINE_LABELS[eng]} | `{run}` | {_fmt(ranks)} | {_fmt(t['n_atoms'] or None)} | "
                     f"{_fmt(t['steps'] or None)} | {_fmt(t['loop_s'] or None)} | {mega(rate)} | {mega(per_rank[eng])} |")
        if per_rank["lammps"] and per_rank["liggghts"]:
            L += ["", f"LIGGGHTS runs at {per_rank['liggghts'] / per_rank['lammps']:.2f}× LAMMPS's atom-steps/s per rank."]
        missing = [xe.ENGINE_LABELS[e] for e in ("lammps", "liggghts") if not rec["throughput"][e]["stages"]]
        if missing:
            L += ["", f"No log.*.lammps in the {' and '.join(missing)} run: throughput not measured."]
        if rec.get("error"):
            L += ["", f"**Placeholder**: {rec['error']}"]
        L += ["", f"![cross-engine {rec['name']}]({rec['file']})", ""]
    return L


def _ensemble_markdown(rec: dict, z2, mega) -> list:
    """Lines of the seed-ensemble subsection (postproc.cross_engine.compare_ensembles)."""
    from . import cross_engine as xe

    n = len(rec["pairs"])
    seeds = ", ".join(str(s) for s in rec["seeds"])
    names = rec["name"].split(", ")
    runs = f"; LAMMPS runs {', '.join(f'`{x}`' for x in names)}" if len(set(names)) == len(names) else ""
    L = [f"### Seed ensembles: {n} runs per engine (seeds {seeds}{runs})", "",
         "One pair's comparison lives with the scatter between runs of the same engine: a packing that relaxes "
         "differently under shear changes v_θ and D beyond the errors within one run. Here each engine's runs are "
         "averaged per r bin and the error is that of the mean over seeds, σ = √(max(s²/k, Σσ_i²/k²)) with s the "
         "sample standard deviation over the k runs: z = (LIGGGHTS − LAMMPS) / √(σ_LAMMPS² + σ_LIGGGHTS²). "
         f"Per-bin means, errors, z and run counts: [{rec['csv']}]({rec['csv']}).", ""]
    if rec["scene_differences"]:
        L += ["**These runs are not seeds of one scene**: their scenes also differ in "
              + ", ".join(f"`{k}`" for k in rec["scene_differences"]) + ".", ""]
    L += ["| quantity | units | bins | within 1σ | within 2σ | max \\|z\\| | mean z² | same engine, two seeds: within 2σ |",
          "|---|---|---|---|---|---|---|---|"]
    for q, (label, units, _) in xe.QUANTITIES.items():
        s = rec["summary"][q]
        same = " / ".join(f"{xe.ENGINE_LABELS[e]} {rec['same_engine'][e][q]['within_2sigma']}/{rec['same_engine'][e][q]['bins']}"
                          for e in xe.ENGINES)
        L.append(f"| {label} | {units} | {s['bins']} | {s['within_1sigma']} | {s['within_2sigma']} | "
                 f"{z2(s['max_abs_z'])} | {z2(s['mean_z2'])} | {same} |")
    t = rec["throughput"]
    rate = {e: t[e]["atom_steps_per_s"] for e in xe.ENGINES}
    L += ["", "Throughput over all runs: " + ", ".join(
        f"{xe.ENGINE_LABELS[e]} {mega(rate[e])} M atom-steps/s ({t[e]['runs']} runs, {_fmt(t[e]['loop_s'] or None)} s "
        f"of loops, {_fmt(t[e]['ranks'])} rank(s))" for e in xe.ENGINES)
        + (f"; LIGGGHTS/LAMMPS = {rate['liggghts'] / rate['lammps']:.2f}." if rate["lammps"] and rate["liggghts"] else "."),
        "", f"![cross-engine seed ensembles]({rec['file']})", ""]
    return L


def write_markdown(out: Path, runs: list, figures: list, numbers: pd.DataFrame, timings: dict,
                   cross: list | None = None) -> Path:
    from . import plots

    L = ["# couette: simulated dense granular shear vs Utter & Behringer, PRE 69, 031308 (2004)", ""]
    L.append(f"Generated {time.strftime('%Y-%m-%d %H:%M:%S')} by `couette report` from {len(runs)} run(s). "
             "Units: r = R − R_i in mean grain diameters d from the wheel surface, t in seconds of the paper's clock, "
             "D in d²/s, γ̇ in 1/s, angles in degrees from r̂ toward θ̂ (the wheel's motion). "
             "Grey lines in the figures are the paper's fits; error bars and bands are 95% CIs.")
    L += ["", "## Runs", "", "| tag | run | path | f (mHz) | V0 (d/s) | 1/Δt (Hz) | frames | grains | flow removal | wall time (s) |",
          "|---|---|---|---|---|---|---|---|---|---|"]
    for r in runs:
        wall = sum(float(t.get("wall_s", 0)) for t in r.timing.values())
        L.append(f"| {r.tag or r.name} | {r.name}{' (main)' if r is runs[0] else ''} | `{r.path}` | {r.f_mhz:g} | {r.V0:.3g} | "
                 f"{1 / r.frame_dt:.3g} | {r.n_frames} | {r.n_grains} | {r.flow_removal} | {wall:.0f} |")
    if len(runs) == 1:
        L += ["", "Only one run was given: the multi-run figures (Fig. 3 frame rates, Fig. 9 wheel rates, "
              "Fig. 16 φ_min for several data sets) show that one run and say so."]
    missing = [f for f in figures if f["status"] == "placeholder"]
    L += ["", "## Missing figures", ""]
    if missing:
        for f in missing:
            L.append(f"- **Fig. {f['number']} `{f['label']}`**: {f['note']}")
    else:
        L.append("None: every paper figure has a simulated analogue.")
    notes = [n for r in runs for n in r.analysis.get("report_notes", [])]
    notes.append("Eq. 9's resolvable window: the upper limit 0.1 d/Δt is applied only when V0 > d/Δt, as the paper "
                 "says (§III.A); the `resolvable` column of profile.csv always applies it. Positions in a simulation "
                 "are exact: the window is kept to compare with the paper, not because tracking fails.")
    if runs[0].walk and runs[0].walk.get("error"):
        notes.append("random walk: " + runs[0].walk["error"])
    if runs[0].chains and runs[0].chains.get("error"):
        notes.append("force network: " + runs[0].chains["error"])
    for k in ("error", "vortex_error", "levy_error"):
        if runs[0].events and runs[0].events.get(k):
            notes.append("events: " + runs[0].events[k])
    if notes:
        L += ["", "Other notes:", ""] + [f"- {n}" for n in notes]
    L += ["", "## The paper's numbers beside the simulated ones", "",
          "Also in `numbers.csv` (columns: " + ", ".join(NUMBERS_COLUMNS) + ").", "",
          "| quantity | paper | simulated | 95% CI | units | where | note |", "|---|---|---|---|---|---|---|"]
    for _, row in numbers.iterrows():
        ci = "—" if not (np.isfinite(row["ci_lo"]) and np.isfinite(row["ci_hi"])) else \
            f"[{_fmt(row['ci_lo'])}, {_fmt(row['ci_hi'])}]"
        L.append("| " + " | ".join(_md_escape(x) for x in (row["quantity"], row["paper_value"], _fmt(row["simulated_value"]),
                                                              ci, row["units"], row["where"], row["note"])) + " |")
    L += ["", "## Figures", ""]
    doc = {name: (getattr(plots, name).__doc__ or "").strip() for _, _, name, _ in plots.FIGURES if hasattr(plots, name)}
    skipped = [f for f in figures if f["status"] == "skipped"]
    if skipped:
        L += [f"Not drawn this time (not requested with --figures): "
              + ", ".join(f"Fig. {f['number']} `{f['label']}`" for f in skipped) + ".", ""]
    for f in figures:
        if f["status"] == "skipped":
            continue
        L.append(f"### Fig. {f['number']} `{f['label']}` — {f['caption']}")
        L.append("")
        if f["status"] != "real":
            L.append(f"**Placeholder**: {f['note']}")
            L.append("")
        elif doc.get(f["func"]):
            L.append(re.sub(r"\s+", " ", doc[f["func"]]))
            L.append("")
        L.append(f"![Fig. {f['number']} {f['label']}]({f['file']})")
        L.append("")
    if cross:
        L += _cross_engine_markdown(cross)
    L += ["## Timings", "", "| step | s |", "|---|---|"] + [f"| {k} | {v:.2f} |" for k, v in timings.items()]
    path = out / "report.md"
    path.write_text("\n".join(L) + "\n")
    return path


# ----------------------------------------------------------------------------- entry points


def build_report(run_dirs, out, n_walkers: int = 40_000, walk: bool = True, forces: bool = True,
                 events: bool = True, seed: int = 0, figures=None, dpi: int = 110, cross_engine=None) -> dict:
    """Build DIR/report.md, DIR/figures/*.png, DIR/numbers.csv from run directories; returns a summary dict
    (report, numbers, figures: the per-figure records, missing: [labels], cross_engine: one record per
    (LAMMPS run dir, LIGGGHTS run dir) pair given in cross_engine)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    timings = {}
    t = time.perf_counter()
    runs = [load_run(p) for p in run_dirs]
    for i, r in enumerate(runs):
        r.tag = r.name if len(runs) == 1 or len(r.name) <= 16 else f"R{i + 1}"
    timings["load runs"] = time.perf_counter() - t
    if cross_engine:
        t = time.perf_counter()
        cross = cross_engine_section(cross_engine, out, dpi=dpi)
        timings["cross-engine comparison"] = time.perf_counter() - t
    else:
        cross = []
    main = runs[0]
    t = time.perf_counter()
    if walk:
        try:
            main.walk = run_walk(main, n_walkers=n_walkers, seed=seed)
            wdir = out / "walk" / main.name.replace("/", "_")
            wdir.mkdir(parents=True, exist_ok=True)
            main.walk["msd"].to_csv(wdir / "msd.csv", index=False)
            main.walk["diff"].to_csv(wdir / "diffusivity.csv", index=False)
            main.walk["table"].to_csv(wdir / "diffusivity_by_flow_removal.csv", index=False)
            (wdir / "walk.json").write_text(json.dumps({k: main.walk[k] for k in ("c1", "c2", "how", "tau", "n_walkers")},
                                                       indent=1, default=float))
        except Exception as exc:  # noqa: BLE001
            main.walk = dict(error=f"{type(exc).__name__}: {exc}")
    else:
        main.walk = dict(error="disabled (--no-walk)")
    timings["random walk"] = time.perf_counter() - t
    t = time.perf_counter()
    main.chains = chain_analysis(main) if forces else dict(error="disabled (--no-forces)")
    timings["force network"] = time.perf_counter() - t
    t = time.perf_counter()
    main.events = events_analysis(main) if events else dict(error="disabled (--no-events)")
    timings["events"] = time.perf_counter() - t
    t = time.perf_counter()
    only = figures
    figures = build_figures(runs, out, only=only, dpi=dpi)
    timings["figures"] = time.perf_counter() - t
    t = time.perf_counter()
    numbers = numbers_table(runs, figures)
    numbers.to_csv(out / "numbers.csv", index=False)
    timings["numbers"] = time.perf_counter() - t
    report = write_markdown(out, runs, figures, numbers, timings, cross=cross)
    return dict(report=str(report), numbers=str(out / "numbers.csv"), figures=figures,
                missing=[f["label"] for f in figures if f["status"] == "placeholder"], cross_engine=cross)


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add the `report` sub-command to an argparse subparsers object."""
    p = subparsers.add_parser("report", help="the paper's figures and numbers beside the simulated ones (Markdown)",
                              description=__doc__.splitlines()[0])
    p.add_argument("runs", nargs="+", metavar="RUN_DIR",
                   help="run directories with analysis/ (the first is the main run; the rest feed the multi-run figures)")
    p.add_argument("--out", required=True, metavar="DIR", help="output directory (report.md, figures/, numbers.csv)")
    p.add_argument("--walkers", type=int, default=40_000, help="random-walk walkers (default 40000)")
    p.add_argument("--no-walk", action="store_true", help="skip the random walk (Figs. 11, 12, 16, 18 without it)")
    p.add_argument("--no-forces", action="store_true", help="skip the contact-force analysis (Figs. 13, 15 chain angle)")
    p.add_argument("--no-events", action="store_true", help="skip the vortex census and Lévy tail fits (table rows)")
    p.add_argument("--seed", type=int, default=0, help="random seed (walk, bootstraps)")
    p.add_argument("--figures", nargs="+", metavar="LABEL", help="draw only these figures (paper labels or numbers, "
                   "e.g. VvsR 5 levy); the numbers table is always complete")
    p.add_argument("--dpi", type=int, default=110, help="PNG resolution (default 110)")
    p.add_argument("--cross-engine", nargs=2, action="append", default=[], metavar=("LAMMPS_RUN_DIR", "LIGGGHTS_RUN_DIR"),
                   help="a run and its LIGGGHTS twin (same scene), both analysed: the section 'Second engine: LAMMPS "
                        "vs LIGGGHTS' compares v_θ(r), D_rr(r), D_θθ(r) bin by bin and the engines' throughput "
                        "(repeatable)")
    p.set_defaults(func=run_report)
    return p


def run_report(args) -> int:
    """Entry point of `couette report`; returns 0 (missing optional figures are reported, not errors)."""
    if args.walkers < 100:
        raise ValueError(f"--walkers must be >= 100, got {args.walkers}")
    res = build_report(args.runs, args.out, n_walkers=args.walkers, walk=not args.no_walk, forces=not args.no_forces,
                       events=not args.no_events, seed=args.seed, figures=args.figures, dpi=args.dpi,
                       cross_engine=args.cross_engine)
    n = sum(f["status"] != "skipped" for f in res["figures"])
    print(f"couette report: {n - len(res['missing'])}/{n} figures drawn"
          + (f" (placeholders: {', '.join(res['missing'])})" if res["missing"] else "")
          + (f"; cross-engine: {sum(r.get('kind') != 'ensemble' for r in res['cross_engine'])} pair(s)"
             + "".join(f", seed ensemble of {len(r['pairs'])}" for r in res["cross_engine"] if r.get("kind") == "ensemble")
             if res["cross_engine"] else "")
          + f"; {res['report']}, {res['numbers']}")
    return 0
