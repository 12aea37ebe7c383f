"""Where φ_min(r) is a diffusion angle: the far field's MSDs are caged, and its "φ_min" is the cage's shape.

    python benchmarks/phi_min_caging.py RUN_DIR [RUN_DIR ...] [--alpha-min 0.8] [--out FILE.md]

The report's headline "φ_min away from the wheel" averages the per-bin φ_min over the diffusive bins only
(postproc.tables.diffusive_band); here the mean over every in-flow bin with r >= 3 d (postproc.tables.in_flow) is
set beside it. Each bin's φ_min comes from the tensor of MSD slopes
fitted over 5-30 s (postproc.diffusion); where the MSD grows slower than linearly over that window the slope is
not a diffusivity, and its tensor describes how the grains rattle in their cages. The paper drew φ_min(r) only
where its tracking resolved the motion (Figs. 15, 16: "only for velocities that are properly resolved").

For each finished run (its analysis/diffusivity.csv and analysis/phi_min.csv) this tabulates, over in-flow bins
with r >= 3 d: the mean over all of them, the mean over the *diffusive* bins only (from r = 3 d out to r_caged, the first
bin where either MSD exponent over the fit window, alpha_rr or alpha_tt, falls below --alpha-min; the bin at the
ring, whose grains move with its teeth, is left out with the caged ones), the largest diffusive φ_min and mean D_rθ/D_rr, r_caged,
and over the bins from r_caged out the mean alpha_rr, D_tt/D_rr and D_rt/D_rr (the cage's shape:
D_tt < D_rr and D_rt > 0 put its minor axis near -60°). Over the diffusive bins it also sets the tensor beside the
paper's: φ_min is the tensor's minor axis, tan 2φ_min = -2 D_rt / (D_tt - D_rr) (postproc.angles), so a ratio D_tt/D_rr
of 2 with |D_rt| a tenth of D_rr (the paper's Figs. 8-10: "an order of magnitude smaller") gives at most 5.7°; the
columns give each run's φ_min were its ratio the paper's 2 (its own D_rt/D_rr), and the D_rt/D_rr its own ratio would
need for 25° (postproc.angles.rt_for_phi_min). Runs are pooled by setting (the run directory's name
before "-s<seed>") as mean ± error of the mean over seeds. Angles in degrees from r-hat toward theta-hat, r in d.
Reads CSVs only (seconds). A benchmark, not a test.
"""
from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from postproc.angles import phi_min_exact, rt_for_phi_min  # noqa: E402
from postproc.io import load_run_config  # noqa: E402
from postproc.provenance import made_by  # noqa: E402
from postproc.tables import ALPHA_DIFFUSIVE, diffusive_band, in_flow  # noqa: E402

R_FAR = 3.0  # the headline's smallest r_lo, d
PAPER_RATIO = 2.0  # the paper's D_tt/D_rr (Figs. 8, 9)
PAPER_PHI = 25.0  # the middle of the paper's chain angle and far phi_min, deg


def caging_row(diff: pd.DataFrame, phi: pd.DataFrame, meta: dict, alpha_min: float = ALPHA_DIFFUSIVE) -> dict:
    """One run's φ_min over all far bins against its diffusive bins only, and the caged bins' tensor shape.

    Parameters
    ----------
    diff : pandas.DataFrame
        analysis/diffusivity.csv (r_lo, r_hi, D_rr, D_tt, D_rt in d^2/s, alpha_rr, alpha_tt; bins whose flag is
        not "ok" are left out).
    phi : pandas.DataFrame
        analysis/phi_min.csv (r_lo, r_hi, phi_min_deg).
    meta : dict
        The run.yaml (annulus_gap, for postproc.tables.in_flow).
    alpha_min : float
        Smallest MSD exponent over the fit window that counts as diffusive (both components).

    Returns
    -------
    dict
        phi_all, phi_diffusive, phi_diffusive_max (deg); n_all, n_diffusive (bins); rt_over_rr_diffusive (the
        mean D_rt/D_rr over the diffusive bins: its sign is the paper's test of the force network); r_caged (d, NaN if no bin
        is caged: the first bin with alpha_rr or alpha_tt < alpha_min, or flagged); alpha_rr_caged, tt_over_rr_caged,
        rt_over_rr_caged (means over the far bins from r_caged out); over the diffusive bins also tt_over_rr_diffusive
        (mean D_tt/D_rr), phi_at_paper_ratio (deg: the mean of each bin's phi_min_exact with its own D_rt/D_rr and
        D_tt/D_rr = PAPER_RATIO) and rt_for_paper_phi (the mean D_rt/D_rr that would put each bin's phi_min at
        PAPER_PHI with its own ratio; bins with D_tt/D_rr <= 1 have none and enter no mean). Flagged bins enter no
        mean.
    """
    t = diff.merge(phi[["r_lo", "phi_min_deg"]], on="r_lo", how="inner")
    t = t[in_flow(t, meta, R_FAR)].sort_values("r_lo")
    diffusive = diffusive_band(t, meta, R_FAR, alpha_min)  # as the report: out to the first caged or flagged bin
    r_caged = float(t.loc[~diffusive, "r_lo"].min()) if (~diffusive).any() else np.inf
    if "flag" in t:  # bins the analysis flagged (too few grains, a negative D) carry no angle
        keep = (t["flag"] == "ok").to_numpy()
        t, diffusive = t[keep], diffusive[keep]
    caged, dif = t[~diffusive], t[diffusive]
    rt, tt = (dif["D_rt"] / dif["D_rr"]).to_numpy(), (dif["D_tt"] / dif["D_rr"]).to_numpy()
    nanmean = lambda x: float(np.nanmean(x)) if len(x) else np.nan  # noqa: E731
    return dict(phi_all=nanmean(t["phi_min_deg"]), n_all=int(len(t)),
                phi_diffusive=nanmean(t.loc[diffusive, "phi_min_deg"]), n_diffusive=int(diffusive.sum()),
                phi_diffusive_max=float(t.loc[diffusive, "phi_min_deg"].max()) if diffusive.any() else np.nan,
                rt_over_rr_diffusive=nanmean(rt), tt_over_rr_diffusive=nanmean(tt),
                phi_at_paper_ratio=nanmean(phi_min_exact(1.0, PAPER_RATIO, rt)),
                rt_for_paper_phi=nanmean(rt_for_phi_min(tt, PAPER_PHI)),
                r_caged=r_caged if np.isfinite(r_caged) else np.nan,
                alpha_rr_caged=nanmean(caged["alpha_rr"]),
                tt_over_rr_caged=nanmean(caged["D_tt"] / caged["D_rr"]),
                rt_over_rr_caged=nanmean(caged["D_rt"] / caged["D_rr"]))


def setting_of(run_dir: Path) -> str:
    """The setting's directory stem: the run directory's name without its "-s<seed>" suffix."""
    return re.sub(r"-s\d+$", "", run_dir.name)


def pooled(rows: pd.DataFrame) -> pd.DataFrame:
    """Per setting: the mean over seeds of every column and its error of the mean (NaN for one seed)."""
    num = rows.drop(columns=["run"]).groupby("setting")
    mean, sem, n = num.mean(), num.sem(), num.size().rename("n_seeds")
    out = mean.join(sem.add_suffix("_err")).join(n)
    return out.reset_index()


def _fmt(m, e, digits=1):
    if not np.isfinite(m):
        return "–"
    return f"{m:.{digits}f}" if not np.isfinite(e) else f"{m:.{digits}f} ± {e:.{digits}f}"


def markdown(tab: pd.DataFrame, alpha_min: float) -> str:
    """The pooled table as Markdown (angles in deg, r in d)."""
    head = ("| setting | seeds | φ_min, all bins r ≥ 3 d | φ_min, diffusive bins (headline) | largest diffusive φ_min | "
            f"diffusive / all bins | D_rθ/D_rr diffusive | r_caged (alpha < {alpha_min:g}) | alpha_rr caged | D_tt/D_rr caged | "
            f"D_rθ/D_rr caged | D_tt/D_rr diffusive | φ_min at D_tt/D_rr = {PAPER_RATIO:g}, own D_rθ | "
            f"D_rθ/D_rr for φ_min = {PAPER_PHI:g}°, own ratio |\n" + "|---" * 14 + "|\n")
    lines = []
    for _, r in tab.iterrows():
        g = lambda c, dg=1, r=r: _fmt(r[c], r.get(f"{c}_err", np.nan), dg)  # noqa: E731
        lines.append(f"| {r['setting']} | {int(r['n_seeds'])} | {g('phi_all')} | {g('phi_diffusive')} | "
                     f"{g('phi_diffusive_max')} | {r['n_diffusive']:.1f} / {r['n_all']:.1f} | "
                     f"{g('rt_over_rr_diffusive', 2)} | {g('r_caged')} | "
                     f"{g('alpha_rr_caged', 2)} | {g('tt_over_rr_caged', 2)} | {g('rt_over_rr_caged', 2)} | "
                     f"{g('tt_over_rr_diffusive', 2)} | {g('phi_at_paper_ratio')} | {g('rt_for_paper_phi', 2)} |")
    return head + "\n".join(lines) + "\n"


def main(argv=None) -> int:
    """Tabulate the runs given and print (and with --out write) the Markdown table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", type=Path, metavar="RUN_DIR")
    ap.add_argument("--alpha-min", type=float, default=0.8,
                    help="smallest MSD exponent over the fit window counted as diffusive (default 0.8)")
    ap.add_argument("--out", type=Path, help="also write the table here (Markdown)")
    args = ap.parse_args(argv)
    if not 0.0 < args.alpha_min < 1.0:
        raise SystemExit(f"--alpha-min must lie in (0, 1), got {args.alpha_min}")
    rows = []
    for d in args.runs:
        a = d / "analysis"
        if not (a / "diffusivity.csv").exists() or not (a / "phi_min.csv").exists():
            raise SystemExit(f"{d}: no analysis/diffusivity.csv or analysis/phi_min.csv (run `couette analyze` first)")
        row = caging_row(pd.read_csv(a / "diffusivity.csv"), pd.read_csv(a / "phi_min.csv"),
                         load_run_config(str(d / "run.yaml")), args.alpha_min)
        rows.append(dict(setting=setting_of(d), run=d.name, **row))
    tab = pooled(pd.DataFrame(rows))
    text = markdown(tab, args.alpha_min)
    print(text)
    if args.out:
        made = made_by("benchmarks/phi_min_caging.py", argv or sys.argv[1:])
        runs = ", ".join(sorted(r["run"] for r in rows))
        args.out.write_text(f"# φ_min over diffusive bins against caged ones\n\n{made}\n\nRuns: {runs}.\n\n{text}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
