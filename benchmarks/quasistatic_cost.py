"""The road to the quasi-static regime, from `couette plan`: CPU-hours per wheel revolution and per whole run for
inertial numbers at the wheel from 0.03 down to 1e-3, on the paper-radius cell (R_i 44.6 d, R_o 68.6 d) and on
`paper` (R_o 110.9 d), and what each lever buys.

    python benchmarks/quasistatic_cost.py [--out benchmarks/results/quasistatic_cost.md]

I = V_w sqrt(rho / P): the wheel speed for a target I is V_w = I sqrt(P / rho), with the pressure of a sheared
packing at area fraction 0.86 taken as P = KAPPA_INV x kn (Hooke contacts at fixed area: P scales with kn;
KAPPA_INV from the `band` run, seed 2004, after 1.75 revolutions: P = 52.8 at kn = 5000, I = 0.021 at V_w = 0.15,
stiffness number kn/P = 95). The pressure does not depend on the wheel speed at these I
(benchmarks/results/rate_cost.md), so I scales as V_w.
Each row's cost is the plan's (inputs.plan, the measured throughput of inputs.throughput) on 64 ranks (tiled),
with the preset's protocol in revolutions; a revolution's CPU-hours are production's.
"""
from __future__ import annotations

import argparse
import math
from pathlib import Path

import pandas as pd

from inputs.plan import make_plan
from inputs.scene import Scene, load_config

KAPPA_INV = 52.8 / 5000.0  # P / kn of band's sheared packing (rho = 1; timing.shear.json of band-s2004)
TARGETS = (0.03, 0.015, 0.0075, 1e-3)
CELLS = {"paper-radius": {"geometry": {"wheel_radius": 44.6, "ring_radius": 68.6}}, "paper": {}}
LEVERS = {  # name -> overrides on top of the paper preset (kn and pair style)
    "granular, kn 1e4": {"contact": {"pair_style": "granular", "kn": 10000.0}},
    "classic, kn 1e4": {"contact": {"pair_style": "classic", "kn": 10000.0}},
    "classic, kn 5000 (paper preset)": {},
}


def row(cell: str, lever: str, inertial: float, ranks: int) -> dict:
    over = {**CELLS[cell]}
    for k, v in LEVERS[lever].items():
        over[k] = {**over.get(k, {}), **v}
    kn = over.get("contact", {}).get("kn", load_config("paper")["contact"]["kn"])
    speed = inertial * math.sqrt(KAPPA_INV * kn)
    over["drive"] = {"wheel_speed": speed, "max_inertial_number": 0.1}
    over["output"] = {"frame_dt_s": 1.0}
    scene = Scene(load_config("paper", overrides=over))
    plan = make_plan(scene, ranks=ranks)
    return {"cell": cell, "lever": lever, "I (wheel)": inertial, "atoms": plan["atoms"],
            "wheel speed (d/t)": round(speed, 5), "steps/rev": round(scene.wheel_period / scene.dt),
            "CPU-h/rev": round(plan["cpu_s_per_revolution"] / 3600, 2),
            "run CPU-h": round(plan["cpu_s"]["total"] / 3600, 1), "run wall-h (64 ranks)": round(plan["wall_s"]["total"] / 3600, 2)}


READ = """Read: the cost of a revolution is N x steps per revolution, and steps per revolution = 2 pi R_i / (V_w dt)
grow as 1/I (each halving of I doubles every row; measured at three wheel speeds: benchmarks/results/rate_cost.md).
Softer contacts buy nothing at a fixed I: at fixed area fraction P scales with kn, so the wheel speed for the same I
falls as sqrt(kn) while dt = t_c/10 grows as 1/sqrt(kn) (the same dimensionless run: dem_speed_error.md's kn/4 =
wheel speed x2); kn 5000 is cheaper only at the faster wheel (higher I) it allows. The levers that pay at
I <= 1e-3: the pair style (classic gran/hooke/history, 2.2x per atom-step against pair granular), fewer grains far
from the band (the paper-radius cell, R_o = R_i + 24 d, 3.5x fewer atoms and CPU than `paper`), and the time step
(t_c/10 is the largest the speed-against-error work tested, so it is not a lever yet). I <= 1e-3 costs 3.4 CPU-h per
revolution on the paper-radius cell and 12 on `paper` (classic), 84 CPU-h for a whole `paper` run with its protocol
(1.4 h on 64 ranks). Caveat: P/kn is band's after 1.75 revolutions, while its pressure was still falling (-7% per
half revolution); a lower steady pressure lowers the wheel speed for a given I and raises every cost as 1/sqrt(P).
"""


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--ranks", type=int, default=64)
    p.add_argument("--out", type=Path)
    args = p.parse_args(argv)
    rows = [row(cell, lever, i, args.ranks) for cell in CELLS for lever in LEVERS for i in TARGETS]
    table = pd.DataFrame(rows).to_markdown(index=False)
    print(table)
    if args.out:
        args.out.write_text(f"# The quasi-static road: cost from `couette plan` (benchmarks/quasistatic_cost.py)\n\nMade with\n\n"
                            f"    python benchmarks/quasistatic_cost.py --out {args.out}\n\n{__doc__.split(chr(10) * 2, 2)[2]}\n"
                            f"{table}\n\n{READ}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
