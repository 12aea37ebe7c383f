"""`couette analyze`: every measurement of the paper on one trajectory, written as tidy CSV tables.

Tables in --out DIR (lengths in d, times in s, r from the wheel surface, theta-hat along the wheel's
motion, phi from r-hat toward theta-hat):
  profile.csv         v_theta(r), shear rate, resolvable window (postproc.profile)
  profile_fit.csv     the paper's exponential / gaussian / tail fits
  msd.csv             MSDs per (bin, lag) (postproc.msd)
  diffusivity.csv     D_rr, D_tt, D_rt from MSD slopes with bootstrap CIs (postproc.diffusion)
  diffusivity_gk.csv  the same from Green-Kubo integrals (postproc.greenkubo)
  vacf.csv            velocity correlations and running integrals per (bin, lag)
  angles.csv          D_phiphi(phi) per bin (postproc.angles)
  phi_min.csv         angle of minimum diffusivity per bin, parabola fit and exact, with CIs
  shear_fits.csv      D = k shear_rate fits through the origin
  flow_profile.csv    profile.csv on --flow-bin-width bins: the angular velocity "current" removal interpolates
  diffusivity_boot.csv, diffusivity_gk_boot.csv  the joint bootstrap tensors behind the MSD and Green-Kubo CIs
                      (one row per resample and bin; postproc.bootstrap.samples_table)
"""
from __future__ import annotations

import argparse
import json
import os
import time

import pandas as pd

from . import io as pio
from . import msd as pmsd
from .analysis import (
    AnalysisParameters,
    DiffusionAngles,
    GreenKubo,
    PolarMSD,
    VelocityProfile,
    as_source,
    run_together,
    shear_fits,
)
from .bootstrap import samples_table
from .provenance import code_commit
from .streaming import DCDSource
from .threads import default_threads, thread_limit


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add the `analyze` sub-command to an argparse subparsers object.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The CLI's subparsers (couette's).

    Returns
    -------
    argparse.ArgumentParser
        The `analyze` parser (its func is run_analyze).
    """
    p = subparsers.add_parser(
        "analyze", help="measure v(r), MSDs, D tensors, Green-Kubo, D_phiphi on a trajectory",
        description=__doc__.splitlines()[0])
    p.add_argument("trajectory", nargs="?", metavar="TRAJ",
                   help="trajectory (.dcd, .dump/.lammpstrj, .csv); default: the config's `trajectory`")
    p.add_argument("--topology", metavar="DATA", help="LAMMPS data file (needed for .dcd)")
    p.add_argument("--config", metavar="RUN.yaml", help="run.yaml with center, wheel_radius, diameter, frame_dt, "
                   "sense, flow_types, trajectory, topology (flags override)")
    p.add_argument("--center", nargs=2, type=float, metavar=("X", "Y"), help="wheel centre (trajectory units)")
    p.add_argument("--wheel-radius", type=float, metavar="R", help="R_i, the wheel surface (trajectory units)")
    p.add_argument("--diameter", type=float, metavar="D", help="mean grain diameter d (trajectory units; default 1)")
    p.add_argument("--frame-dt", type=float, metavar="DT", help="paper seconds between frames")
    p.add_argument("--sense", type=int, choices=(1, -1), help="+1 wheel turns counter-clockwise, -1 clockwise")
    p.add_argument("--types", nargs="+", metavar="T", help="atom types of flowing grains (default: all, or config flow_types)")
    p.add_argument("--bin-width", type=float, default=1.0, metavar="W", help="radial bin width in d (default 1)")
    p.add_argument("--flow-bin-width", type=float, default=0.125, metavar="W",
                   help="bin width of the angular-velocity profile that 'current' flow removal interpolates, d "
                        "(default 0.125; see postproc.analysis.AnalysisParameters)")
    p.add_argument("--fit-window", nargs=2, type=float, default=(5.0, 30.0), metavar=("T0", "T1"),
                   help="MSD fit window in s (default 5 30)")
    p.add_argument("--gk-window", nargs=2, type=float, default=(85.0, 185.0), metavar=("T0", "T1"),
                   help="Green-Kubo plateau window in s (default 85 185; detected when the run is shorter)")
    p.add_argument("--flow-removal", choices=pmsd.FLOW_REMOVAL, default="current",
                   help="mean-flow removal for MSDs (default current)")
    p.add_argument("--max-lag-time", type=float, default=100.0, metavar="T",
                   help="longest MSD lag, s (default 100, at least twice the fit window end; "
                        "give the run length for all lags)")
    p.add_argument("--n-boot", type=int, default=200, help="bootstrap resamples for CIs (default 200)")
    p.add_argument("--seed", type=int, default=0, help="random seed for the bootstrap")
    p.add_argument("--threads", type=int, default=None, metavar="N",
                   help="threads of every pass (the correlation kernel, the grain blocks of the profile, polar "
                        "coordinates and trajectory conversion), >= 1 (default: the CPUs this process may use, at "
                        "most 4; the tables do not depend on it)")
    p.add_argument("--engine", choices=("fast", "mdanalysis"), default="fast", help="dump text parser")
    p.add_argument("--out", required=True, metavar="DIR", help="output directory")
    p.set_defaults(func=run_analyze)
    return p


def resolve_geometry(args, cfg: dict) -> dict:
    """Trajectory, topology and geometry from a run.yaml dict and the flags (flags win).

    ValueError naming a missing field.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed `couette analyze` flags.
    cfg : dict
        The run.yaml (io.load_run_config), or {}.

    Returns
    -------
    dict
        trajectory, topology (paths), center (x, y), wheel_radius, diameter (trajectory length units),
        frame_dt (s), sense (+1 / -1), types.
    """
    pick = lambda flag, key, default=None: flag if flag is not None else cfg.get(key, default)  # noqa: E731
    g = dict(
        trajectory=pick(args.trajectory, "trajectory"),
        topology=pick(args.topology, "topology"),
        center=pick(args.center, "center"),
        wheel_radius=pick(args.wheel_radius, "wheel_radius"),
        diameter=pick(args.diameter, "diameter", 1.0),
        frame_dt=pick(args.frame_dt, "frame_dt"),
        sense=int(pick(args.sense, "sense", 1)),
        types=pick(args.types, "flow_types"),
    )
    if g["trajectory"] is None:
        raise ValueError("trajectory: give TRAJ or a --config with `trajectory`")
    if g["center"] is None or g["wheel_radius"] is None:
        raise ValueError("center / wheel_radius: give --config RUN.yaml or --center X Y --wheel-radius R")
    if g["frame_dt"] is None:
        raise ValueError("frame_dt: give --frame-dt DT (s, > 0) or a config with frame_dt")
    g["center"] = [float(c) for c in g["center"]]
    g["wheel_radius"] = float(g["wheel_radius"])
    g["diameter"] = float(g["diameter"])
    g["frame_dt"] = float(g["frame_dt"])
    return g


def resolve_inputs(args) -> dict:
    """Merge --config with flags (flags win); check every geometry field and the analysis windows.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed `couette analyze` flags (windows in s, bin width in d).

    Returns
    -------
    dict
        As resolve_geometry (lengths in trajectory units, frame_dt in s).
    """
    g = resolve_geometry(args, pio.load_run_config(args.config) if args.config else {})
    t0, t1 = args.fit_window
    if not (0 <= t0 < t1):
        raise ValueError(f"fit_window: need 0 <= T0 < T1 (s), got {t0} {t1}")
    g0, g1 = args.gk_window
    if not (0 <= g0 < g1):
        raise ValueError(f"gk_window: need 0 <= T0 < T1 (s), got {g0} {g1}")
    if not (args.bin_width > 0):
        raise ValueError(f"bin_width must be > 0 d (paper: 1 or 0.5), got {args.bin_width}")
    if not (args.flow_bin_width > 0):
        raise ValueError(f"flow_bin_width must be > 0 d (default 0.125), got {args.flow_bin_width}")
    if args.n_boot < 0:
        raise ValueError(f"n_boot must be >= 0, got {args.n_boot}")
    return g


def analyze(tracks, out: str, bin_width=1.0, fit_window=(5.0, 30.0), gk_window=(85.0, 185.0),
            flow_removal="current", max_lag=None, n_boot=200, seed=0, chunk_bytes=None, threads=None,
            flow_bin_width=0.125) -> dict:
    """Run every measurement on `tracks` (postproc.analysis classes) and write the tables into `out`.

    Also writes analysis.json (parameters, sizes, per-stage wall seconds).

    Parameters
    ----------
    tracks : Tracks or streaming source
        The trajectory (a DCDSource streams a DCD over grain chunks).
    out : str
        Output directory (made if missing).
    bin_width : float
        Width of the r bins, d.
    fit_window : (float, float)
        MSD-slope fit window, s.
    gk_window : (float, float)
        Green-Kubo plateau window, s.
    flow_removal : str
        "current", "initial" or "none".
    max_lag : int or None
        Longest MSD lag, frames.
    n_boot : int
        Bootstrap resamples for the CIs.
    seed : int
        Random seed of the bootstrap.
    chunk_bytes : float or None
        Working memory per grain chunk, bytes (default the source's, streaming.DEFAULT_CHUNK_BYTES).
    threads : int or None
        Threads of every pass inside (postproc.threads.thread_limit: the correlation kernel and the grain blocks;
        default: the CPUs this process may use, at most 4; the tables do not depend on it).
    flow_bin_width : float
        Bin width of the profile that "current" flow removal interpolates, d (AnalysisParameters.flow_bin_width).

    Returns
    -------
    dict
        {table name: pandas.DataFrame}, the tables written (lengths in d, times in s, D in d^2/s).
    """
    with thread_limit(threads):  # every pass inside, not only the kernel (postproc.threads)
        params = AnalysisParameters(bin_width=bin_width, flow_bin_width=flow_bin_width, fit_window=tuple(fit_window), gk_window=tuple(gk_window),
                                    flow_removal=flow_removal, max_lag=max_lag, n_boot=n_boot, seed=seed, threads=threads)
        os.makedirs(out, exist_ok=True)
        src = as_source(tracks, chunk_bytes=chunk_bytes)
        prof = VelocityProfile(src, params).run()  # for a DCD source, also the conversion to polar coordinates
        msd = PolarMSD(src, params, profile=prof)
        gk = GreenKubo(src, params, profile=prof)
        run_together(msd, gk)  # one pass over the grain chunks
        t = time.perf_counter()
        ang = DiffusionAngles(msd).run()
        timings = dict(profile=prof.seconds, msd=msd.seconds, green_kubo=gk.seconds, angles=time.perf_counter() - t)
        tables = dict(profile=prof.results.profile, msd=msd.results.msd, profile_fit=pd.DataFrame([prof.results.fit]),
                      diffusivity=msd.results.diffusivity, diffusivity_gk=gk.results.diffusivity, vacf=gk.results.vacf,
                      angles=ang.results.angles, phi_min=ang.results.phi_min, shear_fits=shear_fits(msd, gk))
        from .guards import flag_tables  # noqa: PLC0415

        flag_tables(tables)  # thin bins and negative D: a flag column and a warning, never a silent table
        tables["diffusivity_boot"] = samples_table(msd.results.diffusivity, msd.results.samples)  # joint resamples
        tables["diffusivity_gk_boot"] = samples_table(gk.results.diffusivity, gk.results.samples)
        tables["flow_profile"] = prof.results.flow_profile  # what "current" removal interpolated
        t = time.perf_counter()
        for name, df in tables.items():
            df.to_csv(os.path.join(out, f"{name}.csv"), index=False)
        timings["write"] = time.perf_counter() - t
        with open(os.path.join(out, "analysis.json"), "w") as fh:
            json.dump(dict(n_frames=src.n_frames, n_grains=src.n_grains, frame_dt=src.frame_dt,
                           wheel_radius=src.wheel_radius, bin_width=bin_width, flow_bin_width=flow_bin_width,
                           fit_window=list(fit_window),
                           gk_window=list(gk_window), flow_removal=flow_removal, n_boot=n_boot, seed=seed,
                           n_chunks=len(src.slices()), threads=threads or default_threads(), timings_s=timings,
                           source=src.meta.get("source"), commit=code_commit()), fh, indent=1, default=str)
        return tables


def read_source(g: dict, engine: str = "fast"):
    """The trajectory of resolved inputs: a streaming.DCDSource for a DCD, Tracks for any other format.

    A DCD with its topology keeps its float32 x, y (polar Tracks built per grain chunk); any other format is
    read whole.

    Parameters
    ----------
    g : dict
        resolve_inputs's dict (lengths in trajectory units, frame_dt in s).
    engine : str
        Dump text parser: "fast" or "mdanalysis".

    Returns
    -------
    DCDSource or Tracks
        The trajectory.
    """
    geo = dict(center=g["center"], wheel_radius=g["wheel_radius"], frame_dt=g["frame_dt"], diameter=g["diameter"],
               sense=g["sense"], types=g["types"])
    if pio.trajectory_format(g["trajectory"]) == "dcd" and g["topology"] is not None:
        return DCDSource(g["trajectory"], g["topology"], **geo)
    return pio.read_tracks(g["trajectory"], g["topology"], engine=engine, **geo)


def run_analyze(args) -> int:
    """Entry point of `couette analyze` (see add_parser).

    Parameters
    ----------
    args : argparse.Namespace
        Parsed flags.

    Returns
    -------
    int
        0 on success (errors raise).
    """
    g = resolve_inputs(args)
    if args.threads is not None and args.threads < 1:  # before the trajectory is read
        raise ValueError(f"--threads must be >= 1, got {args.threads}")
    from .heap import keep_freed_memory  # noqa: PLC0415

    keep_freed_memory()  # batches reuse freed memory instead of faulting it in again (postproc.heap)
    t = time.perf_counter()
    with thread_limit(args.threads):  # the reading and the checks convert positions in grain blocks on threads
        tracks = read_source(g, args.engine)
        t_read = time.perf_counter() - t
        from .guards import check_tracks  # noqa: PLC0415

        check_tracks(tracks, tuple(args.fit_window), g["trajectory"])  # wrong geometry, aliasing, ids, too short
    if not (args.max_lag_time > 0):
        raise ValueError(f"max_lag_time must be > 0 s, got {args.max_lag_time}")
    max_lag = int(round(args.max_lag_time / g["frame_dt"]))
    analyze(tracks, args.out, bin_width=args.bin_width, fit_window=tuple(args.fit_window),
            gk_window=tuple(args.gk_window), flow_removal=args.flow_removal, max_lag=max_lag,
            n_boot=args.n_boot, seed=args.seed, threads=args.threads, flow_bin_width=args.flow_bin_width)
    print(f"couette analyze: {tracks.n_grains} grains x {tracks.n_frames} frames read in {t_read:.2f} s; "
          f"tables in {args.out}")
    return 0
