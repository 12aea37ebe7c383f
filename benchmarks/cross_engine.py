"""Cross-validation: the same scene on LAMMPS and on LIGGGHTS, v_theta(r), D_rr(r), D_tt(r) side by side.

    python benchmarks/cross_engine.py --out /tmp/xeng               # the mid scene (default), both engines
    python benchmarks/cross_engine.py --scene small --out /tmp/xs   # the small preset (~30 CPU-min per engine)
    python benchmarks/cross_engine.py --out /tmp/xeng --analyze-only  # re-analyse finished runs
    python benchmarks/cross_engine.py --out /tmp/xeng2 --seed 777     # a second seed, then
    python benchmarks/cross_engine.py --out /tmp/xeng --analyze-only --scatter /tmp/xeng2 [/tmp/xeng3 ...]
        # same-engine seed-to-seed differences next to the cross-engine ones, and the seed ensembles compared

Each engine renders the same engine-neutral scene (inputs.scene) with the same material, runs
prepare -> shear -> produce on one rank (both engines at once with --jobs 2), and is analysed by
`couette analyze --config run.yaml`. The two runs are statistically independent (each engine packs
its own grains from the same seed), so agreement means |a - b| <= k sigma_comb with
sigma_comb = sqrt(sigma_a^2 + sigma_b^2): for v_theta sigma is the standard error over grains, for
D the bootstrap-over-grains 95% interval's half-width / 1.96. Printed: both profiles, the
differences in units of sigma_comb, the fraction within 2 sigma, and each engine's throughput
(atom-steps per second of its stages' loops, from the logs); cross_engine.png draws them. The comparison
itself (loading, z per bin, summary, throughput, the figure) is postproc.cross_engine, which
`couette report --cross-engine` uses too. Nothing is asserted; timings depend on the machine and on
what else runs on it.

Measured 2026-12-13, small preset with pair granular and kn 1e4 (the preset then; it now runs gran/hooke/history
with kn 5000: add `--set contact.pair_style=granular --set contact.kn=10000.0` to repeat this) (3,192 grains, dt = t_c/10, shear 0.5-0.6 revolutions, 120 paper s of
production), 1 rank per engine, 8 seeds (2004, 777, 31, 4242, 99, 5, 6, 7), each run as
  python benchmarks/cross_engine.py --scene small --out /tmp/xs_sN --seed N \
      --set protocol.shear_revolutions=0.5 --set protocol.max_shear_revolutions=0.5
and compared with --analyze-only --scatter (16 r bins of 1 d):
- one pair at a time does not test the engines: a LAMMPS run and its LIGGGHTS twin have 2-15 (mean 7.6) of 16
  v_θ bins within 2σ of the within-run errors, and two LAMMPS runs of different seeds 1-16 (mean 8.6): each
  seed's packing relaxes to its own pressure under shear (P = 19-45 in production), which moves v_θ and D;
- the seed ensembles agree: v_θ 15/16 bins within 2σ (max |z| 2.02, mean z² 0.74), D_rr 16/16 (1.48, 0.48),
  D_θθ 16/16 (1.02, 0.40), σ the error of the mean over the 8 seeds. At the wheel v_θ = 0.1925 ± 0.0026 d/s
  (LAMMPS) and 0.1864 ± 0.0044 (LIGGGHTS); with 5 seeds that bin had been at z = -3.0;
- throughput, loop atom-steps per second over all 8 runs: LAMMPS 2.95 M, LIGGGHTS 3.51 M (1.19x), one rank
  each, two runs sharing the 2 cores.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd

from postproc import cross_engine as xe
from postproc.cross_engine import ENGINES, QUANTITIES, throughput
# mid: between tiny (R_i = 8, 610 atoms) and small (R_i = 20, 3500 atoms): ~1000 atoms, 60 paper s of production,
# at area fraction 0.82, where this cell stays jammed under shear (P ~ 70-80, I ~ 0.017 on both engines). At the
# presets' 0.80 it unjams now and then (torque and pressure swing 10-100x, I at the steady verdict 0.07-0.3 on
# both engines, so the I <= 0.1 guard trips at random): run that with
#   --set grains.area_fraction=0.80 --set drive.max_inertial_number=0.5, and compare seeds with --scatter.
MID = {
    "name": "mid",
    "geometry": {"wheel_radius": 10.0, "ring_radius": 18.0},
    "grains": {"area_fraction": 0.82},
    # mid's numbers above were measured with pair granular at kn 1e4 (small's contact until 2026-12-14): kept
    "contact": {"pair_style": "granular", "kn": 10000.0},
    "protocol": {"grow_steps": 20000, "relax_steps": 10000, "shear_revolutions": 0.3, "steady_chunk_revolutions": 0.05,
                 "steady_tolerance": 0.15, "max_shear_revolutions": 1.5, "production_s": 60.0},
    "run": {"ranks": 1},
}
SCENES = {"mid": ("small", MID), "small": ("small", {"run": {"ranks": 1}}), "tiny": ("tiny", {})}


def scene_for(name: str, engine: str, seed: int | None = None, sets: list[str] | None = None):
    from inputs.scene import Scene, load_config, parse_set

    preset, over = SCENES[name]
    over = json.loads(json.dumps(over))
    for section, values in parse_set(sets).items():
        over.setdefault(section, {}).update(values)
    over.setdefault("run", {})["engine"] = engine
    if seed is not None:
        over.setdefault("protocol", {})["seed"] = seed
    return Scene(load_config(preset, overrides=over))


STAGE_DONE = {"prepare": "prepared.restart", "shear": "steady.restart", "produce": "produced.restart"}


def run_engine(name: str, engine: str, out: str, reuse: bool = False, seed: int | None = None,
               sets: list[str] | None = None) -> dict:
    """Render and run one engine's three stages; returns timings (wall s, steps, atom-steps/s per stage).
    reuse: keep stages whose output restart exists (their numbers are read back from their logs)."""
    from inputs import liggghts
    from inputs.cli import run_checked_stage
    from inputs.engine import run_stage
    from inputs.render import write_run_dir

    scene = scene_for(name, engine, seed, sets)
    run_dir = Path(out) / engine
    if not (reuse and (run_dir / "scene.json").exists()):
        write_run_dir(scene, run_dir, force=True)
    stages = {}
    t0 = time.perf_counter()
    for stage in ("prepare", "shear", "produce"):
        if reuse and (run_dir / STAGE_DONE[stage]).exists():
            stages[stage] = stage_from_log(run_dir, stage)
            print(f"cross_engine: {engine} {stage} reused", flush=True)
            continue
        if engine == "liggghts" and stage == "produce":
            # the checks run_checked_stage applies to produce, and the partial -> complete rename
            res = run_stage(run_dir, stage, expect_steps=scene.production_steps, expect_atoms=scene.n_atoms,
                            echo=False, engine=engine)
            liggghts.finish_produce(run_dir)
            rec = {"wall_s": res.wall_s, "steps": res.steps, "atoms": res.atoms, "atom_steps_per_s": res.atom_steps_per_s}
        else:
            rec = run_checked_stage(scene, run_dir, stage, echo=False)
            rec.pop("result", None)
        stages[stage] = {k: rec[k] for k in ("wall_s", "steps", "atoms", "atom_steps_per_s")}
        if stage == "shear":
            stages[stage].update(pressure=rec["pressure"], revolutions=rec["revolutions"],
                                 inertial_number_wheel=rec["inertial_number_wheel"])
        print(f"cross_engine: {engine} {stage} done in {rec['wall_s']:.0f} s", flush=True)
    record = {"engine": engine, "scene": scene.summary(), "stages": stages,
              "total": throughput(run_dir), "wall_s": time.perf_counter() - t0}
    (run_dir / "cross_engine.json").write_text(json.dumps(record, indent=2, default=float) + "\n")
    return record


def stage_from_log(run_dir: Path, stage: str) -> dict:
    """A finished stage's steps, atoms and loop throughput (and the shear verdict) from its log."""
    from inputs.engine import steady_state

    text = (run_dir / f"log.{stage}.lammps").read_text(errors="replace")
    t = throughput(run_dir, (stage,))
    rec = {"wall_s": None, "steps": t["steps"], "atoms": t["n_atoms"], "atom_steps_per_s": t["atom_steps_per_s"]}
    if stage == "shear":
        verdict = steady_state(text)
        scene = json.loads((run_dir / "scene.json").read_text())
        c = scene["config"]
        if "pressure" not in verdict:  # not steady by the cap: the last torque-file row's pressure
            rows = [ln.split() for ln in (run_dir / "torque_shear.dat").read_text().splitlines() if not ln.startswith("#")]
            verdict["pressure"] = float(rows[-1][2])
        rec.update(pressure=verdict["pressure"], revolutions=verdict["step"] / scene["derived"]["wheel_period"] * scene["derived"]["dt"],
                   inertial_number_wheel=c["drive"]["wheel_speed"] * (c["grains"]["density"] / verdict["pressure"]) ** 0.5)
    return rec


def analyze(run_dir: Path, n_boot: int) -> tuple[pd.DataFrame, pd.DataFrame]:
    from postproc.cli import main

    out = run_dir / "analysis"
    rc = main(["analyze", "--config", str(run_dir / "run.yaml"), "--n-boot", str(n_boot), "--out", str(out)])
    if rc != 0:
        raise RuntimeError(f"couette analyze failed on {run_dir}")
    return pd.read_csv(out / "profile.csv"), pd.read_csv(out / "diffusivity.csv")


def compare(out: Path, n_boot: int) -> dict:
    """Analyse both engines' runs in OUT/lammps, OUT/liggghts; OUT/cross_engine.csv (postproc.cross_engine.compare)
    and cross_engine.png; returns {table, summary}."""
    for e in ENGINES:
        analyze(out / e, n_boot)
    # errors: per bin the larger of over-grains and 3-time-block errors (over grains alone miss time correlation)
    table = xe.compare(xe.load(out / "lammps", time_blocks=3), xe.load(out / "liggghts", time_blocks=3))
    table.to_csv(out / "cross_engine.csv", index=False)
    try:
        import matplotlib.pyplot as plt

        fig = xe.figure(table)
        fig.savefig(out / "cross_engine.png", dpi=110)
        plt.close(fig)
    except Exception as exc:  # noqa: BLE001 - the printed tables are the benchmark's output
        print(f"cross_engine: no figure ({type(exc).__name__}: {exc})")
    return {"table": table, "summary": xe.summary(table)}


def _print(out: Path, result: dict) -> None:
    t = result["table"]
    print("\n r (d) | v_theta (d/s) LAMMPS      LIGGGHTS         z | D_rr (d^2/s) LAMMPS        LIGGGHTS           z "
          "| D_tt (d^2/s) LAMMPS        LIGGGHTS           z")
    for _, r in t.iterrows():
        print(f" {r.r_lo:4.1f}  | {r.v_lammps:.4f} +- {r.v_err_lammps:.4f}  {r.v_liggghts:.4f} +- {r.v_err_liggghts:.4f} "
              f"{r.v_z:+5.2f} | {r.Drr_lammps:.2e} +- {r.Drr_err_lammps:.1e}  {r.Drr_liggghts:.2e} +- {r.Drr_err_liggghts:.1e} "
              f"{r.Drr_z:+5.2f} | {r.Dtt_lammps:.2e} +- {r.Dtt_err_lammps:.1e}  {r.Dtt_liggghts:.2e} +- "
              f"{r.Dtt_err_liggghts:.1e} {r.Dtt_z:+5.2f}")
    print("\n z = (LIGGGHTS - LAMMPS) / sqrt(sigma_LAMMPS^2 + sigma_LIGGGHTS^2)")
    for q, s in result["summary"].items():
        print(f" {q:4s}: {s['within_1sigma']}/{s['bins']} bins within 1 sigma, {s['within_2sigma']}/{s['bins']} within 2 sigma, "
              f"max |z| = {s['max_abs_z']:.2f}, mean z^2 = {s['mean_z2']:.2f}")
    print("\n throughput (loop atom-steps/s from the engines' 'Loop time' lines, 1 rank each):")
    for e in ENGINES:
        run_dir = out / e
        tot = throughput(run_dir)
        st = {s: stage_from_log(run_dir, s) for s in ("prepare", "shear", "produce")}
        print(f" {e:9s}: {tot['atom_steps_per_s'] / 1e6:.2f} M overall ("
              + ", ".join(f"{k} {v['atom_steps_per_s'] / 1e6:.2f} M" for k, v in st.items())
              + f"); {tot['loop_s']:.0f} s of loops, {tot['n_atoms']} atoms; steady after "
              f"{st['shear']['revolutions']:.3f} rev, P = {st['shear']['pressure']:.4g}, I = {st['shear']['inertial_number_wheel']:.3g}")


def load(run_dir: Path, n_boot: int) -> pd.DataFrame:
    """v, D_rr, D_tt and their 1-sigma errors per r bin of one run (analysed once, then read back; bins with a
    missing value dropped)."""
    if not (run_dir / "analysis" / "diffusivity.csv").exists():
        analyze(run_dir, n_boot)
    return xe.load(run_dir).dropna()


def scatter_report(out: Path, others: list, n_boot: int) -> dict:
    """Seeds of the same scene in OUT and OTHERS (each with lammps/ and liggghts/): the same-engine seed-to-seed
    z next to the cross-engine z of each pair, then the engines' seed ensembles compared
    (postproc.cross_engine.compare_ensembles: mean over seeds, error of the mean from the run-to-run scatter)."""
    dirs = [out] + [Path(o) for o in others]
    runs = {(e, i): load(d / e, n_boot) for e in ENGINES for i, d in enumerate(dirs)}
    report = {}
    for e in ENGINES:
        for i in range(1, len(dirs)):
            report[f"{e} {dirs[0].name} vs {e} {dirs[i].name} (same engine, other seed)"] = xe.summary(
                xe.compare(runs[e, 0], runs[e, i], names=("a", "b")))
    for i, d in enumerate(dirs):
        report[f"lammps {d.name} vs liggghts {d.name} (cross engine)"] = xe.summary(xe.compare(runs["lammps", i],
                                                                                                runs["liggghts", i]))
    ens = xe.compare_ensembles([(d / "lammps", d / "liggghts") for d in dirs])
    report[f"ensemble of {len(dirs)} seeds, lammps vs liggghts (errors of the mean over seeds)"] = ens["summary"]
    print("\n run-to-run scatter: z = difference / combined within-run error, per pair of runs")
    for name, summ in report.items():
        print(f" {name}:")
        for q, v in summ.items():
            print(f"   {q:4s}: {v['within_2sigma']}/{v['bins']} bins within 2 sigma, max |z| = {v['max_abs_z']:.2f}, "
                  f"mean z^2 = {v['mean_z2']:.2f}")
    t = ens["table"]
    print(f"\n seed ensembles (mean of {len(dirs)} seeds; error of the mean from their scatter), seeds {ens['seeds']}")
    print(" r (d) | v_theta LAMMPS      LIGGGHTS           z | D_rr LAMMPS          LIGGGHTS              z "
          "| D_tt LAMMPS          LIGGGHTS              z")
    for _, r in t.iterrows():
        print(f" {r.r_lo:4.1f}  | {r.v_lammps:.4f}+-{r.v_err_lammps:.4f} {r.v_liggghts:.4f}+-{r.v_err_liggghts:.4f} {r.v_z:+5.2f} "
              f"| {r.Drr_lammps:.2e}+-{r.Drr_err_lammps:.1e} {r.Drr_liggghts:.2e}+-{r.Drr_err_liggghts:.1e} {r.Drr_z:+5.2f} "
              f"| {r.Dtt_lammps:.2e}+-{r.Dtt_err_lammps:.1e} {r.Dtt_liggghts:.2e}+-{r.Dtt_err_liggghts:.1e} {r.Dtt_z:+5.2f}")
    sp = ens["throughput"]
    print(" throughput over all runs: " + ", ".join(f"{e} {sp[e]['atom_steps_per_s'] / 1e6:.2f} M atom-steps/s" for e in ENGINES)
          + f"; LIGGGHTS/LAMMPS = {sp['liggghts']['atom_steps_per_s'] / sp['lammps']['atom_steps_per_s']:.2f}")
    t.to_csv(out / "cross_engine_ensemble.csv", index=False)
    try:
        import matplotlib.pyplot as plt

        fig = xe.figure(t, title=f"seed ensembles ({len(dirs)} runs per engine): error bars 1σ of the mean over seeds")
        fig.savefig(out / "cross_engine_ensemble.png", dpi=110)
        plt.close(fig)
    except Exception as exc:  # noqa: BLE001 - the printed tables are the benchmark's output
        print(f"cross_engine: no ensemble figure ({type(exc).__name__}: {exc})")
    return report


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scene", choices=sorted(SCENES), default="mid")
    p.add_argument("--out", required=True)
    p.add_argument("--jobs", type=int, choices=(1, 2), default=2, help="run the two engines at once (2) or one after the other")
    p.add_argument("--n-boot", type=int, default=200)
    p.add_argument("--analyze-only", action="store_true", help="compare finished runs in --out")
    p.add_argument("--seed", type=int, help="protocol.seed for both engines (default: the scene's); a second seed "
                   "run gives the same-engine, run-to-run scatter to compare the cross-engine differences with")
    p.add_argument("--scatter", nargs="+", metavar="DIR2", help="finished --out directories of other seeds: same-engine "
                   "seed-to-seed differences beside the cross-engine ones, and the engines' seed ensembles compared")
    p.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="override a scene value on both engines (repeatable), e.g. grains.area_fraction=0.82")
    p.add_argument("--reuse", action="store_true", help="keep stages already finished in --out")
    p.add_argument("--engines", nargs="+", choices=ENGINES, default=list(ENGINES), help="engines to run (default both)")
    args = p.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if not args.analyze_only:
        with ProcessPoolExecutor(max_workers=args.jobs) as pool:
            futures = [pool.submit(run_engine, args.scene, e, str(out), args.reuse, args.seed, args.set) for e in args.engines]
            for f in futures:
                f.result()
    if set(args.engines) != set(ENGINES):  # one engine: its analysis is the product, there is nothing to compare
        for e in args.engines:
            analyze(out / e, args.n_boot)
            print(f"cross_engine: {e} analysed in {out / e / 'analysis'}")
        return 0
    result = compare(out, args.n_boot)
    (out / "cross_engine_summary.json").write_text(json.dumps(result["summary"], indent=2) + "\n")
    _print(out, result)
    if args.scatter:
        report = scatter_report(out, args.scatter, args.n_boot)
        (out / "cross_engine_scatter.json").write_text(json.dumps(report, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
