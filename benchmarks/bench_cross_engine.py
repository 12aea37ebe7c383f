"""Cross-validation: the same scene on LAMMPS and on LIGGGHTS, v_theta(r), D_rr(r), D_tt(r) side by side.

    python benchmarks/bench_cross_engine.py --out /tmp/xeng               # the mid scene (default), both engines
    python benchmarks/bench_cross_engine.py --scene small --out /tmp/xs   # the small preset (~30 CPU-min per engine)
    python benchmarks/bench_cross_engine.py --out /tmp/xeng --analyze-only  # re-analyse finished runs
    python benchmarks/bench_cross_engine.py --out /tmp/xeng2 --seed 777     # a second seed, then
    python benchmarks/bench_cross_engine.py --out /tmp/xeng --analyze-only --scatter /tmp/xeng2 [/tmp/xeng3 ...]
        # same-engine seed-to-seed differences next to the cross-engine ones, and the seed ensembles compared

Each engine renders the same engine-neutral scene (inputs.scene) with the same material, runs
prepare -> shear -> produce on one rank (both engines at once with --jobs 2), and is analysed by
`couette analyze --config run.yaml`. The two runs are statistically independent (each engine packs
its own grains from the same seed), so agreement means |a - b| <= k sigma_comb with
sigma_comb = sqrt(sigma_a^2 + sigma_b^2): for v_theta sigma is the standard error over grains, for
D the bootstrap-over-grains 95% interval's half-width / 1.96. Printed: both profiles, the
differences in units of sigma_comb, the fraction within 2 sigma, and each engine's throughput
(atom-steps per second of its stages' loops, from the logs); cross_engine.png draws them. The comparison
itself (loading, z per bin, summary, throughput, the figure) is postproc.cross_engine and the modules it
uses (run_bins, bin_comparison, run_scenes, loop_throughput, figures.cross_engine), which
`couette report --cross-engine` uses too. Nothing is asserted; timings depend on the machine and on
what else runs on it.

Measured tables, with the commands that made them: benchmarks/results/bench_cross_engine.md.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import pandas as pd
from _harness import BENCH_SCENES, bench_scene, run_variant

from inputs.rundir import STAGES, RunDir
from postproc import bin_comparison, run_bins
from postproc import cross_engine as xe
from postproc.figures.cross_engine import engines_side_by_side
from postproc.loop_throughput import throughput
from postproc.run_scenes import ENGINES


def run_engine(name: str, engine: str, out: str, reuse: bool = False, seed: int | None = None,
               sets: list[str] | None = None) -> dict:
    """Render and run one engine's three stages in OUT/<engine> (harness.run_variant, not analysed); writes and
    returns its record: engine, scene summary, stage records, loop throughput, wall s. reuse: keep the stages
    already finished there."""
    scene = bench_scene(name, engine, seed, sets)
    run_dir = Path(out) / engine
    t0 = time.perf_counter()
    res = run_variant(scene, run_dir, analysis=False, reuse=reuse, engine=engine, seed=seed)
    if res["stopped"]:
        raise SystemExit(f"cross_engine: {engine}: stopped by a check: {res['stopped']}")
    record = {"engine": engine, "scene": scene.summary(), "stages": res["timing"],
              "total": throughput(run_dir), "wall_s": time.perf_counter() - t0}
    (run_dir / "cross_engine.json").write_text(json.dumps(record, indent=2, default=float) + "\n")
    print(f"cross_engine: {engine} done in {record['wall_s']:.0f} s", flush=True)
    return record


def analyze(run_dir: Path, n_boot: int) -> tuple[pd.DataFrame, pd.DataFrame]:
    from postproc.cli import main

    out = run_dir / "analysis"
    rc = main(["analyze", "--config", str(run_dir / "run.yaml"), "--n-boot", str(n_boot), "--out", str(out)])
    if rc != 0:
        raise RuntimeError(f"couette analyze failed on {run_dir}")
    return pd.read_csv(out / "profile.csv"), pd.read_csv(out / "diffusivity.csv")


def compare(out: Path, n_boot: int) -> dict:
    """Analyse both engines' runs in OUT/lammps, OUT/liggghts; OUT/cross_engine.csv (postproc.bin_comparison.compare)
    and cross_engine.png; returns {table, summary}."""
    for e in ENGINES:
        analyze(out / e, n_boot)
    # errors: per bin the larger of over-grains and 3-time-block errors (over grains alone miss time correlation)
    table = bin_comparison.compare(run_bins.load(out / "lammps", time_blocks=3), run_bins.load(out / "liggghts", time_blocks=3))
    table.to_csv(out / "cross_engine.csv", index=False)
    try:
        import matplotlib.pyplot as plt

        fig = engines_side_by_side(table)
        fig.savefig(out / "cross_engine.png", dpi=110)
        plt.close(fig)
    except Exception as exc:  # noqa: BLE001 - the printed tables are the benchmark's output
        print(f"cross_engine: no figure ({type(exc).__name__}: {exc})")
    return {"table": table, "summary": bin_comparison.summary(table)}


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
        st = {s: throughput(run_dir, (s,)) for s in STAGES}
        shear = RunDir(run_dir).timing("shear") or {}
        print(f" {e:9s}: {tot['atom_steps_per_s'] / 1e6:.2f} M overall ("
              + ", ".join(f"{k} {(v['atom_steps_per_s'] or 0) / 1e6:.2f} M" for k, v in st.items())
              + f"); {tot['loop_s']:.0f} s of loops, {tot['n_atoms']} atoms; steady after "
              f"{shear.get('revolutions', float('nan')):.3f} rev, P = {shear.get('pressure', float('nan')):.4g}, "
              f"I = {shear.get('inertial_number_wheel', float('nan')):.3g}")


def load(run_dir: Path, n_boot: int) -> pd.DataFrame:
    """v, D_rr, D_tt and their 1-sigma errors per r bin of one run (analysed once, then read back; bins with a
    missing value dropped)."""
    if not (run_dir / "analysis" / "diffusivity.csv").exists():
        analyze(run_dir, n_boot)
    return run_bins.load(run_dir).dropna()


def scatter_report(out: Path, others: list, n_boot: int) -> dict:
    """Seeds of the same scene in OUT and OTHERS (each with lammps/ and liggghts/): the same-engine seed-to-seed
    z next to the cross-engine z of each pair, then the engines' seed ensembles compared
    (postproc.cross_engine.compare_ensembles: mean over seeds, error of the mean from the run-to-run scatter)."""
    dirs = [out] + [Path(o) for o in others]
    runs = {(e, i): load(d / e, n_boot) for e in ENGINES for i, d in enumerate(dirs)}
    report = {}
    for e in ENGINES:
        for i in range(1, len(dirs)):
            report[f"{e} {dirs[0].name} vs {e} {dirs[i].name} (same engine, other seed)"] = bin_comparison.summary(
                bin_comparison.compare(runs[e, 0], runs[e, i], names=("a", "b")))
    for i, d in enumerate(dirs):
        report[f"lammps {d.name} vs liggghts {d.name} (cross engine)"] = bin_comparison.summary(bin_comparison.compare(runs["lammps", i],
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

        fig = engines_side_by_side(t, title=f"seed ensembles ({len(dirs)} runs per engine): error bars 1σ of the mean over seeds")
        fig.savefig(out / "cross_engine_ensemble.png", dpi=110)
        plt.close(fig)
    except Exception as exc:  # noqa: BLE001 - the printed tables are the benchmark's output
        print(f"cross_engine: no ensemble figure ({type(exc).__name__}: {exc})")
    return report


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scene", choices=sorted(BENCH_SCENES), default="mid")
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
