"""Issue 8 item 3: does physics the presets leave off change the small preset beyond the seed noise?

  python benchmarks/physics_off.py --reference DIR [DIR ...] --noise DIR DIR --variant NAME=DIR,DIR [...]

Each DIR is a finished, analysed LAMMPS run (RUN/analysis/{profile,diffusivity}.csv), e.g. one made by
  python benchmarks/cross_engine.py --scene small --engines lammps --out OUT --seed S \\
      --set protocol.shear_revolutions=0.5 --set protocol.max_shear_revolutions=0.5 [--set contact.X=Y]
(OUT/lammps is the run). --reference: runs of the preset at seeds other than the variants'; --noise: the preset
at the variants' seeds; each --variant: the changed physics at those seeds. Each set of runs becomes a seed
ensemble (postproc.cross_engine.ensemble: mean per r bin, error of the mean from the run-to-run scatter) and
is compared with the reference ensemble (postproc.cross_engine.compare): the "noise" row is what the same
number of seeds of the preset itself gives, so a variant whose row looks like it changes nothing measurable.
Errors: rms over r < 6 d of the relative difference; bins within 2 sigma and mean z^2 over all bins.
Prints a markdown table. A benchmark, not a test.

Measured 2026-12-13/14, small preset (3,192 grains), reference = 6 seeds (31, 4242, 99, 5, 6, 7), noise and
variants = seeds 2004 and 777, 0.5 revolutions of shear, 120 paper s of production, 16 bins of 1 d; CPU s per
run = all three stages' loops (two or more runs shared the 2 cores):

| set (2 seeds) | CPU s per run | rms rel. v_θ | rms rel. D_rr | rms rel. D_θθ | bins within 2σ v / D_rr / D_θθ | mean z² v / D_rr / D_θθ |
|---|---|---|---|---|---|---|
| the preset (noise) | 442 | 0.25 | 0.19 | 0.17 | 15 / 13 / 14 | 0.9 / 1.8 / 1.9 |
| hertz (kn 2e5: the Hooke kn at 1% overlap) | 537 | 0.17 | 0.14 | 0.32 | 16 / 15 / 14 | 0.8 / 1.2 / 2.8 |
| base friction 0.2 (gravity 0.02) | 675 | 0.16 | 0.08 | 0.19 | 14 / 16 / 12 | 1.7 / 1.0 / 2.9 |
| rolling resistance 0.1 | 617 | 0.41 | 0.33 | 0.40 | 3 / 7 / 5 | 10.1 / 3.7 / 12.6 |
| annulus 20 d (R_o 40 d, 4,276 grains) | 540 | 0.05 | 0.11 | 0.19 | 16 / 14 / 15 | 0.4 / 2.0 / 1.3 |
| wheel radius 28 d (R_o 44 d, 4,104 grains) | 643 | 0.90 | 0.60 | 0.85 | 7 / 8 / 14 | 11.5 / 6.2 / 2.1 |
| classic pair style (gran/hooke/history), kn 1e4 | 263 | 0.08 | 0.13 | 0.17 | 16 / 16 / 15 | 0.3 / 0.6 / 1.1 |
| classic, kn 5e3 (the small preset since 2026-12-14) | 198 | 0.11 | 0.08 | 0.08 | 16 / 16 / 16 | 0.4 / 0.3 / 0.3 |

(The rows above the last two are all pair granular with kn 1e4, the preset as it then was. The last two rows
were measured 2026-12-14 with two runs at a time. Their inertial numbers at the wheel after 0.5 revolutions
were 0.023 and 0.026 for classic, and 0.035 and 0.047 for classic with kn 5e3.)

Read: Hertz and base friction at these levels change nothing two seeds' noise can see (the tiny preset's 0.96
in v_θ was that cell's own noise); rolling resistance 0.1 changes v_θ and D beyond it when it acts from the
preparation on (mean z² 4-13; from a sheared state, benchmarks/dem_from_state.py --set physics, it does not
show within 0.2 revolutions): leaving it off is a modelling choice, not a free simplification. System size:
a 20 d annulus reproduces the 16 d one (the band is ~5 d wide), so the ring is far enough; a 28 d wheel
does not: v_θ decays more slowly (v(3 d) 0.047 against 0.024 d/s, D_rr(3 d) +48%), the curvature of a
20 d wheel shapes the band. Only the paper preset (R_i = 44.6 d) has the paper's curvature; `small` is a
fast stand-in whose profile is not size-converged in R_i.
The classic pair style, alone and with kn 5e3, changes nothing two seeds can see (mean z² at most 1.1), at
1.7x and 2.2x less CPU than pair granular with kn 1e4.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from dem_speed_error import engine_cpu_seconds  # noqa: E402
from postproc import cross_engine as xe  # noqa: E402

BINS = [float(r) for r in range(6)]


def cpu_seconds(dirs) -> float:
    """Mean CPU seconds per run of all three stages' loops (LAMMPS's own accounting)."""
    return float(np.mean([engine_cpu_seconds(Path(d)) for d in dirs]))


def row(name: str, ref, dirs) -> str:
    runs = [xe.load(Path(d), time_blocks=3) for d in dirs]
    e = xe.ensemble(runs)
    t = xe.compare(ref, e, names=("ref", "var"))
    s = xe.summary(t)
    near = t.r_lo.isin(BINS)
    rel = {q: float(np.sqrt(np.nanmean((((t[f"{q}_var"] - t[f"{q}_ref"]) / t[f"{q}_ref"])[near]) ** 2)))
           for q in xe.QUANTITIES}
    return (f"| {name} | {cpu_seconds(dirs):.0f} | {rel['v']:.2f} | {rel['Drr']:.2f} | {rel['Dtt']:.2f} | "
            + " / ".join(str(s[q]["within_2sigma"]) for q in xe.QUANTITIES) + f" (of {s['v']['bins']}) | "
            + " / ".join(f"{s[q]['mean_z2']:.1f}" for q in xe.QUANTITIES) + " |")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reference", nargs="+", type=Path, required=True)
    ap.add_argument("--noise", nargs="+", type=Path, required=True)
    ap.add_argument("--variant", action="append", default=[], metavar="NAME=DIR,DIR")
    args = ap.parse_args(argv)
    load = lambda d: xe.load(d, time_blocks=3)  # noqa: E731
    ref = xe.ensemble([load(d) for d in args.reference])
    print(f"reference: {len(args.reference)} runs; every other set against it\n")
    print("| set | CPU s per run | rms rel. v_θ | rms rel. D_rr | rms rel. D_θθ | bins within 2σ v / D_rr / D_θθ | mean z² v / D_rr / D_θθ |")
    print("|---|---|---|---|---|---|---|")
    print(row(f"the preset (noise, {len(args.noise)} runs)", ref, args.noise))
    for spec in args.variant:
        name, _, dirs = spec.partition("=")
        print(row(name, ref, [Path(d) for d in dirs.split(",")]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
