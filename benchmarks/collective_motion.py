"""How much of D_theta_theta is collective motion, and how far along the flow the velocity fluctuations correlate.

The tangential MSD with the instantaneous mean motion of each radial bin (optionally of each bin-and-sector
cell) removed is set against the paper's time-averaged flow removal.

    python benchmarks/collective_motion.py RUN_DIR [RUN_DIR ...] [--sectors 1 8] [--results FILE.md]

Why: band's D_tt/rate is 20-40% above the paper's while D_rr/rate agrees within 20%. The paper removes the
time-averaged mean flow v(r) (Fig. 3) from every step; a band whose layers speed up and slow down together
(stick-slip of the whole ring, or of a sector of it) adds that common motion to every grain's tangential
displacement, and the estimator counts it as diffusion. Here each step's flow-removed tangential displacement
(postproc.msd.polar_coordinates, "current") has the mean over the grains in the same cell at that step
subtracted (cells: the unit radial bins, whole ring, or split into --sectors equal angular sectors), and the
MSD slope over 5-30 s is fitted as the analysis does (postproc.msd.compute_msd, postproc.diffusion). The
difference from the paper's estimator is the collective part of D_tt. Radial displacements are left as they are
(the ring-wide radial mean is zero by symmetry; bins are assigned by r as in the analysis).

Each cell's own grain is part of its mean: for independent grains that lowers D by the factor 1 - 1/n_cell
(n_cell the mean number of grains per occupied cell and step; a unit bin of band holds ~400 grains over the ring,
~50 per sector of 8). Numbers: the
per-bin mean of D/rate over 2 <= r < 7.5 d and the least-squares slope through 0 over bins r >= 2 d in the flow,
as the report's headlines. The second table is the equal-time pair correlation of the grains' step velocities
(tangential with the flow removed, and radial) against their arc separation along the flow, within one radial
bin (streamwise_correlation). Prints Markdown tables and writes them to --results (the figure beside it) when
given. A benchmark, not a test.
"""
from __future__ import annotations

import argparse
import shlex
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from postproc import io as pio
from postproc.binning import bin_edges
from postproc.diffusion import diffusivity_table
from postproc.msd import compute_msd, polar_coordinates
from postproc.profile import velocity_profile
from postproc.provenance import head_commit
from postproc.shear_scaling import fit_shear_scaling
from postproc.tables import annulus_gap

ROOT = Path(__file__).resolve().parents[1]
BAND_R = (2.0, 7.5)  # the report's per-bin window, d (r_lo >= 2, bin centre < 7.5)
ARCS = (1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 140.0)  # separations tabled, d (half the ring is 141-150 d)


def read_run(run: Path):
    """The run's flowing grains as Tracks and its annulus gap.

    Parameters
    ----------
    run : pathlib.Path
        A finished run directory (run.yaml, trajectory, topology).

    Returns
    -------
    tuple
        (Tracks with r in d, theta in rad, frame_dt in s; R_o - R_i in d).
    """
    tr, cfg = pio.read_run_tracks(run)
    return tr, annulus_gap(cfg)


def remove_cell_means(pc: dict, theta: np.ndarray, edges: np.ndarray, sectors: int) -> tuple[dict, float]:
    """Polar coordinates whose tangential steps have, at every step, the mean step of their cell removed.

    Cells are (radial bin of the step's start, angular sector of the step's start); bins follow
    postproc.binning.digitize (edges[i] <= r < edges[i+1]).

    Parameters
    ----------
    pc : dict
        postproc.msd.polar_coordinates output: r, s (cumulative tangential path, flow removed), valid; d.
    theta : numpy.ndarray
        (frames, grains) angles, rad (finite).
    edges : numpy.ndarray
        Radial bin edges, d.
    sectors : int
        Equal angular sectors per bin, >= 1 (1: the whole ring).

    Returns
    -------
    tuple
        (a copy of pc with the new s, d; n_cell, the mean number of grains per occupied cell and step: for
        independent grains the removal scales every step's variance by 1 - 1/n over the grain's cell, on average
        over grains exactly 1 - 1/n_cell).
    """
    ds = np.diff(pc["s"], axis=0)  # (T-1, G) flow-removed tangential steps, d
    ok = pc["valid"][1:] & pc["valid"][:-1]
    b = np.digitize(pc["r"][:-1], edges) - 1
    nb = len(edges) - 1
    sec = np.floor(np.mod(theta[:-1], 2 * np.pi) / (2 * np.pi / sectors)).astype(np.int64) % sectors
    cell = np.where(ok & (b >= 0) & (b < nb), b * sectors + sec, -1)
    n_cells = nb * sectors
    key = np.where(cell >= 0, np.arange(ds.shape[0])[:, None] * n_cells + cell, ds.shape[0] * n_cells)
    size = ds.shape[0] * n_cells + 1
    tot = np.bincount(key.ravel(), weights=np.where(cell >= 0, ds, 0.0).ravel(), minlength=size)
    cnt = np.bincount(key.ravel(), minlength=size).astype(np.float64)
    mean = np.where(cnt > 0, tot / np.maximum(cnt, 1), 0.0)
    mean[-1] = 0.0
    ds_new = ds - mean[key]
    s = np.zeros_like(pc["s"])
    np.cumsum(ds_new, axis=0, out=s[1:])
    n = cnt[:-1]
    out = {k: v for k, v in pc.items() if k != "s"}
    out["s"] = s
    return out, float(n.sum() / np.count_nonzero(n))


def streamwise_correlation(pc: dict, theta: np.ndarray, edges: np.ndarray, frame_dt: float, r_max: float = 10.0,
                           n_cells: int = 512, component: str = "s") -> pd.DataFrame:
    """Equal-time correlation of two grains' step velocities in one radial bin against their arc separation.

    Pairs of distinct grains in the same bin at the same step, all steps pooled; component "s" is the
    flow-removed tangential velocity, "r" the radial one. The raw products are averaged (the velocities' mean,
    ~0 once the flow is removed, is not subtracted) and divided by the bin's <v^2>. Grains are put into n_cells
    equal angular cells per bin at each step's start; the pair sums at each cell separation come from circular
    FFT correlations of the cells' velocity sums and counts (pairs resolved to one cell, 2 pi R / n_cells), with
    each grain's pairing with itself taken out of separation 0.

    Parameters
    ----------
    pc : dict
        postproc.msd.polar_coordinates output (r, s in d; valid; _ri = R_i in d).
    theta : numpy.ndarray
        (frames, grains) angles, rad (finite).
    edges : numpy.ndarray
        Radial bin edges, d.
    frame_dt : float
        Time between frames, s.
    r_max : float
        Bins with 0 <= r_lo and r_hi <= r_max (d) are tabled.
    n_cells : int
        Angular cells around the ring (even).
    component : str
        "s" (tangential) or "r" (radial).

    Returns
    -------
    pandas.DataFrame
        r_lo, r_hi (d), arc (d: the separation's arc length at the bin's mean R), correlation (the pair correlation
        over the bin's <v^2>, dimensionless), pairs (at separation n_cells/2 each pair is counted twice); one row
        per bin and separation 0..n_cells/2.

    Raises
    ------
    ValueError
        For an unknown component, or when no bin lies in 0 <= r <= r_max.
    """
    if component not in ("s", "r"):
        raise ValueError(f"component must be 's' (tangential) or 'r' (radial); got {component!r}")
    ds = np.diff(pc[component], axis=0) / frame_dt  # (T-1, G) velocity, d/s
    ok = pc["valid"][1:] & pc["valid"][:-1]
    b = np.digitize(pc["r"][:-1], edges) - 1
    keep = np.nonzero((edges[1:] <= r_max + 1e-9) & (edges[:-1] >= 0))[0]
    if not keep.size:
        raise ValueError(f"r_max = {r_max} d: no radial bin lies in 0 <= r <= r_max (edges {edges[0]}..{edges[-1]} d)")
    nb = int(keep.max()) + 1 if keep.size else 0
    sel = ok & (b >= 0) & (b < nb)
    c = np.floor(np.mod(theta[:-1], 2 * np.pi) / (2 * np.pi / n_cells)).astype(np.int64) % n_cells
    t = np.broadcast_to(np.arange(ds.shape[0])[:, None], ds.shape)
    key = ((t[sel] * nb + b[sel]) * n_cells + c[sel])
    size = ds.shape[0] * nb * n_cells
    S = np.bincount(key, weights=ds[sel], minlength=size).reshape(ds.shape[0], nb, n_cells)
    N = np.bincount(key, minlength=size).astype(np.float64).reshape(S.shape)

    def circular(x):  # sum over steps of the circular autocorrelation along the cells, (nb, n_cells)
        f = np.fft.rfft(x, axis=-1)
        return np.fft.irfft(f * np.conj(f), n=n_cells, axis=-1).sum(axis=0)

    SS, NN = circular(S), circular(N)
    self_v2 = np.bincount(b[sel], weights=ds[sel] ** 2, minlength=nb)
    self_n = np.bincount(b[sel], minlength=nb).astype(np.float64)
    SS[:, 0] -= self_v2
    NN[:, 0] -= self_n
    R = np.bincount(b[sel], weights=pc["r"][:-1][sel], minlength=nb) / np.maximum(self_n, 1) + pc["_ri"]
    half = n_cells // 2 + 1
    rows = []
    for k in keep:
        v2 = self_v2[k] / max(self_n[k], 1)
        with np.errstate(invalid="ignore", divide="ignore"):
            corr = SS[k, :half] / NN[k, :half] / v2
        rows.append(pd.DataFrame(dict(r_lo=edges[k], r_hi=edges[k + 1], arc=np.arange(half) * 2 * np.pi * R[k] / n_cells,
                                      correlation=corr, pairs=np.rint(NN[k, :half]).astype(np.int64))))
    return pd.concat(rows, ignore_index=True)


def headlines(diff: pd.DataFrame, gap: float) -> dict:
    """The report's D/rate headlines from a diffusivity table.

    Parameters
    ----------
    diff : pandas.DataFrame
        postproc.diffusion.diffusivity_table output (D in d^2/s, shear_rate in 1/s, r_lo, r_hi in d).
    gap : float
        R_o - R_i, d: slopes use the bins inside the flow.

    Returns
    -------
    dict
        D_rr_binmean, D_tt_binmean (per-bin means of D/rate over BAND_R), D_rr_slope, D_tt_slope (least squares
        through 0 over 2 <= r <= gap), d^2.
    """
    centre = 0.5 * (diff["r_lo"] + diff["r_hi"])
    band = (diff["r_lo"] >= BAND_R[0] - 1e-9) & (centre < BAND_R[1]) & (diff["shear_rate"] > 0)
    fits = fit_shear_scaling(diff[diff["r_hi"] <= gap + 1e-9]).set_index("component")
    return dict(D_rr_binmean=float((diff.loc[band, "D_rr"] / diff.loc[band, "shear_rate"]).mean()),
                D_tt_binmean=float((diff.loc[band, "D_tt"] / diff.loc[band, "shear_rate"]).mean()),
                D_rr_slope=float(fits.loc["rr", "k"]), D_tt_slope=float(fits.loc["tt", "k"]))


def measure(run: Path, sectors: list[int], fit_window=(5.0, 30.0)) -> tuple[list[dict], pd.DataFrame]:
    """D/rate with each estimator and the streamwise correlations of one run.

    Parameters
    ----------
    run : pathlib.Path
        A finished run directory.
    sectors : list of int
        Angular sectors per cell of each cell-mean removal (>= 1).
    fit_window : tuple of float
        MSD fit window, s (the analysis's 5-30 s).

    Returns
    -------
    tuple
        (rows: one dict per estimator, the paper's time-averaged flow removal first, with headlines' keys,
        n_cell, cpu_s, D_tt_binmean_change and ratio_binmean; the streamwise_correlation table of both
        components with run and component columns).
    """
    tr, gap = read_run(run)
    edges = bin_edges(tr.r, 1.0)
    prof = velocity_profile(tr, edges=edges)
    pc = polar_coordinates(tr, prof, "current")
    th = np.where(np.isfinite(tr.theta), tr.theta, 0.0)
    rows = []
    for label, sec in [("time-averaged flow (paper's)", None)] + [(f"instantaneous mean of bin x {k} sector(s)", k)
                                                                   for k in sectors]:
        c0 = time.process_time()
        p, n_cell = (pc, np.nan) if sec is None else remove_cell_means(pc, th, edges, sec)
        res = compute_msd(tr, edges=edges, flow_removal="current", profile=prof, pc=p)
        diff = diffusivity_table(res, fit_window, prof, n_boot=0)
        rows.append(dict(run=run.name, removed=label, n_cell=n_cell, **headlines(diff, gap),
                         cpu_s=time.process_time() - c0))
    base = rows[0]
    for row in rows:
        row["D_tt_binmean_change"] = row["D_tt_binmean"] / base["D_tt_binmean"] - 1
        row["ratio_binmean"] = row["D_tt_binmean"] / row["D_rr_binmean"]
    corr = pd.concat([streamwise_correlation(pc, th, edges, tr.frame_dt, component=c).assign(component=name)
                      for c, name in (("s", "tangential"), ("r", "radial"))], ignore_index=True)
    corr.insert(0, "run", run.name)
    return rows, corr


def correlation_at(corr: pd.DataFrame, arcs=ARCS, r_los=(0.0, 2.0, 5.0)) -> pd.DataFrame:
    """The streamwise correlations of some bins at given arc separations.

    Parameters
    ----------
    corr : pandas.DataFrame
        measure's correlation table (run, component, r_lo, arc in d, correlation).
    arcs : sequence of float
        Separations, d (NaN past half the ring).
    r_los : sequence of float
        Lower edges of the bins tabled, d.

    Returns
    -------
    pandas.DataFrame
        One row per run, component and bin; one column per separation.
    """
    rows = []
    for (run, comp, r_lo), g in corr[corr["r_lo"].isin(r_los)].groupby(["run", "component", "r_lo"], sort=False):
        g = g[g["arc"] > 0]
        rows.append({"run": run, "velocity": comp, "bin": f"{r_lo:g}-{r_lo + 1:g} d",
                     **{f"{a:g} d": float(np.interp(a, g["arc"], g["correlation"], right=np.nan)) for a in arcs}})
    return pd.DataFrame(rows)


def figure(corr: pd.DataFrame, path: Path, r_lo: float = 2.0) -> None:
    """Draw the streamwise correlation against arc separation for one bin of every run.

    Parameters
    ----------
    corr : pandas.DataFrame
        measure's correlation table.
    path : pathlib.Path
        The PNG written.
    r_lo : float
        Lower edge of the bin drawn, d; tangential velocities solid, radial dashed.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(9.6, 4.4))
    for k, (run, g) in enumerate(corr[corr["r_lo"] == r_lo].groupby("run", sort=False)):
        for comp, ls in (("tangential", "-"), ("radial", "--")):
            h = g[(g["component"] == comp) & (g["arc"] > 0)]
            ax.plot(h["arc"], h["correlation"], ls=ls, color=f"C{k % 10}", lw=1.1,
                    label=run if comp == "tangential" else None)
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.set_xscale("log")
    ax.set_xlabel("arc separation along the flow (d)")
    ax.set_ylabel(r"$\langle \delta v_i \delta v_j \rangle / \langle \delta v^2 \rangle$")
    ax.set_title(f"velocity fluctuations, same bin {r_lo:g} < r < {r_lo + 1:g} d, equal time "
                 "(solid: tangential, dashed: radial)", fontsize=10)
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    """Measure every run given, print the tables, write them (and the figure) to --results; returns 0."""
    argv = list(sys.argv[1:] if argv is None else argv)
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("runs", nargs="+", type=Path, help="finished run directories (run.yaml, trajectory)")
    p.add_argument("--sectors", nargs="+", type=int, default=[1, 8], help="angular sectors per cell (>= 1)")
    p.add_argument("--results", type=Path, default=None,
                   help="write the Markdown tables here, and the figure beside it (same name, .png)")
    args = p.parse_args(argv)
    if any(k < 1 for k in args.sectors):
        p.error(f"--sectors: each must be >= 1; got {args.sectors}")
    for run in args.runs:
        if not (run / "run.yaml").is_file():
            p.error(f"{run}: no run.yaml (not a finished run directory)")
    measured = [measure(run, args.sectors) for run in args.runs]
    tab = pd.DataFrame([row for rows, _ in measured for row in rows])
    corr = pd.concat([c for _, c in measured], ignore_index=True)
    commit = head_commit()
    md = (f"<!-- commit {commit}; python benchmarks/collective_motion.py {shlex.join(argv)} -->\n\n"
          "D/rate (d^2) with each estimator:\n\n" + tab.to_markdown(index=False, floatfmt=".4g")
          + "\n\nStreamwise correlation of the velocities (tangential: flow removed; equal time, same bin), at "
          "arc separations:\n\n"
          + correlation_at(corr).to_markdown(index=False, floatfmt=".3f") + "\n")
    print(md)
    if args.results:
        args.results.write_text(md)
        figure(corr, args.results.with_suffix(".png"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
