"""report.md: the runs, missing figures, the numbers table, one section per figure, cross-engine, timings."""
from __future__ import annotations

import re
import time
from pathlib import Path

import numpy as np
import pandas as pd

from ..figures import FIGURES
from ..provenance import code_commit
from .numbers import NUMBERS_COLUMNS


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


def _cross_engine_markdown(records: list) -> list:
    """Lines of the report's "Second engine: LAMMPS vs LIGGGHTS" section."""
    from .. import run_bins, run_scenes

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
            L += ["**The two scenes differ** beyond run.engine and run.ranks: "
                  + ", ".join(f"`{k}`" for k in rec["scene_differences"]) + ".", ""]
        L += ["| quantity | units | bins | within 1σ | within 2σ | max \\|z\\| | mean z² |", "|---|---|---|---|---|---|---|"]
        for q, (label, units, _) in run_bins.QUANTITIES.items():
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
            L.append(f"| {run_scenes.ENGINE_LABELS[eng]} | `{run}` | {_fmt(ranks)} | {_fmt(t['n_atoms'] or None)} | "
                     f"{_fmt(t['steps'] or None)} | {_fmt(t['loop_s'] or None)} | {mega(rate)} | {mega(per_rank[eng])} |")
        if per_rank["lammps"] and per_rank["liggghts"]:
            L += ["", f"LIGGGHTS runs at {per_rank['liggghts'] / per_rank['lammps']:.2f}× LAMMPS's atom-steps/s per rank."]
        missing = [run_scenes.ENGINE_LABELS[e] for e in ("lammps", "liggghts") if not rec["throughput"][e]["stages"]]
        if missing:
            L += ["", f"No log.*.lammps in the {' and '.join(missing)} run: throughput not measured."]
        if rec.get("error"):
            L += ["", f"**Placeholder**: {rec['error']}"]
        L += ["", f"![cross-engine {rec['name']}]({rec['file']})", ""]
    return L


def _ensemble_markdown(rec: dict, z2, mega) -> list:
    """Lines of the seed-ensemble subsection (postproc.cross_engine.compare_ensembles)."""
    from .. import run_bins, run_scenes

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
    for q, (label, units, _) in run_bins.QUANTITIES.items():
        s = rec["summary"][q]
        same = " / ".join(f"{run_scenes.ENGINE_LABELS[e]} {rec['same_engine'][e][q]['within_2sigma']}/{rec['same_engine'][e][q]['bins']}"
                          for e in run_scenes.ENGINES)
        L.append(f"| {label} | {units} | {s['bins']} | {s['within_1sigma']} | {s['within_2sigma']} | "
                 f"{z2(s['max_abs_z'])} | {z2(s['mean_z2'])} | {same} |")
    t = rec["throughput"]
    rate = {e: t[e]["atom_steps_per_s"] for e in run_scenes.ENGINES}
    L += ["", "Throughput over all runs: " + ", ".join(
        f"{run_scenes.ENGINE_LABELS[e]} {mega(rate[e])} M atom-steps/s ({t[e]['runs']} runs, {_fmt(t[e]['loop_s'] or None)} s "
        f"of loops, {_fmt(t[e]['ranks'])} rank(s))" for e in run_scenes.ENGINES)
        + (f"; LIGGGHTS/LAMMPS = {rate['liggghts'] / rate['lammps']:.2f}." if rate["lammps"] and rate["liggghts"] else "."),
        "", f"![cross-engine seed ensembles]({rec['file']})", ""]
    return L


def _figures_markdown(figures: list) -> list:
    """Lines of the "Figures" section: per drawn figure its heading, its description (the figure function's
    docstring before "Parameters") or placeholder note, and the image."""
    L = ["", "## Figures", ""]
    # the prose before a numpydoc "Parameters" section is the figure's description
    doc = {spec.name: re.split(r"\n\s*Parameters\n\s*-{3,}\n", spec.func.__doc__ or "")[0].strip()
           for spec in FIGURES}
    skipped = [f for f in figures if f["status"] == "skipped"]
    if skipped:
        L += ["Not drawn this time (not requested with --figures): "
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
    return L


def _removal(run) -> str:
    """The run's flow removal, with the bin width of the profile "current" removal interpolated (analysis.json)."""
    w = run.analysis.get("flow_bin_width")
    return f"{run.flow_removal} ({float(w):g} d bins)" if run.flow_removal == "current" and w else run.flow_removal


def write_markdown(out: Path, runs: list, figures: list, numbers: pd.DataFrame, timings: dict,
                   cross: list | None = None, fidelity: str = "") -> Path:
    """Write out/report.md: runs, missing figures and notes, the numbers table, the figures and the timings.

    Parameters
    ----------
    out : Path
        The report directory.
    runs : list of RunData
        The runs; the first is the main run.
    figures : list of dict
        The figure records of build_figures.
    numbers : pandas.DataFrame
        The table of numbers_table (NUMBERS_COLUMNS).
    timings : dict
        {step: wall seconds} of the report's steps.
    cross : list of dict, optional
        The records of cross_engine_section.
    fidelity : str
        The Markdown of the "Fidelity" section ("" for none).

    Returns
    -------
    Path
        The report.md written.
    """
    L = ["# couette: simulated dense granular shear vs Utter & Behringer, PRE 69, 031308 (2004)", ""]
    L.append(f"Generated {time.strftime('%Y-%m-%d %H:%M:%S')} by `couette report` (commit {code_commit() or 'unknown'}) "
             f"from {len(runs)} run(s). "
             "Units: r = R − R_i in mean grain diameters d from the wheel surface, t in seconds of the paper's clock, "
             "D in d²/s, γ̇ in 1/s, angles in degrees from r̂ toward θ̂ (the wheel's motion). "
             "Grey lines in the figures are the paper's fits; error bars and bands are 95% CIs.")
    L += ["", "## Runs", "", "| tag | run | path | f (mHz) | V0 (d/s) | 1/Δt (Hz) | frames | grains | flow removal | wall time (s) |",
          "|---|---|---|---|---|---|---|---|---|---|"]
    for r in runs:
        wall = sum(float(t.get("wall_s", 0)) for t in r.timing.values())
        L.append(f"| {r.tag or r.name} | {r.name}{' (main)' if r is runs[0] else ''} | `{r.path}` | {r.f_mhz:g} | {r.V0:.3g} | "
                 f"{1 / r.frame_dt:.3g} | {r.n_frames} | {r.n_grains} | {_removal(r)} | {wall:.0f} |")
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
    if fidelity:
        L += ["", fidelity.rstrip("\n")]
    L += _figures_markdown(figures)
    if cross:
        L += _cross_engine_markdown(cross)
    L += ["## Timings", "", "| step | s |", "|---|---|"] + [f"| {k} | {v:.2f} |" for k, v in timings.items()]
    path = out / "report.md"
    path.write_text("\n".join(L) + "\n")
    return path
