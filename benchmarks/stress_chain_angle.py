"""What the chain angle needs from the stress: the contact stress's principal axis against the strong network's.

    python benchmarks/stress_chain_angle.py RUN_DIR [RUN_DIR ...] [--out FILE.md]

The paper's strong chains lie at 20-30 deg from r-hat; band's strong network (the fabric of contacts whose normal
force exceeds the mean) at ~43 deg. Chains carry the compressive stress, so the question is what the stress is:
for each run this reads its contacts (postproc.contacts: the normal force and, in dumps from production decks
since commit fe493f2, the tangential one) and tabulates the contact stress (postproc.stress) over radial bins and
pooled over 2 <= r < 12 d:
sigma_rr, sigma_tt, sigma_rt (force/d, compressive positive), the compressive principal angle psi, mu_eff =
sigma_rt/sigma_rr, the share of sigma_rt the tangential forces carry, the torque the packing carries next to the
wheel (2 pi R^2 sigma_rt over 0-2 d) against the wheel's mean torque in torque_produce.dat (a check of the stress:
near 1 with the tangential forces, less by what the base friction takes up inside the bin), and the hoop ratio sigma_tt/sigma_rr that
would put psi at 25 deg at the run's own mu_eff (postproc.stress.hoop_ratio_for_angle) beside the run's. The strong
fabric's angle over the same region comes from postproc.forces. Angles in degrees from r-hat toward theta-hat.
Reads the run's contacts.dump and the matching frames (~10-60 s per run). A benchmark, not a test.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from postproc.contacts import load_run_contacts  # noqa: E402
from postproc.fabric import fabric, fabric_angle  # noqa: E402
from postproc.provenance import made_by  # noqa: E402
from postproc.stress import hoop_ratio_for_angle, stress_profile  # noqa: E402

EDGES = (0.0, 2.0, 4.0, 6.0, 8.0, 12.0, 16.0, 20.0)  # d from the wheel surface
POOL = (2.0, 12.0)  # the pooled region, d
PSI_PAPER = 25.0  # the middle of the paper's 20-30 deg


def _normal_only(tab: pd.DataFrame) -> pd.DataFrame:
    """The same contacts with their tangential force dropped (the normal force is fn along n)."""
    return tab.assign(f_r=tab["fn"] * tab["n_r"], f_t=tab["fn"] * tab["n_t"])


def run_rows(run: Path) -> tuple[pd.DataFrame, dict]:
    """Per-bin stress (EDGES) and the pooled row of one run: stress, psi, mu_eff, the tangential share of
    sigma_rt, the hoop ratio psi = PSI_PAPER would need, the strong fabric's angle."""
    rc = load_run_contacts(str(run))
    tab = rc.table[~rc.table["wall"]]  # grain-grain contacts: the teeth's are the boundary, not the packing
    nb = int(rc.table["block"].nunique())
    prof = stress_profile(tab, rc.wheel_radius, EDGES, n_blocks=nb)
    pool = stress_profile(tab, rc.wheel_radius, POOL, n_blocks=nb).iloc[0]
    normal = stress_profile(_normal_only(tab), rc.wheel_radius, POOL, n_blocks=nb).iloc[0]
    tangential = bool(rc.meta.get("tangential"))
    first = prof.iloc[0]  # the torque the packing carries next to the wheel, 2 pi R^2 sigma_rt, in the engine's units
    R = rc.wheel_radius + 0.5 * (first["r_lo"] + first["r_hi"])
    d = float(rc.meta["config"].get("diameter", 1.0))
    torque = np.loadtxt(run / "torque_produce.dat", comments="#", ndmin=2)[:, 1]
    strong = tab[tab["strong"] & tab["r"].between(*POOL, inclusive="left")]
    fab = fabric(strong["n_r"].to_numpy(), strong["n_t"].to_numpy())
    row = dict(run=run.name, tangential=tangential, n_blocks=nb, **{c: float(pool[c]) for c in
               ("sigma_rr", "sigma_tt", "sigma_rt", "psi_deg", "mu_eff")},
               hoop=float(pool["sigma_tt"] / pool["sigma_rr"]),
               hoop_for_25=float(hoop_ratio_for_angle(pool["mu_eff"], PSI_PAPER)),
               tangential_share=float(1.0 - normal["sigma_rt"] / pool["sigma_rt"]) if tangential else np.nan,
               psi_normal_only=float(normal["psi_deg"]), fabric_deg=float(fabric_angle(fab)),
               torque_ratio=float(2 * np.pi * R * R * first["sigma_rt"] * d / abs(torque.mean())))
    return prof.assign(run=run.name), row


def markdown(rows: pd.DataFrame, profiles: pd.DataFrame) -> str:
    """The pooled table and the per-bin profiles as Markdown."""
    f = lambda v, n=2: "–" if not np.isfinite(v) else f"{v:.{n}f}"  # noqa: E731
    out = [f"Pooled over {POOL[0]:g} <= r < {POOL[1]:g} d (grain-grain contacts):", "",
           "| run | tangential forces | blocks | σ_rr | σ_θθ | σ_rθ | σ_θθ/σ_rr | ψ stress | ψ, normal forces only | "
           "strong fabric angle | μ_eff = σ_rθ/σ_rr | tangential share of σ_rθ | σ_θθ/σ_rr for ψ = 25° | "
           f"2π R² σ_rθ at {EDGES[0]:g}–{EDGES[1]:g} d / the wheel's mean torque |",
           "|" + "---|" * 14]
    for _, r in rows.iterrows():
        out.append(f"| {r['run']} | {'yes' if r['tangential'] else 'no'} | {r['n_blocks']} | {f(r['sigma_rr'], 1)} | "
                   f"{f(r['sigma_tt'], 1)} | {f(r['sigma_rt'], 2)} | {f(r['hoop'])} | {f(r['psi_deg'], 1)} | "
                   f"{f(r['psi_normal_only'], 1)} | {f(r['fabric_deg'], 1)} | {f(r['mu_eff'], 3)} | "
                   f"{f(r['tangential_share'])} | {f(r['hoop_for_25'])} | {f(r['torque_ratio'])} |")
    out += ["", "Per bin (σ in force/d, ± the standard error over blocks):", "",
            "| run | r (d) | contacts per block | σ_rr | σ_θθ | σ_rθ | ψ | μ_eff |", "|" + "---|" * 8]
    for _, p in profiles.iterrows():
        out.append(f"| {p['run']} | {p['r_lo']:g}–{p['r_hi']:g} | {p['n_contacts']:.0f} | "
                   f"{p['sigma_rr']:.1f} ± {p['sigma_rr_se']:.1f} | {p['sigma_tt']:.1f} ± {p['sigma_tt_se']:.1f} | "
                   f"{p['sigma_rt']:.2f} ± {p['sigma_rt_se']:.2f} | {p['psi_deg']:.1f} | {p['mu_eff']:.3f} |")
    return "\n".join(out) + "\n"


def main(argv=None) -> int:
    """Tabulate the runs given; print (and with --out write) the Markdown."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", type=Path, metavar="RUN_DIR")
    ap.add_argument("--out", type=Path, help="also write the tables here (Markdown)")
    args = ap.parse_args(argv)
    for d in args.runs:
        if not (d / "contacts.dump").is_file():
            raise SystemExit(f"{d}: no contacts.dump (a finished production with contacts is needed)")
    made = [run_rows(d) for d in args.runs]
    text = markdown(pd.DataFrame([m[1] for m in made]), pd.concat([m[0] for m in made], ignore_index=True))
    print(text)
    if args.out:
        made = made_by("benchmarks/stress_chain_angle.py", argv or sys.argv[1:])
        args.out.write_text(f"# The contact stress against the strong network's angle\n\n{made}\n\n{text}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
