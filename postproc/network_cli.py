"""`couette forces` (force network, §V) and `couette events` (Lévy flights and vortices, §VII).

forces RUN_DIR_or_CONTACTS [--config RUN.yaml] --out DIR writes (lengths d, times s, angles deg
from r-hat toward theta-hat):
  chains_r.csv       strong-network orientation per radial bin, pooled over snapshots, bootstrap CIs
                     (postproc.forces.R_TABLE_COLUMNS)
  chains_t.csv       the same per snapshot (T_TABLE_COLUMNS)
  image_angles.csv   the paper's image method per snapshot next to the fabric angle (IMAGE_COLUMNS)
  forces.json        time statistics of the chain angle, inputs, and with --analysis the chain-diffusion verdict
  walk_diffusivity.csv  (with --analysis and --walk) the paper's random walk's D tensor
events TRAJ_or_RUN_DIR [--topology DATA] [--config RUN.yaml] --out DIR writes:
  levy_tails.csv     power-law tail fits per window and component (postproc.events.TAIL_COLUMNS)
  levy_trajectories.csv  Fig. 19C: tangential displacement vs time, raw and 5 s running mean
  vortices.csv       vortex detections per sliding window (VORTEX_COLUMNS + vortex)
  vortex_tracks.csv  linked vortices: lifetime, size, sense (TRACK_COLUMNS)
  events.json        counts, the vortex false-alarm rate (shuffled displacements) and settings
"""
from __future__ import annotations

import argparse
import json
import os

import numpy as np

from inputs.rundir import RunDir


def _range(name, v, lo=None):
    if v is None:
        return None
    a, b = (float(x) for x in v)
    if not (np.isfinite(a) and np.isfinite(b) and a < b) or (lo is not None and a < lo):
        raise ValueError(f"{name} must be LO HI with {'' if lo is None else f'{lo} <= '}LO < HI, got {a} {b}")
    return a, b


def _pos(name, v, allow_zero=False, allowed="> 0"):
    if v is None:
        return v
    if not (np.isfinite(v) and (v > 0 or (allow_zero and v == 0))):
        raise ValueError(f"{name} must be {allowed}, got {v}")
    return v


def add_parser(subparsers) -> None:
    """Add the `forces` and `events` sub-commands to the `couette` parser.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The `couette` sub-parsers that get `forces` and `events`.
    """
    p = subparsers.add_parser("forces", help="strong force network: chain orientation vs r and time, fabric, "
                              "synthetic photoelastic image angle, phi_min vs chains (paper §V)",
                              description=__doc__.splitlines()[0])
    p.add_argument("run", metavar="RUN_DIR_or_CONTACTS", help="run directory or its contacts.dump")
    p.add_argument("--config", metavar="RUN.yaml", help="run.yaml (default: the one in/next to RUN)")
    p.add_argument("--out", required=True, metavar="DIR", help="output directory")
    p.add_argument("--bin-width", type=float, default=1.0, metavar="W", help="radial bin width in d (default 1)")
    p.add_argument("--r-range", nargs=2, type=float, metavar=("LO", "HI"),
                   help="contact-point r range (d) for the per-snapshot angle (default all)")
    p.add_argument("--include-walls", action="store_true", help="count grain-tooth contacts in the fabric")
    p.add_argument("--no-image", action="store_true", help="skip the synthetic photoelastic image method")
    p.add_argument("--px-per-d", type=float, default=10.0, help="image resolution, pixels per d (default 10; paper ~20)")
    p.add_argument("--fringe-stress", type=float, help="photoelastic fringe stress C (force/d; default 2 x q90 of "
                   "the principal stress difference)")
    p.add_argument("--strip", type=float, metavar="R_MAX", help="unwrapped strip width in d (default the gap)")
    p.add_argument("--acf-threshold", type=float, default=0.2, help="autocorrelation lobe level (0-1, default 0.2)")
    p.add_argument("--acf-window", type=float, default=4.0, help="autocorrelation lag radius in d (default 4)")
    p.add_argument("--analysis", metavar="DIR", help="`couette analyze` output (phi_min.csv, diffusivity.csv) "
                   "for the chain-diffusion verdict")
    p.add_argument("--walk", action="store_true", help="with --analysis: run the paper's random walk for D_rt")
    p.add_argument("--r-min", type=float, default=2.0, help="verdict pools bins with r >= R_MIN d (default 2)")
    p.add_argument("--n-boot", type=int, default=200, help="bootstrap resamples (default 200)")
    p.add_argument("--seed", type=int, default=0)
    p.set_defaults(func=run_forces)

    e = subparsers.add_parser("events", help="Lévy-like flights (tail fits, Fig. 19) and transient vortices "
                              "(Fig. 20) on a trajectory (paper §VII)", description=__doc__.splitlines()[0])
    e.add_argument("trajectory", metavar="TRAJ_or_RUN_DIR", help="trajectory (.dcd/.dump/.csv) or a run directory")
    e.add_argument("--topology", metavar="DATA", help="LAMMPS data file (for .dcd)")
    e.add_argument("--config", metavar="RUN.yaml", help="run.yaml with center, wheel_radius, frame_dt, ...")
    e.add_argument("--center", nargs=2, type=float, metavar=("X", "Y"))
    e.add_argument("--wheel-radius", type=float, metavar="R")
    e.add_argument("--diameter", type=float, metavar="D")
    e.add_argument("--frame-dt", type=float, metavar="DT")
    e.add_argument("--sense", type=int, choices=(1, -1))
    e.add_argument("--types", nargs="+", metavar="T", help="flowing grains' types (default config flow_types)")
    e.add_argument("--out", required=True, metavar="DIR")
    e.add_argument("--windows", nargs="+", type=float, default=[1.0, 5.0, 25.0], metavar="S",
                   help="displacement windows for the tail fits, s (default 1 5 25)")
    e.add_argument("--r-range", nargs=2, type=float, default=[2.5, 6.5], metavar=("LO", "HI"),
                   help="starting r of the grains in the tail fits, d (default 2.5 6.5)")
    e.add_argument("--smooth", type=float, default=5.0, help="running window for Fig. 19C, s (default 5)")
    e.add_argument("--vortex-window", type=float, default=25.0, help="vortex window, s (default 25)")
    e.add_argument("--vortex-step", type=float, default=5.0, help="sliding step of the vortex window, s (default 5)")
    e.add_argument("--n-sigma", type=float, default=3.0, help="vorticity threshold in robust std (default 3)")
    e.add_argument("--omega-min", type=float, default=0.2, help="vorticity floor per window (default 0.2 = 5.7 deg)")
    e.add_argument("--n-shuffle", type=int, default=5, help="shuffled-displacement fields per window for the "
                   "vortex false-alarm rate (default 5; 0 skips)")
    e.add_argument("--n-boot", type=int, default=200, help="bootstrap resamples for the KS p (default 200)")
    e.add_argument("--seed", type=int, default=0)
    e.set_defaults(func=run_events)


def _json(obj, path):
    def conv(o):
        if isinstance(o, (np.floating, np.integer)):
            return o.item()
        if isinstance(o, np.bool_):
            return bool(o)
        if isinstance(o, np.ndarray):
            return o.tolist()
        return str(o)

    with open(path, "w") as fh:
        json.dump(obj, fh, indent=1, default=conv)


def run_forces(args) -> int:
    """`couette forces`: chain orientation tables, image angles, forces.json and the chain-diffusion verdict.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed `couette forces` arguments (lengths in d, see its --help).

    Returns
    -------
    int
        0; chains_r.csv, chains_t.csv, forces.json (and image_angles.csv) are in --out.

    Raises
    ------
    ValueError
        When an argument is out of its range.
    FileNotFoundError
        When the run does not exist.
    """
    import pandas as pd

    from . import chain_diffusion
    from . import contacts as C
    from . import forces as F
    from . import image_method as IM

    _pos("bin_width", args.bin_width, allowed="> 0 d")
    _pos("px_per_d", args.px_per_d, allowed="> 0 pixels per d")
    _pos("fringe_stress", args.fringe_stress, allowed="> 0 (force/d)")
    _pos("strip", args.strip, allowed="> 0 d")
    _pos("acf_window", args.acf_window, allowed="> 0 d")
    if not (0 < args.acf_threshold < 1):
        raise ValueError(f"acf_threshold must be in (0, 1), got {args.acf_threshold}")
    if args.n_boot < 0:
        raise ValueError(f"n_boot must be >= 0, got {args.n_boot}")
    r_range = _range("r_range", args.r_range)
    if not os.path.exists(args.run):
        raise FileNotFoundError(f"run: no such file or directory {args.run}")
    rc = C.load_run_contacts(args.run, args.config)
    os.makedirs(args.out, exist_ok=True)
    tr = F.orientation_vs_r(rc.table, args.bin_width, n_boot=args.n_boot, seed=args.seed,
                            include_walls=args.include_walls)
    tt = F.orientation_vs_time(rc.table, r_range, n_boot=args.n_boot, seed=args.seed,
                               include_walls=args.include_walls)
    tr.to_csv(os.path.join(args.out, "chains_r.csv"), index=False)
    tt.to_csv(os.path.join(args.out, "chains_t.csv"), index=False)
    info = dict(source=rc.meta["contacts"], n_blocks=len(rc.times), n_contacts=len(rc.table),
                strong_fraction=float(rc.table["strong"].mean()), chain_angle=F.summary(tt))
    if not args.no_image:
        im = IM.image_angles(rc, tt, r_max=args.strip, px_per_d=args.px_per_d, fringe_stress=args.fringe_stress,
                            window=args.acf_window, threshold=args.acf_threshold)
        im.to_csv(os.path.join(args.out, "image_angles.csv"), index=False)
        p = np.deg2rad(im["phi_image_deg"].dropna().to_numpy())
        info["image_angle_mean_deg"] = float(F.wrap180(np.degrees(np.angle(np.exp(2j * p).mean())) / 2)) \
            if p.size else None
        info["image_minus_chain_deg"] = float(np.nanmean(F.wrap180(im["phi_image_deg"] - im["phi_chain_deg"])))
    if args.analysis:
        pm = pd.read_csv(os.path.join(args.analysis, "phi_min.csv"))
        diff = pd.read_csv(os.path.join(args.analysis, "diffusivity.csv"))
        walk = None
        if args.walk:
            prof = os.path.join(args.analysis, "profile.csv")
            walk = chain_diffusion.walk_reference(prof if os.path.exists(prof) else None, seed=args.seed)
            walk.to_csv(os.path.join(args.out, "walk_diffusivity.csv"), index=False)
        info["verdict"] = chain_diffusion.chain_diffusion_verdict(pm, tr, diff, walk, r_min=args.r_min,
                                                                  r_max=chain_diffusion.annulus_gap(rc.meta["config"]))
    _json(info, os.path.join(args.out, "forces.json"))
    ca = info["chain_angle"]
    print(f"couette forces: {len(rc.times)} snapshots, {len(rc.table)} contacts; strong-chain angle "
          f"{ca['phi_mean_deg']:.1f} +- {ca['phi_std_deg']:.1f} deg from r-hat; tables in {args.out}")
    return 0


def load_tracks(args):
    """Tracks for `couette events` from TRAJ (or a run directory) and --config / flags (flags win).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed `couette events` arguments: trajectory, config and the geometry flags.

    Returns
    -------
    Tracks
        The grains in the cell's polar frame (r in d, theta in rad, frame_dt in s).
    """
    from . import io as pio
    from .analyze import resolve_geometry

    traj, cfg_path = args.trajectory, args.config
    if os.path.isdir(traj):
        cfg_path = cfg_path or str(RunDir(traj).run_file)
        traj = None
    cfg = pio.load_run_config(cfg_path) if cfg_path else {}
    g = resolve_geometry(argparse.Namespace(**{**vars(args), "trajectory": traj}), cfg)
    return pio.read_tracks(g["trajectory"], g["topology"], center=g["center"], wheel_radius=g["wheel_radius"],
                           frame_dt=g["frame_dt"], diameter=g["diameter"], sense=g["sense"], types=g["types"])


def run_events(args) -> int:
    """`couette events`: Lévy-tail fits, Lévy trajectories, the vortex census and events.json.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed `couette events` arguments (windows and times in s, r_range in d, see its --help).

    Returns
    -------
    int
        0; levy_tails.csv, levy_trajectories.csv, vortices.csv, vortex_tracks.csv, events.json in --out.

    Raises
    ------
    ValueError
        When an argument is out of its range.
    """
    from . import events as E
    from . import vortices as V
    from .profile import velocity_profile

    for w in args.windows:
        _pos("windows", w, allowed="> 0 s")
    _pos("smooth", args.smooth, allow_zero=True, allowed=">= 0 s")
    _pos("vortex_window", args.vortex_window, allowed="> 0 s")
    _pos("vortex_step", args.vortex_step, allowed="> 0 s")
    _pos("n_sigma", args.n_sigma, allow_zero=True, allowed=">= 0")
    _pos("omega_min", args.omega_min, allow_zero=True, allowed=">= 0")
    if args.n_boot < 0:
        raise ValueError(f"n_boot must be >= 0, got {args.n_boot}")
    if args.n_shuffle < 0:
        raise ValueError(f"n_shuffle must be >= 0, got {args.n_shuffle}")
    r_range = _range("r_range", args.r_range)
    tracks = load_tracks(args)
    run_s = (tracks.n_frames - 1) * tracks.frame_dt
    if args.vortex_window > run_s:
        raise ValueError(f"vortex_window must be <= the run's length {run_s:g} s, got {args.vortex_window}")
    os.makedirs(args.out, exist_ok=True)
    prof = velocity_profile(tracks)
    tails = E.levy_tail_table(tracks, args.windows, r_range, prof, n_boot=args.n_boot, seed=args.seed)
    tails.to_csv(os.path.join(args.out, "levy_tails.csv"), index=False)
    lt = E.levy_trajectories(tracks, smooth_s=args.smooth)
    lt.to_csv(os.path.join(args.out, "levy_trajectories.csv"), index=False)
    det, trk = V.vortex_census(tracks, args.vortex_window, args.vortex_step, prof, n_sigma=args.n_sigma,
                               omega_min=args.omega_min)
    det.to_csv(os.path.join(args.out, "vortices.csv"), index=False)
    trk.to_csv(os.path.join(args.out, "vortex_tracks.csv"), index=False)
    null = V.vortex_null_rate(tracks, args.vortex_window, args.vortex_step, prof, n_shuffle=args.n_shuffle,
                              seed=args.seed, n_sigma=args.n_sigma, omega_min=args.omega_min) \
        if args.n_shuffle > 0 else None
    n_win = max(0, len(range(0, tracks.n_frames - int(round(args.vortex_window / tracks.frame_dt)),
                             max(1, int(round(args.vortex_step / tracks.frame_dt))))))
    info = dict(source=tracks.meta.get("source"), n_grains=tracks.n_grains, n_frames=tracks.n_frames,
                frame_dt=tracks.frame_dt, windows_s=list(args.windows), r_range=list(r_range),
                n_power_law=int(tails["power_law"].sum()), n_tail_fits=len(tails), n_vortex_windows=n_win,
                n_detections=len(det), n_vortices=len(trk),
                vortices_per_window=(len(det) / n_win) if n_win else None,
                null_detections_per_window=None if null is None else null["null_per_window"])
    _json(info, os.path.join(args.out, "events.json"))
    print(f"couette events: {tracks.n_grains} grains x {tracks.n_frames} frames; {info['n_power_law']}/{len(tails)} "
          f"tails called power laws; {len(trk)} vortices in {n_win} windows; tables in {args.out}")
    return 0
