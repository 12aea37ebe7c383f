"""`couette plan`: a scene's cost before it runs (argument parsing and printing only; inputs.plan does the work)."""
from __future__ import annotations

import json

from .guards import ranks_arg
from .plan import make_plan, plan_text
from .scene import PRESETS, Scene, load_config, parse_set
from .throughput import calibrate


def _plan(args) -> int:
    config = load_config(preset=args.preset, config_path=args.config, overrides=parse_set(args.set))
    tp = calibrate(args.calibrate) if args.calibrate else None
    plan = make_plan(Scene(config), ranks=args.ranks, throughput=tp)
    print(json.dumps(plan, indent=2) if args.json else plan_text(plan))
    return 0


def add_parser(sub) -> None:
    """Add the `plan` subcommand.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        What add_subparsers returned for the `couette` parser.
    """
    p = sub.add_parser("plan", help="a scene's atoms, steps, predicted CPU/wall time, disk and memory before a run")
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--preset", choices=PRESETS, help="a built-in preset")
    src.add_argument("--config", help="a YAML scene config (its `base` names the preset)")
    p.add_argument("--set", action="append", metavar="SECTION.KEY=VALUE", help="override one config value (repeatable)")
    p.add_argument("--ranks", type=ranks_arg, help="MPI ranks (default: the scene's run.ranks)")
    p.add_argument("--calibrate", nargs="+", metavar="RUN_DIR",
                   help="take the throughput from these runs' timing.<stage>.json and log.<stage>.lammps files")
    p.add_argument("--json", action="store_true", help="write the plan to stdout as JSON")
    p.set_defaults(func=_plan)
