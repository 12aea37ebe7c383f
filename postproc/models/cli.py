"""`couette model walk|moments`: run the paper's random walk or the moment solver, write msd.csv and diffusivity.csv.

Both write, into --out, the tables of `couette analyze` (msd.csv: r_lo, r_hi, n, lag, t, msd_rr,
msd_tt, msd_rt, flow_removal, plus *_se, mean_r, mean_t, source; diffusivity.csv: r_lo, r_hi, n,
shear_rate, D_rr, D_tt, D_rt and *_lo/*_hi) and model.json (parameters, CPU time, fitted c1, c2).
Units: r in d, t in s, v in d/s, D in d^2/s, c1 and c2 in d s^(1/2).
"""
from __future__ import annotations

import argparse
import json
import os

import pandas as pd

from . import fields as F
from .calibrate import fit_step_constants, model_diffusivity
from .diffusivity_tables import read_diffusivity_csv
from .moment_solver import solve_moments
from .random_walk import random_walk


def _common(p: argparse.ArgumentParser):
    g = p.add_argument_group("fields")
    g.add_argument("--profile", default="exponential", choices=["exponential", "gaussian", "table"],
                   help="v(r): the paper's exponential or gaussian fit (scaled by --V0), or --profile-csv")
    g.add_argument("--profile-csv", default=None, help="profile.csv (r_mid, v_theta) for --profile table")
    g.add_argument("--V0", type=float, default=F.PAPER_V0, help="wheel speed scale, d/s (default 0.28, f = 1 mHz)")
    g.add_argument("--c1", type=float, default=F.PAPER_C1, help="radial step constant, d s^1/2 (default 0.48)")
    g.add_argument("--c2", type=float, default=F.PAPER_C2, help="tangential step constant, d s^1/2 (default 0.66)")
    g.add_argument("--tau", type=float, default=F.DEFAULT_TAU, help="walk step time / output interval, s (default 1)")
    g.add_argument("--diffusivity-csv", default=None,
                   help="use D_rr(r), D_tt(r) from this diffusivity.csv instead of c1, c2")
    g.add_argument("--fit-to", default=None,
                   help="fit c1, c2 to this diffusivity.csv (bins r_lo >= --fit-r-min) before running")
    g.add_argument("--fit-r-min", type=float, default=2.0, help="smallest r_lo used by --fit-to, d (default 2)")
    g.add_argument("--frozen-shear-rate", type=float, default=None,
                   help="step lengths from this constant gamma_dot (1/s) everywhere (v(r) unchanged)")
    g = p.add_argument_group("bins and output")
    g.add_argument("--r0-max", type=float, default=10.0, help="walkers start uniformly in [0, r0-max) d (default 10)")
    g.add_argument("--bin-width", type=float, default=1.0, help="initial-r bin width, d (default 1)")
    g.add_argument("--t-max", type=float, default=100.0, help="longest lag, s (default 100)")
    g.add_argument("--initial-velocity", default="bin", choices=["bin", "walker"],
                   help="v0 removed by flow_removal=initial: bin mean (as couette analyze) or the walker's own")
    g.add_argument("--fit-window", type=float, nargs=2, default=(5.0, 30.0), metavar=("T0", "T1"),
                   help="MSD slope window for diffusivity.csv, s (default 5 30)")
    g.add_argument("--out", default=".", help="output directory (default .)")


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add `model` with sub-commands `walk` and `moments` to the `couette` sub-parsers.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        Where `couette model` is added.

    Returns
    -------
    argparse.ArgumentParser
        The new `model` parser (its own sub-parsers walk and moments).
    """
    p = subparsers.add_parser("model", help="random-walk and moment-equation models (paper section IV and beyond)",
                              description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="model_command", required=True, metavar="MODEL")
    w = sub.add_parser("walk", help="the paper's random walk (vectorised Monte Carlo)")
    _common(w)
    w.add_argument("--walkers", type=int, default=100_000, help="number of walkers (default 1e5)")
    w.add_argument("--substeps", type=int, default=1, help="walk steps per tau, L scaled to keep D (default 1 = paper)")
    w.add_argument("--steps-at", default="current", choices=["current", "initial"],
                   help="step lengths at the walker's current r (paper) or frozen at its start")
    w.add_argument("--no-wall", action="store_true", help="no reflecting wheel at r = 0")
    w.add_argument("--seed", type=int, default=0)
    w.set_defaults(func=run_walk)
    m = sub.add_parser("moments", help="deterministic solver of the Fokker-Planck moment equations")
    _common(m)
    m.add_argument("--h", type=float, default=0.05, help="cell width, d (default 0.05)")
    m.add_argument("--substeps", type=int, default=4, help="time steps per tau (default 4)")
    m.add_argument("--r-max", type=float, default=40.0, help="outer (zero-flux) wall, d (default 40)")
    m.add_argument("--convention", default="ito", choices=["ito", "fick"],
                   help="d2(D P)/dr2 (ito, = the walk) or d/dr(D dP/dr) (fick)")
    m.set_defaults(func=run_moments)
    return p


def build_fields(args) -> tuple[F.Fields, dict]:
    """The model's Fields from the CLI arguments, after an optional --fit-to of c1, c2.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed `couette model` arguments (V0 in d/s, c1, c2 in d s^1/2, tau in s, profile, file paths).

    Returns
    -------
    tuple
        (Fields; info dict: label, c1, c2 in d s^1/2, and "fit" when --fit-to was given).

    Raises
    ------
    FileNotFoundError
        When --fit-to or --diffusivity-csv names no file.
    """
    info = {}
    c1, c2 = args.c1, args.c2
    if args.fit_to:
        if not os.path.exists(args.fit_to):
            raise FileNotFoundError(f"--fit-to: no such file {args.fit_to}")
        res = fit_step_constants(pd.read_csv(args.fit_to), profile=args.profile, V0=args.V0, tau=args.tau,
                                 profile_csv=args.profile_csv, r_min=args.fit_r_min, fit_window=tuple(args.fit_window))
        c1, c2 = res["c1"], res["c2"]
        info["fit"] = {"c1": c1, "c2": c2, "ratio_D_tt_D_rr": res["ratio"], "cost": res["cost"], "source": args.fit_to}
    f = F.paper_walk_fields(args.profile, V0=args.V0, c1=c1, c2=c2, tau=args.tau,
                            frozen_shear_rate=args.frozen_shear_rate, profile_csv=args.profile_csv)
    if args.diffusivity_csv:
        if not os.path.exists(args.diffusivity_csv):
            raise FileNotFoundError(f"--diffusivity-csv: no such file {args.diffusivity_csv}")
        f = f.with_diffusivity(*read_diffusivity_csv(args.diffusivity_csv)[:2],
                               label=f"v: {args.profile}, D: {args.diffusivity_csv}")
    info.update(label=f.label, c1=c1, c2=c2)
    return f, info


def _steps(args) -> int:
    n = round(args.t_max / args.tau)
    if n < 1 or abs(n * args.tau - args.t_max) > 1e-9 * args.t_max:
        raise ValueError(f"--t-max ({args.t_max} s) must be a positive whole number of --tau ({args.tau} s)")
    return n


def _write(args, msd, fields, info) -> int:
    os.makedirs(args.out, exist_ok=True)
    msd.to_csv(os.path.join(args.out, "msd.csv"), index=False)
    diff = model_diffusivity(msd, fields, tuple(args.fit_window))
    diff.to_csv(os.path.join(args.out, "diffusivity.csv"), index=False)
    with open(os.path.join(args.out, "model.json"), "w") as fh:
        json.dump(info, fh, indent=2, default=float)
    print(f"couette model {args.model_command}: wrote msd.csv ({len(msd)} rows), diffusivity.csv, model.json "
          f"to {args.out} in {info['cpu_s']:.2f} CPU s")
    return 0


def run_walk(args) -> int:
    """`couette model walk`: run random_walk with the CLI's fields and write msd.csv, diffusivity.csv, model.json.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed `couette model walk` arguments.

    Returns
    -------
    int
        0 once msd.csv, diffusivity.csv and model.json are written.

    Raises
    ------
    ValueError
        When --walkers < 2 or --t-max is not a whole number of --tau.
    """
    if args.walkers < 2:
        raise ValueError(f"--walkers must be >= 2, got {args.walkers}")
    f, info = build_fields(args)
    msd, cpu = random_walk(f, n_walkers=args.walkers, n_steps=_steps(args), tau=args.tau, substeps=args.substeps,
                           r0_range=(0.0, args.r0_max), bin_width=args.bin_width, reflect=not args.no_wall,
                           steps_at=args.steps_at, initial_velocity=args.initial_velocity, seed=args.seed,
                           return_timing=True)
    info.update(model="walk", walkers=args.walkers, substeps=args.substeps, tau=args.tau, seed=args.seed,
                steps_at=args.steps_at, wall=not args.no_wall, cpu_s=cpu)
    return _write(args, msd, f, info)


def run_moments(args) -> int:
    """`couette model moments`: run solve_moments with the CLI's fields and write msd.csv, diffusivity.csv, model.json.

    Parameters
    ----------
    args : argparse.Namespace
        What `couette model moments` parsed: the fields' flags and the solver's (h, substeps, r_max in d, convention).

    Returns
    -------
    int
        0 after writing the solver's tables and model.json to --out.

    Raises
    ------
    ValueError
        When --t-max is not a whole number of --tau.
    """
    f, info = build_fields(args)
    _steps(args)
    msd, cpu = solve_moments(f, r0_range=(0.0, args.r0_max), bin_width=args.bin_width, t_max=args.t_max,
                             dt_out=args.tau, h=args.h, substeps=args.substeps, r_max=args.r_max,
                             convention=args.convention, initial_velocity=args.initial_velocity, return_timing=True)
    info.update(model="moments", h=args.h, substeps=args.substeps, r_max=args.r_max, convention=args.convention,
                tau=args.tau, cpu_s=cpu)
    return _write(args, msd, f, info)
