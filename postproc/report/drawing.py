"""The report's figures drawn into DIR/figures (one PNG per paper figure) and the cross-engine comparison."""
from __future__ import annotations

import re
import time
import traceback
from pathlib import Path

import numpy as np

from ..figures import FIGURES, STYLE, FigureUnavailable, draw, placeholder
from ..figures import network as NP
from ..figures.cross_engine import engines_side_by_side
from .runs import _run_name


def _chains_args(run):
    ch = run.chains or {}
    if "contacts" not in ch:
        raise FigureUnavailable(ch.get("error", "force-network analysis not run"))
    blocks = ch["chains_t"]["block"].to_numpy()
    return (ch["contacts"],), dict(block=int(blocks[len(blocks) // 2]) if len(blocks) else 0, chains_t=ch["chains_t"])


def _chain_angle(main):
    """The simulated strong-chain angle for Fig. 15 (phi, lo, hi in degrees), or None when not measured."""
    if not (main.chains and "verdict" in main.chains):
        return None
    v = main.chains["verdict"]
    return dict(phi=v.get("chain_deg", np.nan), lo=v.get("chain_ci", [np.nan])[0],
                hi=v.get("chain_ci", [np.nan, np.nan])[1])


def _inputs(runs: list, tracks, tracks_err) -> dict:
    """Figure number -> a function returning (args, kwargs) for its drawing function; the rest take (main,)."""
    main = runs[0]
    T = (main.n_frames - 1) * main.frame_dt

    def need_tracks():
        if tracks is None:
            raise FigureUnavailable(tracks_err or "no trajectory")
        return tracks

    def vortex():
        det = main.events.get("vortex_detections") if main.events else None
        return (need_tracks(),), dict(profile=main.profile, **({"detections": det} if det is not None else {}))

    return {
        1: lambda: ((main, tracks), {}),
        3: lambda: ((runs,), {}),
        9: lambda: ((runs,), {}),
        13: lambda: _chains_args(main),
        15: lambda: ((main, _chain_angle(main)), {}),
        16: lambda: ((runs,), {}),
        19: lambda: ((need_tracks(),), dict(duration_s=min(1000.0, T))),
        20: vortex,
    }


def _draw_one(spec, inputs, main, number, tracks, tracks_err):
    """(Figure, status, note, traceback or None) of one registry entry; a failure becomes a placeholder."""
    try:
        args, kw = inputs.get(number, lambda: ((main,), {}))()
        fig = draw(spec, *args, **kw)
    except FigureUnavailable as exc:
        return placeholder(number, spec.label, str(exc)), "placeholder", str(exc), None
    except Exception as exc:  # noqa: BLE001 - one broken figure must not stop the report
        reason = f"{spec.name} failed: {type(exc).__name__}: {exc}"
        return placeholder(number, spec.label, reason), "placeholder", reason, traceback.format_exc()
    if number == 1 and tracks is None:
        return fig, "placeholder", tracks_err or "no trajectory", None
    return fig, "real", "", None


def _styled(func, *args, **kw):
    """func(*args, **kw) -> Figure, drawn with the report's matplotlib style."""
    import matplotlib

    with matplotlib.rc_context(STYLE):
        return func(*args, **kw)


def _save(fig, path: Path, dpi: int) -> None:
    import matplotlib.pyplot as plt

    fig.savefig(path, dpi=dpi, bbox_inches="tight" if getattr(fig, "_couette_tight", True) else None)
    plt.close(fig)


def build_figures(runs: list, out: Path, only=None, dpi: int = 110) -> list:
    """Draw every paper figure (or those whose label or number is in `only`) into out/figures.

    Parameters
    ----------
    runs : list of RunData
        The runs; the first is the main run, all of them feed the multi-run figures (Figs. 3, 9, 16).
    out : Path
        The report directory.
    only : sequence of str, optional
        Paper labels or figure numbers to draw (default all; the others are recorded as skipped).
    dpi : int
        PNG resolution, in dots per inch.

    Returns
    -------
    list of dict
        One record per paper figure (and the Fig. 13 supplement): number, label, func, caption, file, status
        ("real", "placeholder" or "skipped"), note, seconds (wall s), traceback when a figure failed.
    """
    main = runs[0]
    figdir = out / "figures"
    figdir.mkdir(parents=True, exist_ok=True)
    tracks, tracks_err = None, None
    try:
        tracks = main.tracks()
    except Exception as exc:  # noqa: BLE001 - figures without a trajectory still draw
        tracks_err = f"trajectory not readable: {exc}"
    inputs = _inputs(runs, tracks, tracks_err)
    records = []
    for spec in FIGURES:
        rec = dict(number=spec.number, label=spec.label, func=spec.name, caption=spec.caption,
                   file=f"figures/{spec.png}", status="real", note="")
        if only and spec.label not in only and str(spec.number) not in only:
            rec.update(status="skipped", note="not requested (--figures)")
            records.append(rec)
            continue
        t0 = time.perf_counter()
        fig, status, note, tb = _draw_one(spec, inputs, main, spec.number, tracks, tracks_err)
        rec.update(status=status, note=note, **({"traceback": tb} if tb else {}))
        _save(fig, figdir / spec.png, dpi)
        rec["seconds"] = time.perf_counter() - t0
        records.append(rec)
    ch = main.chains or {}
    if "chains_r" in ch and (not only or "stress-chains-auto" in only or "13" in only):
        records.insert(next(i for i, r in enumerate(records) if r["number"] == 13) + 1,
                       _chain_angles_supplement(ch, figdir, dpi))
    return records


def _chain_angles_supplement(ch: dict, figdir: Path, dpi: int) -> dict:
    """Strong-network orientation vs r and vs time (figures.network.chain_angles_vs_r_and_time), beside Fig. 13."""
    rec = dict(number=13, label="stress-chains-auto (angles)", func="chain_angles_vs_r_and_time",
               caption="Strong-network orientation vs r and vs time (supplement to Fig. 13)",
               file="figures/fig13b_chain_angles.png", status="real", note="", supplement=True)
    try:
        fig = NP.chain_angles_vs_r_and_time(ch["chains_r"], ch["chains_t"])
    except Exception as exc:  # noqa: BLE001
        rec.update(status="placeholder", note=f"chain_angles_vs_r_and_time failed: {type(exc).__name__}: {exc}")
        fig = placeholder(13, "chain angles", rec["note"])
    _save(fig, figdir / "fig13b_chain_angles.png", dpi)
    return rec


def cross_engine_section(pairs, out: Path, dpi: int = 110) -> list:
    """Compare each (LAMMPS run dir, LIGGGHTS run dir) pair and write its table and figure into out.

    Each pair goes through postproc.cross_engine.compare_pair into out/cross_engine_<run>.csv and
    out/figures/cross_engine_<run>.png; pairs that are seeds of one scene are also compared as seed ensembles.

    Parameters
    ----------
    pairs : sequence of (path, path)
        (LAMMPS run dir, LIGGGHTS run dir) pairs.
    out : Path
        The report directory.
    dpi : int
        PNG resolution, in dots per inch.

    Returns
    -------
    list of dict
        One record per pair (the compare_pair dict plus name, twin, csv, file, and error when the figure failed),
        then one per seed ensemble (compare_ensembles plus kind "ensemble", name, csv, file).

    Raises
    ------
    FileNotFoundError
        When a directory of a pair does not exist (a pair that cannot be read raises too).
    """
    import matplotlib.pyplot as plt

    from .. import cross_engine as xe
    from .. import run_scenes

    records, seen = [], set()
    for a, b in pairs or []:
        a, b = Path(a), Path(b)
        for d in (a, b):
            if not d.is_dir():
                raise FileNotFoundError(f"--cross-engine: no such directory {d}")
        rec = xe.compare_pair(a, b)
        name = _run_name(a)
        slug = re.sub(r"[^A-Za-z0-9_.~-]+", "_", name)
        while slug in seen:
            slug += "_"
        seen.add(slug)
        rec.update(name=name, twin=_run_name(b), csv=f"cross_engine_{slug}.csv", file=f"figures/cross_engine_{slug}.png")
        rec["table"].to_csv(out / rec["csv"], index=False)
        (out / "figures").mkdir(parents=True, exist_ok=True)
        try:
            fig = _styled(engines_side_by_side, rec["table"], title=f"{name} (LAMMPS) vs {rec['twin']} (LIGGGHTS): error bars 1σ; "
                                                f"z = (LIGGGHTS − LAMMPS) / √(σ_a² + σ_b²), grey bands |z| ≤ 1, 2")
        except Exception as exc:  # noqa: BLE001 - the tables and numbers still go into the report
            rec["error"] = f"figure failed: {type(exc).__name__}: {exc}"
            fig = placeholder(0, "cross-engine", rec["error"])
        fig.savefig(out / rec["file"], dpi=dpi, bbox_inches="tight" if getattr(fig, "_couette_tight", True) else None)
        plt.close(fig)
        records.append(rec)
    for k, group in enumerate(run_scenes.seed_groups([r["dirs"]["lammps"] for r in records])):
        # several seeds of one scene: compare the engines' seed ensembles
        members = [records[i] for i in group]
        ens = xe.compare_ensembles([(r["dirs"]["lammps"], r["dirs"]["liggghts"]) for r in members],
                                   loaded=[r["runs"] for r in members])  # each trajectory read once
        tag = "" if k == 0 else f"_{k + 1}"
        ens.update(kind="ensemble", name=", ".join(r["name"] for r in members), csv=f"cross_engine_ensemble{tag}.csv",
                   file=f"figures/cross_engine_ensemble{tag}.png")
        ens["table"].to_csv(out / ens["csv"], index=False)
        fig = _styled(engines_side_by_side, ens["table"], title=f"seed ensembles ({len(members)} runs per engine), LAMMPS vs LIGGGHTS: mean "
                                            "over seeds, error bars 1σ of the mean (run-to-run scatter); z per bin")
        fig.savefig(out / ens["file"], dpi=dpi)
        plt.close(fig)
        records.append(ens)
    return records
