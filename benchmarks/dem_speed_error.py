"""Speed against error for the DEM choices (issue 8): each variant of the scene runs the whole
pipeline (prepare, shear to steady, produce, analyze) and is compared with a converged reference.

  python benchmarks/dem_speed_error.py [--preset tiny|small] [--only NAME ...] [--out DIR]

Errors: rms over bins 0-5 d of (v_θ - v_ref)/v_ref and of (D_rr - D_ref)/D_ref, beside the
reference's own statistical noise (rms of its standard error / value, ×√2 for a difference of two
independent runs). CPU time = Σ stages wall time × ranks. Prints a markdown table, writes
table.csv and speed_error.png. Never asserts on time: a benchmark, not a test.
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from inputs.cli import run_checked_stage
from inputs.render import STAGES, write_run_dir
from inputs.scene import Scene, load_config

# name -> (overrides, what it varies); the reference is t_c/50 with everything else at the preset's values
VARIANTS = {
    "reference dt=t_c/50": ({"time": {"dt_over_tc": 0.02}}, "time step (reference)"),
    "dt=t_c/10": ({"time": {"dt_over_tc": 0.1}}, "time step"),
    "dt=t_c/20 (preset)": ({}, "time step"),
    "dt=t_c/100": ({"time": {"dt_over_tc": 0.01}}, "time step"),
    "kn/4": ({"contact": {"kn": 2500.0}}, "stiffness"),
    "kn*4": ({"contact": {"kn": 40000.0}}, "stiffness"),
    "classic gran/hooke/history": ({"contact": {"pair_style": "classic"}}, "contact model"),
    "hertz": ({"contact": {"model": "hertz", "kn": 200000.0}}, "contact model"),
    "wheel speed /2": ({"drive": {"wheel_speed": 0.075}}, "wheel speed (inertial number)"),
    "wheel speed *2": ({"drive": {"wheel_speed": 0.3}}, "wheel speed (inertial number)"),
    "base friction 0.2": ({"contact": {"base_friction": 0.2, "gravity": 0.02}}, "physics off by default"),
    "rolling resistance 0.1": ({"contact": {"rolling_friction": 0.1}}, "physics off by default"),
    "2 MPI ranks": ({"run": {"ranks": 2}}, "MPI ranks"),
}
REFERENCE = "reference dt=t_c/50"


def run_variant(preset: str, name: str, overrides: dict, out: Path) -> dict:
    run = out / name.replace(" ", "_").replace("/", "_")
    if not (run / "analysis" / "diffusivity.csv").exists():
        scene = Scene(load_config(preset, overrides=overrides))
        write_run_dir(scene, run, force=True)
        for stage in STAGES:
            record = run_checked_stage(scene, run, stage, ranks=scene.config["run"]["ranks"], echo=False)
            record.pop("result")
            (run / f"timing.{stage}.json").write_text(json.dumps(record))
        subprocess.run([sys.executable, "-m", "postproc.cli", "analyze", "--config", str(run / "run.yaml"),
                        "--out", str(run / "analysis")], check=True, capture_output=True)
    timing = [json.loads((run / f"timing.{s}.json").read_text()) for s in STAGES]
    shear = timing[1]
    return {"run": run, "cpu_s": sum(t["wall_s"] * t["ranks"] for t in timing),
            "atom_steps_per_s": timing[2]["atom_steps_per_s"], "inertial_number": shear.get("inertial_number_wheel"),
            "pressure": shear.get("pressure"),
            "profile": pd.read_csv(run / "analysis" / "profile.csv"),
            "diffusivity": pd.read_csv(run / "analysis" / "diffusivity.csv")}


def _rel_err(a: pd.DataFrame, ref: pd.DataFrame, col: str, bins=range(6)) -> float:
    a = a.set_index("r_lo")[col]
    b = ref.set_index("r_lo")[col]
    idx = [float(r) for r in bins if float(r) in a.index and float(r) in b.index]
    return float(np.sqrt(np.nanmean(((a[idx] - b[idx]) / b[idx]) ** 2)))


def _noise(ref: dict, bins=range(6)) -> tuple[float, float]:
    p = ref["profile"].set_index("r_lo")
    d = ref["diffusivity"].set_index("r_lo")
    idx = [float(r) for r in bins]
    nv = np.sqrt(np.nanmean((p.loc[idx, "v_theta_err"] / p.loc[idx, "v_theta"]) ** 2))
    sd = (d.loc[idx, "D_rr_hi"] - d.loc[idx, "D_rr_lo"]) / (2 * 1.96)  # 95% CI -> standard error
    nd = np.sqrt(np.nanmean((sd / d.loc[idx, "D_rr"]) ** 2))
    return float(np.sqrt(2) * nv), float(np.sqrt(2) * nd)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="tiny", choices=["tiny", "small"])
    ap.add_argument("--only", nargs="*", help="run only these variants (the reference always runs)")
    ap.add_argument("--out", default="benchmarks/out/dem")
    args = ap.parse_args(argv)
    out = Path(args.out) / args.preset
    out.mkdir(parents=True, exist_ok=True)
    names = [REFERENCE] + [n for n in VARIANTS if n != REFERENCE and (not args.only or n in args.only)]
    results = {}
    for name in names:
        print(f"running {name} ...", flush=True)
        results[name] = run_variant(args.preset, name, VARIANTS[name][0], out)
    ref = results[REFERENCE]
    noise_v, noise_d = _noise(ref)
    rows = []
    for name, res in results.items():
        rows.append({"variant": name, "varies": VARIANTS[name][1], "cpu_s": res["cpu_s"],
                     "speedup_vs_ref": ref["cpu_s"] / res["cpu_s"],
                     "M_atom_steps_per_s": (res["atom_steps_per_s"] or 0) / 1e6,
                     "I_wheel": res["inertial_number"], "P": res["pressure"],
                     "err_v": _rel_err(res["profile"], ref["profile"], "v_theta"),
                     "err_D_rr": _rel_err(res["diffusivity"], ref["diffusivity"], "D_rr"),
                     "noise_v": noise_v, "noise_D_rr": noise_d})
    table = pd.DataFrame(rows)
    table["v_within_noise"] = table.err_v <= table.noise_v
    table["D_within_noise"] = table.err_D_rr <= table.noise_D_rr
    table.to_csv(out / "table.csv", index=False)
    print(table.to_markdown(index=False, floatfmt=".3g"))
    ok = table[(table.variant != REFERENCE) & table.v_within_noise & table.D_within_noise & table.varies.str.startswith("time step")]
    if len(ok):
        best = ok.sort_values("cpu_s").iloc[0]
        print(f"\ncheapest time step within the noise: {best.variant} ({best.cpu_s:.1f} CPU s, {best.speedup_vs_ref:.2f}x the reference)")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
    for a, col, noise, label in ((ax[0], "err_v", noise_v, "v_θ(r)"), (ax[1], "err_D_rr", noise_d, "D_rr(r)")):
        sub = table[table.variant != REFERENCE]
        for _, row in sub.iterrows():
            a.scatter(row.cpu_s, row[col], s=30)
            a.annotate(row.variant, (row.cpu_s, row[col]), fontsize=7, xytext=(3, 3), textcoords="offset points")
        a.axhline(noise, color="k", ls="--", lw=1, label="statistical noise (√2 σ/value)")
        a.set_xscale("log"); a.set_yscale("log")
        a.set_xlabel("CPU time (s)"); a.set_ylabel(f"rms relative error of {label}, r < 6 d")
        a.legend(fontsize=8)
    fig.suptitle(f"DEM choices: speed against error ({args.preset} preset, reference {REFERENCE})")
    fig.tight_layout()
    fig.savefig(out / "speed_error.png", dpi=130)
    print(f"\ntable: {out / 'table.csv'}; plot: {out / 'speed_error.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
