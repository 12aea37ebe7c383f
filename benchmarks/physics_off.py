"""Does physics the presets leave off change the small preset beyond the seed noise?

One command makes the runs (reusing finished ones) and tabulates them:
  python benchmarks/physics_off.py --make OUT --reference-seeds 31 4242 99 5 6 7 --seeds 2004 777 \\
      --vary "annulus 20 d:geometry.ring_radius=40" --vary "hertz:contact.pair_style=granular,contact.model=hertz,contact.kn=200000.0"
runs the small preset (the harness's bench scene small: 1 rank) at every seed, each --vary at --seeds, all with
0.5 revolutions of shear plus any --base settings; a run that a physics check stops (inputs.runner.errors.CheckFailed:
the inertial-number guard, lost grains, a packing far above jamming) is reported and left out. A finished run
in OUT is reused only if its scene.json is the scene asked for. The measured table (rows before the last two)
was measured on the preset as it then was: add --base contact.pair_style=granular --base contact.kn=10000.0. Or tabulate finished, analysed LAMMPS runs (RUN/analysis/{profile,diffusivity}.csv):
  python benchmarks/physics_off.py --reference DIR [DIR ...] --noise DIR DIR --variant NAME=DIR,DIR [...]
e.g. runs made by
  python benchmarks/bench_cross_engine.py --scene small --engines lammps --out OUT --seed S \\
      --set protocol.shear_revolutions=0.5 --set protocol.max_shear_revolutions=0.5 [--set contact.X=Y]
(OUT/lammps is the run). --reference: runs of the preset at seeds other than the variants'; --noise: the preset
at the variants' seeds; each --variant: the changed physics at those seeds. Each set of runs becomes a seed
ensemble (postproc.bin_comparison.ensemble: mean per r bin, error of the mean from the run-to-run scatter) and
is compared with the reference ensemble (postproc.bin_comparison.compare): the "noise" row is what the same
number of seeds of the preset itself gives, so a variant whose row looks like it changes nothing measurable.
Errors: rms over r < 6 d of the relative difference; bins within 2 sigma and mean z^2 over all bins; p: the
chi^2 probability of that mean z^2 over the n bins, after dividing by the noise row's mean z^2 when that
exceeds 1 (error bars that understate the scatter), so p < 0.05 says "changes something at 95%" (with 3
quantities per row and several rows, one p < 0.05 in twenty comes by chance). Prints a markdown table and
writes a figure (CPU s against error, --figure). A benchmark, not a test.

Measured tables, with the command that made them: benchmarks/results/physics_off.md.
"""
from __future__ import annotations

import argparse
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
from _harness import bench_scene, run_dir_name, run_variant
from _harness import cpu_seconds as run_cpu_seconds

from postproc import bin_comparison, run_bins

BINS = [float(r) for r in range(6)]
DEFAULT_BASE = ["protocol.shear_revolutions=0.5", "protocol.max_shear_revolutions=0.5"]


def cpu_seconds(dirs) -> float:
    """Mean CPU seconds per run of all three stages' loops (LAMMPS's own accounting)."""
    return float(np.mean([run_cpu_seconds(Path(d)) for d in dirs]))


def row(name: str, ref, dirs, noise: dict | None = None) -> dict:
    """One set of runs (a seed ensemble) against the reference ensemble: CPU s per run; per quantity the rms
    over r < 6 d of the relative difference (rel_q), bins within 2 sigma, mean z^2 over all bins and its chi^2
    probability p_q (mean z^2 first divided by max(1, noise[q]), the noise row's mean z^2)."""
    from scipy.stats import chi2

    e = bin_comparison.ensemble([run_bins.load(Path(d), time_blocks=3) for d in dirs])
    t = bin_comparison.compare(ref, e, names=("ref", "var"))
    s = bin_comparison.summary(t)
    near = t.r_lo.isin(BINS)
    out = {"set": name, "runs": len(dirs), "cpu_s": cpu_seconds(dirs)}
    for q in run_bins.QUANTITIES:
        rel = ((t[f"{q}_var"] - t[f"{q}_ref"]) / t[f"{q}_ref"])[near]
        n, z2 = s[q]["bins"], s[q]["mean_z2"]
        z2 = float("nan") if z2 is None else z2  # no bin with a finite z
        scale = max(1.0, (noise or {}).get(q, 1.0))
        out.update({f"rel_{q}": float(np.sqrt(np.nanmean(rel ** 2))), f"within2_{q}": s[q]["within_2sigma"],
                    f"bins_{q}": n, f"mean_z2_{q}": z2, f"p_{q}": float(chi2.sf(n * z2 / scale, n))})
    return out


def print_table(rows: list[dict]) -> None:
    print("| set | CPU s per run | rms rel. v_θ | rms rel. D_rr | rms rel. D_θθ | bins within 2σ v / D_rr / D_θθ "
          "| mean z² v / D_rr / D_θθ | p v / D_rr / D_θθ |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        qs = list(run_bins.QUANTITIES)
        print(f"| {r['set']} | {r['cpu_s']:.0f} | {r['rel_v']:.2f} | {r['rel_Drr']:.2f} | {r['rel_Dtt']:.2f} | "
              + " / ".join(str(r[f"within2_{q}"]) for q in qs) + f" (of {r['bins_v']}) | "
              + " / ".join(f"{r[f'mean_z2_{q}']:.1f}" for q in qs) + " | "
              + " / ".join(f"{r[f'p_{q}']:.3f}" for q in qs) + " |")


def figure(rows: list[dict], path: Path) -> None:
    """CPU s per run against the rms relative change of v_θ, D_rr, D_θθ; red where p < 0.05, the noise row as
    a dashed line."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    noise, rest = rows[0], rows[1:]
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.6), layout="constrained")
    for a, (q, (label, _, _)) in zip(ax, run_bins.QUANTITIES.items()):
        for r in rest:
            pq = r[f"p_{q}"]
            a.plot(r["cpu_s"], r[f"rel_{q}"], "o", color="0.6" if not np.isfinite(pq) else
                   "tab:red" if pq < 0.05 else "tab:green")
            a.annotate(f"{r['set']} (p {r[f'p_{q}']:.2f})", (r["cpu_s"], r[f"rel_{q}"]), fontsize=7,
                       xytext=(4, 3), textcoords="offset points")
        a.axhline(noise[f"rel_{q}"], color="0.4", ls="--", lw=1, label=f"{noise['set']}")
        a.plot([], [], "o", color="tab:green", label="p ≥ 0.05: no change seen")
        a.plot([], [], "o", color="tab:red", label="p < 0.05: changes it")
        a.set_ylim(bottom=0)
        a.margins(x=0.3)  # room for the labels
        a.set_xlabel("CPU s per whole run (LAMMPS's accounting)")
        a.set_ylabel(f"rms over r < 6 d of the relative change in {label}")
        a.legend(fontsize=7)
    fig.suptitle("whole runs as seed ensembles, against the reference ensemble")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    print(f"\nfigure: {path}")


def make_run(out: Path, scene: str, seed: int, sets: list[str]) -> Path | None:
    """One whole LAMMPS run in OUT/lammps (harness.run_variant, 200 bootstrap resamples), reused when analysed;
    None when a physics check stops it (its message is printed and kept in stopped.json, so a rerun does not try
    again)."""
    res = run_variant(bench_scene(scene, "lammps", seed, sets), out / "lammps", n_boot=200, seed=seed)
    if res["stopped"]:
        print(f"{res['run']} (seed {seed}): stopped, left out: {res['stopped']}")
        return None
    return res["run"]


def make_all(args) -> tuple[list[Path], list[Path], list[tuple[str, list[Path]]]]:
    """Run (or reuse) every seed of the preset and of each --vary; returns (reference, noise, variants) dirs."""
    seeds = args.reference_seeds + args.seeds
    if len(set(seeds)) != len(seeds):
        raise SystemExit(f"--reference-seeds {args.reference_seeds} and --seeds {args.seeds}: every seed once (the "
                         f"reference and the noise must be independent runs)")
    jobs = [("preset", s, []) for s in seeds]
    varies, dirs_taken = [], {run_dir_name("preset"): "preset"}
    for spec in args.vary:
        name, sep, sets = spec.partition(":")
        if not sep or not sets or not name.strip():
            raise SystemExit(f"--vary {spec!r}: must be NAME:SECTION.KEY=VALUE[,SECTION.KEY=VALUE...]")
        if run_dir_name(name) in dirs_taken:
            raise SystemExit(f"--vary {name!r}: its run directories would be those of "
                             f"{dirs_taken[run_dir_name(name)]!r}; rename it")
        dirs_taken[run_dir_name(name)] = name
        varies.append((name, sets.split(",")))
        jobs += [(name, s, sets.split(",")) for s in args.seeds]
    from inputs.scene import SceneError

    for name, seed, sets in jobs:  # every scene validated before any LAMMPS run starts
        try:
            bench_scene(args.scene, "lammps", seed, args.base + sets)
        except SceneError as exc:
            raise SystemExit(f"{name} (seed {seed}): {exc}") from None
    with ThreadPoolExecutor(max_workers=args.jobs) as pool:
        dirs = list(pool.map(lambda j: make_run(args.make / f"{run_dir_name(j[0])}_s{j[1]}", args.scene, j[1],
                                                 args.base + j[2]), jobs))
    got = {(j[0], j[1]): d for j, d in zip(jobs, dirs)}
    pick = lambda name, seeds: [got[name, s] for s in seeds if got[name, s] is not None]  # noqa: E731
    return (pick("preset", args.reference_seeds), pick("preset", args.seeds),
            [(name, pick(name, args.seeds)) for name, _ in varies])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reference", nargs="+", type=Path, help="finished runs of the preset (reference ensemble)")
    ap.add_argument("--noise", nargs="+", type=Path, help="finished runs of the preset at the variants' seeds")
    ap.add_argument("--variant", action="append", default=[], metavar="NAME=DIR,DIR")
    ap.add_argument("--make", type=Path, metavar="OUT", help="make the runs in OUT instead (with --reference-seeds, "
                    "--seeds, --vary)")
    ap.add_argument("--scene", default="small", choices=("tiny", "small", "mid"),
                    help="the harness's bench scene for --make (default small)")
    ap.add_argument("--reference-seeds", nargs="+", type=int, default=[31, 4242, 99, 5, 6, 7])
    ap.add_argument("--seeds", nargs="+", type=int, default=[2004, 777])
    ap.add_argument("--vary", action="append", default=[], metavar="NAME:SECTION.KEY=VALUE[,...]")
    ap.add_argument("--base", action="append", default=[], metavar="SECTION.KEY=VALUE",
                    help=f"applied to every --make run, after {' '.join(DEFAULT_BASE)}")
    ap.add_argument("--jobs", type=int, default=2, help="runs at once for --make (default 2)")
    ap.add_argument("--figure", type=Path, help="figure path (default OUT/physics_off.png or "
                    "benchmarks/out/physics_off.png)")
    args = ap.parse_args(argv)
    if args.make:
        args.base = DEFAULT_BASE + args.base
        reference, noise_dirs, variants = make_all(args)
    else:
        if not args.reference or not args.noise:
            ap.error("give --reference and --noise run directories, or --make OUT to make the runs")
        reference, noise_dirs = args.reference, args.noise
        variants = []
        for spec in args.variant:
            name, _, dirs = spec.partition("=")
            variants.append((name, [Path(d) for d in dirs.split(",")]))
    for name, dirs in [("reference", reference), ("noise", noise_dirs)]:
        if len(dirs) < 2:
            raise SystemExit(f"{name}: needs >= 2 finished runs (seeds), has {len(dirs)}")
    for name, dirs in [v for v in variants if len(v[1]) < 2]:
        print(f"{name}: {len(dirs)} run(s), an ensemble needs 2: left out of the table"
              + (" (a setting a check stops on a seed does not hold)" if args.make else ""))
    variants = [v for v in variants if len(v[1]) >= 2]
    ref = bin_comparison.ensemble([run_bins.load(d, time_blocks=3) for d in reference])
    print(f"reference: {len(reference)} runs; every other set against it\n")
    noise = row(f"the preset (noise, {len(noise_dirs)} runs)", ref, noise_dirs)
    scale = {q: noise[f"mean_z2_{q}"] for q in run_bins.QUANTITIES}
    rows = [noise] + [row(name, ref, dirs, scale) for name, dirs in variants]
    print_table(rows)
    figure(rows, args.figure or ((args.make or Path("benchmarks/out")) / "physics_off.png"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
