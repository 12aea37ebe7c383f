"""The `couette` command: render/run scenes, analyze trajectories, run models.

Each sub-command lives in the module that does its work; this file only wires them.
"""
from __future__ import annotations

import argparse
import sys


def build_parser() -> argparse.ArgumentParser:
    """The `couette` argument parser with every sub-command (render, run, plan, analyze, model, aggregate, ...).

    Returns
    -------
    argparse.ArgumentParser
        The parser; each sub-command sets `func`, called with the parsed arguments.
    """
    parser = argparse.ArgumentParser(prog="couette", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    from inputs import cli as scene_cli
    from inputs import plan_cli
    from postproc import aggregate, analyze, network_cli, report
    from postproc.models import cli as model_cli

    scene_cli.add_parsers(sub)  # render, run
    plan_cli.add_parser(sub)  # plan: a run's cost before it starts
    analyze.add_parser(sub)  # analyze
    model_cli.add_parser(sub)  # model walk | model moments
    aggregate.add_parser(sub)  # aggregate: tables across runs
    network_cli.add_parser(sub)  # forces (contact network), events (Levy flights, vortices)
    report.add_parser(sub)  # report: the paper's figures and numbers beside the simulated ones
    return parser


def main(argv=None) -> int:
    """`couette`: parse argv, run the sub-command and return its exit status (2 on bad input or a failed run)."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (ValueError, FileNotFoundError, FileExistsError, RuntimeError) as exc:  # bad input or a failed run: one clear line
        print(f"couette {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
