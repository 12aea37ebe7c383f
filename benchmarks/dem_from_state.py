"""Speed against error of the integration choices, from one sheared state of the small preset (issue 8).

  python benchmarks/dem_from_state.py --state RUN_DIR [--out DIR] [--jobs 2] [--only NAME ...]

RUN_DIR is a finished LAMMPS run (scene.json, system.data, steady.restart: e.g. a small-preset run of
`snakemake` or of benchmarks/cross_engine.py). Every variant renders the same scene with one change, starts
its production stage from RUN_DIR's steady.restart and runs the same paper-seconds of production, then
`couette analyze`. Starting from one state removes what dominates the scatter between whole runs (each
seed's packing relaxes to its own pressure under shear: P differs ~2x between seeds on the small
preset); the trajectories still decorrelate within a few collisions (the dynamics is chaotic), so each
variant is an independent sample of the dynamics of one state.

Errors: per r bin of 0-5 d, (x - x_ref) / x_ref for v_theta and D_rr, rms over the bins; the reference is
dt = t_c/50 on 1 rank. Noise: the reference again on 2 MPI ranks, which changes nothing but the order of
floating-point sums (and so, through chaos, the trajectory): its error is what no variant can be told
apart from. Also per variant: mean z^2 over those bins with z = (x - x_ref) / sqrt(s^2 + s_ref^2), s the
larger of the over-grains and 3-time-block errors (postproc.cross_engine.load); ~1 means "within noise".
CPU time = the produce loop's CPU seconds from LAMMPS's own accounting (benchmarks/dem_speed_error.py).

Prints a markdown table, writes table.csv and speed_error.png in --out. A benchmark, not a test.

Measured 2026-12-13 from the steady state of a small-preset LAMMPS run (3,192 grains, seed 2004, sheared
0.6 revolutions on 1 rank, P = 39), 120 paper s of production each, 2 cores (dt = t_c/100 was left out:
~2,000 CPU s):

| variant | CPU s | speed-up vs ref | err v_θ | err D_rr | mean z² v_θ | mean z² D_rr |
|---|---|---|---|---|---|---|
| reference dt=t_c/50 | 541 | 1.0x | 0 | 0 | 0 | 0 |
| reference on 2 ranks (noise) | 1025 | 0.5x | 0.115 | 0.125 | 0.38 | 0.82 |
| dt=t_c/10 (preset) | 112 | 4.8x | 0.134 | 0.389 | 1.50 | 1.99 |
| dt=t_c/20 | 223 | 2.4x | 0.127 | 0.295 | 0.57 | 1.35 |
| classic gran/hooke/history, t_c/10 | 48 | 11.3x | 0.224 | 0.150 | 3.83 | 1.04 |
| 2 MPI ranks, t_c/10 | 157 | 3.4x | 0.090 | 0.203 | 0.35 | 0.86 |

Read, per bin (relative to the reference, r = 0, 1, 2 d): on this state D_rr comes out higher in every
coarser run, t_c/10 +52/+52/+53% and (2 ranks) +36/+22/+24%, t_c/20 +16/+32/+43% (the second t_c/50 run:
+15/+16/+3%). A second state (the seed-777 run, `--no-noise --only "dt=t_c/10 (preset)" "dt=t_c/20"`) gives
the opposite sign: t_c/10 -35/-17/-12%, t_c/20 +29/-7/-16% (err D_rr 0.18 and 0.16, mean z^2 0.66 and 0.31,
reference 570 CPU s). So the first state's pattern was its reference run's own fluctuation: averaged over the
two states t_c/10 is +5/+10/+13% off, inside the +-30% per-bin noise of one 120 s production, and no time
step from t_c/50 to t_c/10 is told apart; the presets keep t_c/10. A bias below ~20% in D_rr is not excluded.
The classic pair style (11x cheaper than the reference, 2.3x cheaper than pair granular at the same dt) is
the outlier in v_θ (+6 to +30%, mean z^2 3.8; not traced: another code path, and a changed pair style may not
carry the restart's contact history); the presets keep pair granular.
"""
from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from dem_speed_error import run_dir_name  # noqa: E402
from inputs.cli import run_checked_stage  # noqa: E402
from inputs.render import write_run_dir  # noqa: E402
from inputs.scene import Scene  # noqa: E402
from postproc import cross_engine as xe  # noqa: E402

# name -> (section.key overrides of the state's scene, what it varies)
VARIANTS = {
    "reference dt=t_c/50": ({"time.dt_over_tc": 0.02}, "time step (reference)"),
    "reference on 2 ranks (noise)": ({"time.dt_over_tc": 0.02, "run.ranks": 2}, "noise: round-off only"),
    "dt=t_c/10 (preset)": ({"time.dt_over_tc": 0.1}, "time step"),
    "dt=t_c/20": ({"time.dt_over_tc": 0.05}, "time step"),
    "dt=t_c/100": ({"time.dt_over_tc": 0.01}, "time step"),
    "classic gran/hooke/history, t_c/10": ({"time.dt_over_tc": 0.1, "contact.pair_style": "classic"}, "contact code"),
    "2 MPI ranks, t_c/10": ({"time.dt_over_tc": 0.1, "run.ranks": 2}, "MPI ranks"),
}
REFERENCE, NOISE = "reference dt=t_c/50", "reference on 2 ranks (noise)"
BINS = [float(r) for r in range(6)]


def variant_scene(state: Path, overrides: dict) -> Scene:
    cfg = json.loads((state / "scene.json").read_text())["config"]
    for key, value in overrides.items():
        section, name = key.split(".")
        cfg[section][name] = value
    return Scene(cfg)


def run_variant(state: Path, name: str, overrides: dict, out: Path) -> Path:
    """Production of one variant from the state's steady.restart, analysed; returns its run directory."""
    run = out / run_dir_name(name)
    if (run / "analysis" / "diffusivity.csv").exists():
        return run
    scene = variant_scene(state, overrides)
    write_run_dir(scene, run, force=True)
    for f in ("steady.restart", "system.data"):
        shutil.copy2(state / f, run / f)
    rec = run_checked_stage(scene, run, "produce", ranks=scene.config["run"]["ranks"], echo=False)
    rec.pop("result")
    (run / "timing.produce.json").write_text(json.dumps(rec))
    subprocess.run([sys.executable, "-m", "postproc.cli", "analyze", "--config", str(run / "run.yaml"),
                    "--out", str(run / "analysis")], check=True, capture_output=True)
    return run


def produce_cpu_seconds(run: Path) -> float:
    """CPU seconds of the produce loop: 'Loop time' x procs x '% CPU use' (LAMMPS's own accounting)."""
    import re

    text = (run / "log.produce.lammps").read_text(errors="replace")
    return sum(float(m.group(1)) * int(m.group(2)) * float(m.group(3)) / 100.0 for m in re.finditer(
        r"Loop time of ([\d.eE+-]+) on (\d+) procs[^\n]*\n(?:[^\n]*\n){0,3}?([\d.]+)% CPU use", text))


def errors(tab: pd.DataFrame, ref: pd.DataFrame) -> dict:
    """rms relative difference and mean z^2 over BINS, for v_theta and D_rr."""
    out = {}
    for q in ("v", "Drr"):
        a, b = tab.loc[BINS, q].to_numpy(float), ref.loc[BINS, q].to_numpy(float)
        s = np.hypot(tab.loc[BINS, f"{q}_err"].to_numpy(float), ref.loc[BINS, f"{q}_err"].to_numpy(float))
        out[f"err_{q}"] = float(np.sqrt(np.nanmean(((a - b) / b) ** 2)))
        out[f"mean_z2_{q}"] = float(np.nanmean(((a - b) / s) ** 2))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--state", required=True, type=Path, help="a finished LAMMPS run directory with steady.restart")
    ap.add_argument("--out", type=Path, default=Path("benchmarks/out/dem_from_state"))
    ap.add_argument("--jobs", type=int, default=2, help="variants at once (default 2)")
    ap.add_argument("--only", nargs="*", help="only these variants (the reference and the noise always run)")
    ap.add_argument("--no-noise", action="store_true", help="skip the noise run (e.g. on a second state, where "
                    "the first state's noise is known)")
    args = ap.parse_args(argv)
    for f in ("scene.json", "system.data", "steady.restart"):
        if not (args.state / f).exists():
            raise SystemExit(f"--state {args.state}: no {f} (give a finished LAMMPS run directory)")
    names = [n for n in VARIANTS if not args.only or n in (REFERENCE, NOISE) or n in args.only]
    if args.no_noise:
        names.remove(NOISE)
    args.out.mkdir(parents=True, exist_ok=True)
    with ThreadPoolExecutor(max_workers=args.jobs) as pool:
        runs = dict(zip(names, pool.map(lambda n: run_variant(args.state, n, VARIANTS[n][0], args.out), names)))
    tabs = {n: xe.load(r, time_blocks=3) for n, r in runs.items()}
    rows = []
    for n, r in runs.items():
        t = json.loads((r / "timing.produce.json").read_text())
        rows.append({"variant": n, "varies": VARIANTS[n][1], "cpu_s": produce_cpu_seconds(r), "steps": t["steps"],
                     "ranks": t["ranks"], **errors(tabs[n], tabs[REFERENCE])})
    table = pd.DataFrame(rows)
    table["speedup_vs_ref"] = table.loc[table.variant == REFERENCE, "cpu_s"].iloc[0] / table["cpu_s"]
    noise = table.set_index("variant").loc[NOISE] if NOISE in runs else pd.Series({"err_v": np.nan, "err_Drr": np.nan})
    table["within_noise_v"] = table["err_v"] <= noise["err_v"]
    table["within_noise_Drr"] = table["err_Drr"] <= noise["err_Drr"]
    per_bin = pd.DataFrame({n: (tabs[n].loc[BINS, "Drr"] / tabs[REFERENCE].loc[BINS, "Drr"] - 1) for n in runs}).T
    per_bin.columns = [f"D_rr r={r:g}" for r in BINS]
    print("D_rr relative to the reference per r bin (d):\n" + per_bin.round(2).to_string() + "\n")
    table.to_csv(args.out / "table.csv", index=False)
    print(f"state: {args.state} (steady.restart); {len(runs)} productions of "
          f"{variant_scene(args.state, {}).config['protocol']['production_s']} paper s each\n")
    print("| variant | CPU s | speed-up vs ref | err v_θ | err D_rr | mean z² v_θ | mean z² D_rr |")
    print("|---|---|---|---|---|---|---|")
    for _, r in table.iterrows():
        print(f"| {r.variant} | {r.cpu_s:.0f} | {r.speedup_vs_ref:.1f}x | {r.err_v:.3f} | {r.err_Drr:.3f} | "
              f"{r.mean_z2_v:.2f} | {r.mean_z2_Drr:.2f} |")
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(1, 2, figsize=(11, 4.2), layout="constrained")
        for a, q, label in ((ax[0], "v", "v_θ"), (ax[1], "Drr", "D_rr")):
            rest = table[table.variant != REFERENCE]
            a.scatter(rest.cpu_s, rest[f"err_{q}"], color="tab:blue")
            for _, r in rest.iterrows():
                a.annotate(r.variant, (r.cpu_s, r[f"err_{q}"]), fontsize=7.5, xytext=(4, 3), textcoords="offset points")
            if np.isfinite(noise[f"err_{q}"]):
                a.axhline(noise[f"err_{q}"], color="tab:red", ls="--", label="noise (reference on 2 ranks)")
            a.set_xscale("log")
            a.set_xlabel("CPU s of the production (LAMMPS's accounting)")
            a.set_ylabel(f"rms relative error of {label}, r < 6 d")
            a.legend(fontsize=8)
        fig.suptitle(f"From one sheared state ({args.state.name}): error against the t_c/50 reference")
        fig.savefig(args.out / "speed_error.png", dpi=110)
    except Exception as exc:  # noqa: BLE001 - the printed table is the output
        print(f"no figure: {type(exc).__name__}: {exc}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
