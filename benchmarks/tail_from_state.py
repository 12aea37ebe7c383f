"""The v_theta(r) tail against base friction and grain friction, re-sheared from one steady `band` state.

    python benchmarks/tail_from_state.py --state benchmarks/out/fidelity/band-s2004 [--revolutions 0.5]
        [--production-s 500] [--only NAME ...] [--out benchmarks/out/tail_from_state] [--results FILE.md]

Why: `band`'s far field creeps (the tail of v_theta/V0 decays at ~0.4 /d against the paper's 1.25 /d). Base
friction is regularised, mu_b m g v / sqrt(v^2 + v_reg^2) with v_reg = contact.base_v_reg_over_wheel x the wheel
speed, so grains creeping slower than v_reg feel a viscous drag weaker than Coulomb friction: at the default
0.01 that is the whole tail (v/V0 < 0.01 beyond r ~ 8 d). Each variant starts from the state's steady.restart,
re-shears --revolutions (then one or two chunks more, see protocol) under its own settings (the state's other
settings unchanged), produces --production-s
paper seconds, then `couette analyze` and `couette report --figures VvsR`; the decay rate and the tail come from
the report (postproc.fidelity_runs.run_headlines: the exponential fit over 0 <= r < 7.5 d, the tail over
resolvable bins r >= 3 d). The reference variant repeats the state's own settings from the same state, so its
difference from the state's own run is the noise of one such re-shear. Besides the base friction's law, variants
change the base friction itself and its static part, the grain friction, the wheel speed (the rate leg from one
state), the stiffness and the restitution.

Each row also gives the per-bin means of D_rr/rate and D_tt/rate over 2 <= r < 7.5 d (reported beside the
profile, never tuned on); a variant's come from its own --production-s, the whole runs' from their full
production, so they differ in length (and a report made before those rows existed shows nan).

Prints a Markdown table and writes it to --results when given. A benchmark, not a test.
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path

from _harness import publish, run_dir_name, run_variant, scene_of_run

from postproc.fidelity_runs import run_diagnostics, run_headlines

ROOT = Path(__file__).resolve().parents[1]
# name -> overrides of the state's scene
VARIANTS = {
    "v_reg 0.01 V (band's)": ["contact.base_v_reg_over_wheel=0.01"],
    "v_reg 0.001 V": ["contact.base_v_reg_over_wheel=0.001"],
    "v_reg 0.0001 V": ["contact.base_v_reg_over_wheel=0.0001"],
    "base friction 0.6": ["contact.base_friction=0.6"],
    "grain friction 0.8": ["contact.friction=0.8"],
    "grain friction 0.8, base friction 0.6": ["contact.friction=0.8", "contact.base_friction=0.6"],
    "grain friction 0.65, base friction 0.6": ["contact.friction=0.65", "contact.base_friction=0.6"],
    "grain friction 0.6, base friction 0.6": ["contact.friction=0.6", "contact.base_friction=0.6"],
    "grain friction 0.8, base friction 1.0": ["contact.friction=0.8", "contact.base_friction=1.0"],
    "base friction every 2 steps": ["contact.base_every=2"],  # speed against error: 0.72x of the loop time
    # the rate leg from the same state (same paper clock: each paper second costs 2x or 4x the steps), so that
    # D/rate at a lower inertial number is compared without the seed-to-seed scatter of whole runs
    "wheel /2": ["drive.wheel_speed=0.075"],
    "wheel /4": ["drive.wheel_speed=0.0375"],
    # stiffer grains (kn x4; dt follows kn, so 2x the steps). At fixed area the overlaps, so kappa = kn / P, are set
    # by the packing, so P rises ~4x: in dimensionless terms this is I / 2 (as wheel /2) with base friction / 4
    "stiffness x4": ["contact.kn=20000.0"],
    # restitution (band: 0.5) either way: whether the far field's creep is carried by contact fluctuations that
    # inelasticity damps (the paper gives no restitution; it is one of issue 16's calibration parameters). dt
    # follows the contact time, which the damping lengthens: 0.00315 at 0.1, 0.00254 at 0.9 against band's 0.00260
    "restitution 0.1": ["contact.restitution=0.1"],
    "restitution 0.9": ["contact.restitution=0.9"],
    # the base friction's static part (contact.base_law = static: a resting grain holds up to mu_b m g without
    # moving more than the stick length, 1e-4 d): whether the lab's static friction on the base quiets the far
    # field (the tail) and holds the radial stress gradient that a 25 deg chain angle needs (sigma_tt/sigma_rr
    # 0.67 against band's 0.95, benchmarks/results/stress_chain_angle.md); 4.9x band's time per step
    "static base friction": ["contact.base_law=static"],
    # rolling resistance at the contacts (pair granular `rolling sds`, torque capped at mu_r F_n R_eff): the issue's
    # last calibration lever, "only if needed", after grain and base friction, restitution, rate and run length
    # left the tail at ~0.4-0.6 /d. Pair granular is ~2x the classic pair style's time per step; its own
    # reference (no rolling) separates the pair style's change from the rolling resistance's
    "pair granular (no rolling)": ["contact.pair_style=granular"],
    "rolling friction 0.1": ["contact.pair_style=granular", "contact.rolling_friction=0.1"],
    "rolling friction 0.3": ["contact.pair_style=granular", "contact.rolling_friction=0.3"],
}


def protocol(revolutions: float, production_s: float) -> list[str]:
    """The re-shear and production lengths as overrides: the shear runs `revolutions` in whole chunks, then one or
    two more chunks (it ends at the first whose chunk test passes and whose trend is flat, at the second at most),
    steady or not."""
    return [f"protocol.shear_revolutions={revolutions}", f"protocol.max_shear_revolutions={revolutions}",
            f"protocol.production_s={production_s}", "protocol.require_steady=false"]


def report(run: Path) -> None:
    """`couette report RUN --figures VvsR` (the numbers table and the Fig. 2 analogue only)."""
    cmd = [sys.executable, "-m", "postproc.cli", "report", str(run), "--out", str(run / "report"), "--no-walk",
           "--no-events", "--figures", "VvsR"]
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    if proc.returncode != 0:
        raise RuntimeError(f"couette report failed on {run}:\n{proc.stdout[-2000:]}{proc.stderr[-2000:]}")


def row(name: str, run: Path, res: dict) -> dict:
    """One table row: the variant's decay rate and tail (± 1 sigma), the state after its re-shear, its CPU s."""
    if res.get("stopped"):
        return {"variant": name, "decay /d": "stopped", "tail /d": res["stopped"][:60]}
    if not (run / "report" / "numbers.csv").is_file():
        report(run)
    h, g = run_headlines(run), run_diagnostics(run)
    out = {"variant": name,
           "decay /d": f"{h['vtheta_decay'][0]:.3f} ± {h['vtheta_decay'][1]:.3f}",
           "tail /d": f"{h['vtheta_tail'][0]:.3f} ± {h['vtheta_tail'][1]:.3f}",
           "P": f"{g['pressure']:.1f}", "I_wheel": f"{g['I_wheel']:.4f}", "CPU s": f"{res['cpu_s']:.0f}",
           **_diffusion(h)}
    return out


def _diffusion(h: dict) -> dict:
    """The per-bin means of D_rr/rate and D_tt/rate (reported beside the profile, never tuned on)."""
    return {c: f"{h[k][0]:.3f} ± {h[k][1]:.3f}" for c, k in (("D_rr/rate", "D_rr_binmean"), ("D_tt/rate", "D_tt_binmean"))}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--state", type=Path, required=True, help="a finished band run (system.data, steady.restart)")
    p.add_argument("--revolutions", type=float, default=0.5)
    p.add_argument("--production-s", type=float, default=500.0)
    p.add_argument("--only", nargs="+", choices=sorted(VARIANTS), metavar="NAME")
    p.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "out" / "tail_from_state")
    p.add_argument("--results", type=Path, default=None)
    p.add_argument("--compare", type=Path, nargs="*", default=[],
                   help="more finished runs (e.g. other seeds of the state's setting) whose rows head the table")
    args = p.parse_args(argv)
    load = os.getloadavg()[0]
    rows = []
    for name in args.only or list(VARIANTS):
        run = (args.out / run_dir_name(name)).resolve()  # absolute: couette report runs from the repository root
        scene = scene_of_run(args.state, VARIANTS[name] + protocol(args.revolutions, args.production_s))
        print(f"tail_from_state: {name} -> {run}", flush=True)
        res = run_variant(scene, run, stages=("shear", "produce"), state=args.state, variant=name)
        rows.append(row(name, run, res))
    for k, d in enumerate([Path(p).resolve() for p in (args.state, *args.compare)]):
        h, g = run_headlines(d), run_diagnostics(d)
        rows.insert(k, {"variant": f"whole run {d.name}" + (" (the state)" if k == 0 else ""),
                        "decay /d": f"{h['vtheta_decay'][0]:.3f} ± {h['vtheta_decay'][1]:.3f}",
                        "tail /d": f"{h['vtheta_tail'][0]:.3f} ± {h['vtheta_tail'][1]:.3f}",
                        "P": f"{g['pressure']:.1f}", "I_wheel": f"{g['I_wheel']:.4f}", **_diffusion(h)})
    cols = ["variant", "decay /d", "tail /d", "P", "I_wheel", "CPU s", "D_rr/rate", "D_tt/rate"]
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    lines += ["| " + " | ".join(str(r.get(c, "")) for c in cols) + " |" for r in rows]
    cmd = "python benchmarks/tail_from_state.py " + " ".join(sys.argv[1:] if argv is None else argv)
    publish("The v_theta tail (and D) against base friction and grain friction, from one band state", cmd,
            "\n".join(lines), load, args.results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
