"""`couette report`: build the report from run directories (the orchestration) and its command line."""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from .analyses import chain_analysis, events_analysis, run_walk
from .drawing import build_figures, cross_engine_section
from .markdown import write_markdown
from .numbers import numbers_table
from .runs import load_run


def fidelity_section(path) -> str:
    """The Markdown of the "Fidelity" section from a fidelity.csv (and fidelity_convergence.csv beside it).

    Parameters
    ----------
    path : str or Path or None
        The fidelity.csv of benchmarks/fidelity.py; None or "" for no section.

    Returns
    -------
    str
        The section's Markdown, or "" without a path.

    Raises
    ------
    FileNotFoundError
        When path names no file.
    """
    if not path:
        return ""
    from .. import fidelity  # noqa: PLC0415

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"--fidelity {path}: no such file (benchmarks/fidelity.py writes it)")
    conv = path.with_name("fidelity_convergence.csv")
    return fidelity.markdown(fidelity.read_table(path), fidelity.read_table(conv) if conv.is_file() else None,
                             source=str(path))


def _main_walk(main, out: Path, n_walkers: int, seed: int) -> dict:
    """The main run's random walk (run_walk), its tables written to DIR/walk/<run>/; {error} when it fails."""
    try:
        res = run_walk(main, n_walkers=n_walkers, seed=seed)
        wdir = out / "walk" / main.name.replace("/", "_")
        wdir.mkdir(parents=True, exist_ok=True)
        res["msd"].to_csv(wdir / "msd.csv", index=False)
        res["diff"].to_csv(wdir / "diffusivity.csv", index=False)
        res["table"].to_csv(wdir / "diffusivity_by_flow_removal.csv", index=False)
        (wdir / "walk.json").write_text(json.dumps({k: res[k] for k in ("c1", "c2", "how", "tau", "n_walkers")},
                                                   indent=1, default=float))
    except Exception as exc:  # noqa: BLE001
        return dict(error=f"{type(exc).__name__}: {exc}")
    return res


def build_report(run_dirs, out, n_walkers: int = 40_000, walk: bool = True, forces: bool = True,
                 events: bool = True, seed: int = 0, figures=None, dpi: int = 110, cross_engine=None,
                 fidelity=None) -> dict:
    """Build DIR/report.md, DIR/figures/*.png and DIR/numbers.csv from run directories.

    Parameters
    ----------
    run_dirs : sequence of str or Path
        Run directories with analysis/; the first is the main run, the rest feed the multi-run figures.
    out : str or Path
        The output directory DIR.
    n_walkers : int
        Walkers of the random walk.
    walk : bool
        Run the random walk (Figs. 11, 12, 16, 18).
    forces : bool
        Run the contact-force analysis (Figs. 13, 15).
    events : bool
        Run the vortex census and Lévy tail fits.
    seed : int
        Seed of the walk and the bootstraps.
    figures : sequence of str, optional
        Draw only these figures (paper labels or numbers; default all).
    dpi : int
        PNG resolution, in dots per inch.
    cross_engine : sequence of (path, path), optional
        (LAMMPS run dir, LIGGGHTS run dir) pairs for the section "Second engine: LAMMPS vs LIGGGHTS".
    fidelity : str or Path, optional
        A fidelity.csv of benchmarks/fidelity.py (its fidelity_convergence.csv beside it is used too) for the
        section "Fidelity".

    Returns
    -------
    dict
        report and numbers (paths), figures (the per-figure records), missing (labels of placeholder figures),
        cross_engine (one record per pair given).
    """
    import matplotlib

    matplotlib.use("Agg")  # PNGs only, whatever display there is
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    timings = {}
    t = time.perf_counter()
    runs = [load_run(p) for p in run_dirs]
    for i, r in enumerate(runs):
        r.tag = r.name if len(runs) == 1 or len(r.name) <= 16 else f"R{i + 1}"
    timings["load runs"] = time.perf_counter() - t
    if cross_engine:
        t = time.perf_counter()
        cross = cross_engine_section(cross_engine, out, dpi=dpi)
        timings["cross-engine comparison"] = time.perf_counter() - t
    else:
        cross = []
    main = runs[0]
    t = time.perf_counter()
    main.walk = _main_walk(main, out, n_walkers, seed) if walk else dict(error="disabled (--no-walk)")
    timings["random walk"] = time.perf_counter() - t
    t = time.perf_counter()
    main.chains = chain_analysis(main) if forces else dict(error="disabled (--no-forces)")
    timings["force network"] = time.perf_counter() - t
    t = time.perf_counter()
    main.events = events_analysis(main) if events else dict(error="disabled (--no-events)")
    timings["events"] = time.perf_counter() - t
    t = time.perf_counter()
    only = figures
    figures = build_figures(runs, out, only=only, dpi=dpi)
    timings["figures"] = time.perf_counter() - t
    t = time.perf_counter()
    numbers = numbers_table(runs, figures)
    numbers.to_csv(out / "numbers.csv", index=False)
    timings["numbers"] = time.perf_counter() - t
    report = write_markdown(out, runs, figures, numbers, timings, cross=cross, fidelity=fidelity_section(fidelity))
    return dict(report=str(report), numbers=str(out / "numbers.csv"), figures=figures,
                missing=[f["label"] for f in figures if f["status"] == "placeholder"], cross_engine=cross)


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add the `report` sub-command to the `couette` parser.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        Subparsers of `couette`, given `report`.

    Returns
    -------
    argparse.ArgumentParser
        The `report` parser.
    """
    p = subparsers.add_parser("report", help="the paper's figures and numbers beside the simulated ones (Markdown)",
                              description=__doc__.splitlines()[0])
    p.add_argument("runs", nargs="+", metavar="RUN_DIR",
                   help="run directories with analysis/ (the first is the main run; the rest feed the multi-run figures)")
    p.add_argument("--out", required=True, metavar="DIR", help="output directory (report.md, figures/, numbers.csv)")
    p.add_argument("--walkers", type=int, default=40_000, help="random-walk walkers (default 40000)")
    p.add_argument("--no-walk", action="store_true", help="skip the random walk (Figs. 11, 12, 16, 18 without it)")
    p.add_argument("--no-forces", action="store_true", help="skip the contact-force analysis (Figs. 13, 15 chain angle)")
    p.add_argument("--no-events", action="store_true", help="skip the vortex census and Lévy tail fits (table rows)")
    p.add_argument("--seed", type=int, default=0, help="random seed (walk, bootstraps)")
    p.add_argument("--figures", nargs="+", metavar="LABEL", help="draw only these figures (paper labels or numbers, "
                   "e.g. VvsR 5 levy); the numbers table is always complete")
    p.add_argument("--dpi", type=int, default=110, help="PNG resolution (default 110)")
    p.add_argument("--cross-engine", nargs=2, action="append", default=[], metavar=("LAMMPS_RUN_DIR", "LIGGGHTS_RUN_DIR"),
                   help="a run and its LIGGGHTS twin (same scene), both analysed: the section 'Second engine: LAMMPS "
                        "vs LIGGGHTS' compares v_θ(r), D_rr(r), D_θθ(r) bin by bin and the engines' throughput "
                        "(repeatable)")
    p.add_argument("--fidelity", metavar="CSV", help="a fidelity.csv of benchmarks/fidelity.py: adds the section "
                   "'Fidelity' (headline numbers per setting, mean over seeds, against the paper)")
    p.set_defaults(func=run_report)
    return p


def run_report(args) -> int:
    """`couette report`: build the report; missing optional figures are reported, not errors.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed `couette report` arguments.

    Returns
    -------
    int
        0, also when optional figures are placeholders.

    Raises
    ------
    ValueError
        When --walkers < 100.
    """
    if args.walkers < 100:
        raise ValueError(f"--walkers must be >= 100, got {args.walkers}")
    res = build_report(args.runs, args.out, n_walkers=args.walkers, walk=not args.no_walk, forces=not args.no_forces,
                       events=not args.no_events, seed=args.seed, figures=args.figures, dpi=args.dpi,
                       cross_engine=args.cross_engine, fidelity=args.fidelity)
    n = sum(f["status"] != "skipped" for f in res["figures"])
    print(f"couette report: {n - len(res['missing'])}/{n} figures drawn"
          + (f" (placeholders: {', '.join(res['missing'])})" if res["missing"] else "")
          + (f"; cross-engine: {sum(r.get('kind') != 'ensemble' for r in res['cross_engine'])} pair(s)"
             + "".join(f", seed ensemble of {len(r['pairs'])}" for r in res["cross_engine"] if r.get("kind") == "ensemble")
             if res["cross_engine"] else "")
          + f"; {res['report']}, {res['numbers']}")
    return 0
