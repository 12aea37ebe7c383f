"""`couette render` and `couette run`: argument parsing and printing only (inputs.build, inputs.runner do the work)."""
from __future__ import annotations

from .build import write_run_dir
from .guards import ranks_arg
from .plan import plan_line
from .rundir import STAGES, RunDir
from .runlock import locked
from .runner.launch import LAUNCHERS
from .runner.sequence import run_stages
from .scene import PRESETS, Scene, load_config, parse_set


def _render(args) -> int:
    config = load_config(preset=args.preset, config_path=args.config, overrides=parse_set(args.set))
    if args.ranks is not None:
        config["run"]["ranks"] = args.ranks
    scene = Scene(config)
    out = write_run_dir(scene, args.out, force=args.force)
    s = scene.summary()
    print(f"couette render: {out}: {s['n_flow']} grains ({s['n_small']} small, {s['n_large']} large), "
          f"{s['n_wheel_teeth']} wheel + {s['n_ring_teeth']} ring teeth, area fraction {s['area_fraction_built']:.4f}, "
          f"dt = {s['dt']:.3g} (t_c/{1 / config['time']['dt_over_tc']:.0f}), frame dt = {s['frame_dt_s']:.4g} s, "
          f"{s['production_frames']} production frames")
    print(plan_line(RunDir(out).plan()))
    return 0


def _run(args) -> int:
    for record in run_stages(args.run_dir, stage=args.stage, ranks=args.ranks, launcher=args.launcher,
                             force=args.force, resume=args.resume, resume_if_stopped=args.resume_if_stopped,
                             echo=not args.quiet):
        print(_stage_line(args.run_dir, record))
    return 0


def _stage_line(run_dir, record: dict) -> str:
    """The one line `couette run` prints when a stage (or a resumed production) is done."""
    if record["stage"] == "resume":
        return (f"couette run: production resumed from {record['resumed_from']} at step {record['resumed_at_step']}: "
                f"kept {record['frames_kept']} frames, re-ran {record['frames_discarded']} cut by the stop; "
                f"{record['frames_total']} frames in traj.dcd")
    extra = ""
    if record["stage"] == "shear":
        extra = (f"; {'steady' if record['steady_state']['steady'] else 'NOT steady'} after {record['revolutions']:.3f} "
                 f"revolutions, P = {record['pressure']:.4g}, I(wheel) = {record['inertial_number_wheel']:.3g}")
    return (f"couette run: {record['stage']} done in {record['wall_s']:.1f} s{extra} ({record['steps']} steps, "
            f"{record['atoms']} atoms, {(record['atom_steps_per_s'] or 0) / 1e6:.2f} M atom-steps/s on "
            f"{record['ranks']} rank(s)); log {RunDir(run_dir).log(record['stage'])}")


def add_parsers(sub) -> None:
    """Add the `render` and `run` subcommands, each running under the run directory's lock (runlock.locked).

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The `couette` parser's subparsers, which gain render and run.
    """
    p = sub.add_parser("render", help="render a scene preset/config into LAMMPS decks")
    p.add_argument("--preset", choices=PRESETS, help="a built-in preset (default: the config's `base`, else tiny)")
    p.add_argument("--config", help="a YAML scene config; its keys override the preset's")
    p.add_argument("--set", action="append", metavar="SECTION.KEY=VALUE",
                   help="override one config value (repeatable), e.g. --set drive.wheel_speed=0.075; validated like the rest")
    p.add_argument("--ranks", type=ranks_arg, help="MPI ranks to record in the run (overrides run.ranks)")
    p.add_argument("--out", required=True, help="run directory to write decks, scene.json and run.yaml into")
    p.add_argument("--force", action="store_true", help="overwrite decks already in --out")
    p.set_defaults(func=locked(_render))

    p = sub.add_parser("run", help="run a rendered scene's LAMMPS stages")
    p.add_argument("run_dir", help="a directory written by `couette render`")
    p.add_argument("--stage", choices=STAGES + ("all",), default="all")
    p.add_argument("--ranks", type=ranks_arg, help="MPI ranks (default: the scene's run.ranks)")
    p.add_argument("--launcher", choices=LAUNCHERS, default="mpirun", help="MPI launcher when ranks > 1")
    p.add_argument("--force", action="store_true", help="run a stage again even if its outputs exist")
    p.add_argument("--quiet", action="store_true", help="do not echo LAMMPS's screen output")
    p.add_argument("--resume", action="store_true",
                   help="continue a stopped production run from its newest restart (no frame lost or duplicated)")
    p.add_argument("--resume-if-stopped", action="store_true",
                   help="resume production if a stopped run left traj.partial.dcd and a restart, a shear stopped inside its "
                        "deck from its last chunk restart; else run the stages not yet complete")
    p.set_defaults(func=locked(_run))
