"""The same scene on two DEM engines (LAMMPS and LIGGGHTS), compared bin by bin, and each engine's speed.

Used by `couette report --cross-engine LAMMPS_RUN_DIR LIGGGHTS_RUN_DIR` and by benchmarks/cross_engine.py.

Units: r = R - R_i in mean grain diameters d from the wheel surface (bins keyed by r_lo, r_hi); v_theta in
d/s and D_rr, D_tt (D_θθ) in d^2/s, both on the paper's clock; every error is 1 sigma: for v_theta the
standard error over grains (profile.csv v_theta_err), for D the bootstrap-over-grains 95% interval's
half-width / 1.96 (diffusivity.csv D_*_lo, D_*_hi). The two engines' runs are statistically independent
(each packs its own grains from the same seed), so per bin

    z = (b - a) / sqrt(sigma_a^2 + sigma_b^2)        (dimensionless; a = LAMMPS, b = LIGGGHTS)

and runs that agree have |z| <= 1 in ~68% and |z| <= 2 in ~95% of the bins, mean z^2 ~ 1.
Throughput: atom-steps per second of wall time over the engines' own "Loop time of T on P procs for N
steps with A atoms" lines in log.<stage>.lammps (both engines write that name), i.e. sum(N A) / sum(T).
"""
from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pandas as pd

from inputs.rundir import RunDir

from .tables import Z95

#: quantity key -> (label, units, column in the analysis tables)
QUANTITIES = {"v": ("v_θ", "d/s", "v_theta"), "Drr": ("D_rr", "d²/s", "D_rr"), "Dtt": ("D_θθ", "d²/s", "D_tt")}
STAGES = ("prepare", "shear", "produce")
ENGINES = ("lammps", "liggghts")
ENGINE_LABELS = {"lammps": "LAMMPS", "liggghts": "LIGGGHTS"}


def load(run_dir, time_blocks: int = 0) -> pd.DataFrame:
    """One run's v_theta, D_rr, D_tt with 1-sigma errors per r bin, from RUN_DIR/analysis/{profile,diffusivity}.csv.

    A bin of the profile without a diffusivity row has NaN D (it still counts for v). Errors over grains miss the
    time correlation and drift of a run; time_blocks >= 2 also measures each quantity in that many contiguous time
    blocks of the trajectory (block_errors) and takes, per bin, the larger of the two errors.

    Parameters
    ----------
    run_dir : str or Path
        A run directory holding analysis/profile.csv and analysis/diffusivity.csv.
    time_blocks : int
        Number of time blocks for the block errors (0 or 1: errors over grains only).

    Returns
    -------
    pandas.DataFrame
        Index r_lo (d, rounded to 1e-9 so two runs' bins match); columns r_hi (d), v, v_err (d/s), Drr, Drr_err, Dtt,
        Dtt_err (d^2/s), and with time blocks q_err_source per quantity (which error was taken).

    Raises
    ------
    FileNotFoundError
        When a table is missing.
    """
    adir = Path(run_dir) / "analysis"
    for t in ("profile", "diffusivity"):
        if not (adir / f"{t}.csv").exists():
            raise FileNotFoundError(f"cross-engine: {adir} has no {t}.csv (run `couette analyze --config "
                                    f"{Path(run_dir) / 'run.yaml'} --out {adir}` first)")
    p = pd.read_csv(adir / "profile.csv")
    d = pd.read_csv(adir / "diffusivity.csv")
    p.index = p["r_lo"].astype(float).round(9)
    d.index = d["r_lo"].astype(float).round(9)
    out = pd.DataFrame({"r_hi": p["r_hi"].astype(float), "v": p["v_theta"].astype(float),
                        "v_err": p["v_theta_err"].astype(float)})
    out.index.name = "r_lo"
    for q in ("Drr", "Dtt"):
        col = QUANTITIES[q][2]
        out[q] = d[col].reindex(out.index).astype(float)
        out[f"{q}_err"] = ((d[f"{col}_hi"] - d[f"{col}_lo"]) / (2 * Z95)).reindex(out.index).astype(float)
    if time_blocks >= 2:
        blk = block_errors(run_dir, time_blocks).reindex(out.index)
        for q in QUANTITIES:
            b = blk[f"{q}_err"].to_numpy(float)
            use = np.isfinite(b) & ~(b <= out[f"{q}_err"].to_numpy(float))
            out[f"{q}_err_source"] = np.where(use, f"{time_blocks} time blocks", "over grains")
            out[f"{q}_err"] = np.where(use, b, out[f"{q}_err"])
    return out


def block_errors(run_dir, n_blocks: int = 3) -> pd.DataFrame:
    """Standard errors of v_theta, D_rr and D_tt per r bin from n_blocks contiguous time blocks of the trajectory.

    Each block is analysed on its own (same 1 d bins, MSD fit window 5-30 s); error = std(block values, ddof=1) /
    sqrt(blocks). Blocks shorter than the fit window's end give NaN D errors.

    Parameters
    ----------
    run_dir : str or Path
        A run directory with run.yaml and its trajectory.
    n_blocks : int
        Number of time blocks.

    Returns
    -------
    pandas.DataFrame
        Index r_lo (d); columns v_err (d/s), Drr_err, Dtt_err (d^2/s).
    """
    from . import diffusion as pdiff
    from . import io as pio
    from . import msd as pmsd
    from . import profile as pprof
    from .tracks import Tracks

    run_dir = Path(run_dir)
    cfg = pio.load_run_config(str(run_dir / "run.yaml"))
    tr = pio.read_tracks(cfg["trajectory"], cfg.get("topology"), center=cfg["center"], wheel_radius=cfg["wheel_radius"],
                         frame_dt=cfg["frame_dt"], diameter=cfg.get("diameter", 1.0), sense=cfg.get("sense", 1),
                         types=cfg.get("flow_types"))
    edges = pprof.bin_edges(tr.r, 1.0)
    cuts = np.linspace(0, tr.n_frames, n_blocks + 1).astype(int)
    vals = {q: [] for q in QUANTITIES}
    for a, b in zip(cuts[:-1], cuts[1:]):
        blk = Tracks(r=tr.r[a:b], theta=tr.theta[a:b], wheel_radius=tr.wheel_radius, frame_dt=tr.frame_dt, ids=tr.ids,
                     diameter=tr.diameter)
        prof = pprof.velocity_profile(blk, edges=edges)
        vals["v"].append(prof["v_theta"].to_numpy(float))
        if (b - a - 1) * tr.frame_dt >= 30.0:
            lag = int(np.ceil(30.0 / tr.frame_dt))
            res = pmsd.compute_msd(blk, edges=edges, profile=prof, max_lag=lag, keep_lag=lag)
            d = pdiff.diffusivity_table(res, (5.0, 30.0), prof, n_boot=0)
            vals["Drr"].append(d["D_rr"].to_numpy(float))
            vals["Dtt"].append(d["D_tt"].to_numpy(float))
    out = pd.DataFrame(index=pd.Index(np.round(edges[:-1], 9), name="r_lo"))
    for q, v in vals.items():
        if len(v) >= 2:
            a = np.vstack(v)
            k = np.isfinite(a).sum(0)
            with np.errstate(invalid="ignore", divide="ignore"), warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)  # bins held by < 2 blocks: NaN, set below
                e = np.nanstd(a, axis=0, ddof=1) / np.sqrt(k)
            out[f"{q}_err"] = np.where(k >= 2, e, np.nan)
        else:
            out[f"{q}_err"] = np.nan
    return out


def compare(a, b, names=ENGINES) -> pd.DataFrame:
    """Per common r bin: both runs' values and 1-sigma errors, sigma = sqrt(err_a^2 + err_b^2) and z = (b - a)/sigma.

    Parameters
    ----------
    a, b : pandas.DataFrame or str or Path
        Tables from load(), or run directories.
    names : sequence of two str
        Column suffixes of a and b.

    Returns
    -------
    pandas.DataFrame
        Columns r_lo, r_hi (d), then per quantity q in v, Drr, Dtt: q_<name_a>, q_err_<name_a>, q_<name_b>,
        q_err_<name_b>, q_sigma (d/s or d^2/s), q_z (dimensionless; NaN where a value or an error is missing, or
        sigma = 0).

    Raises
    ------
    ValueError
        When the runs share no bin or their bin widths differ.
    """
    a = a if isinstance(a, pd.DataFrame) else load(a)
    b = b if isinstance(b, pd.DataFrame) else load(b)
    na, nb = names
    idx = a.index.intersection(b.index).sort_values()
    if not len(idx):
        raise ValueError("cross-engine: the two runs share no r bin (different geometry or bin width?)")
    if not np.allclose(a.loc[idx, "r_hi"], b.loc[idx, "r_hi"]):
        raise ValueError("cross-engine: the two runs' r bins differ in width; analyse both with the same --bin-width")
    t = pd.DataFrame({"r_lo": idx.to_numpy(float), "r_hi": a.loc[idx, "r_hi"].to_numpy(float)})
    for q in QUANTITIES:
        va, ea = a.loc[idx, q].to_numpy(float), a.loc[idx, f"{q}_err"].to_numpy(float)
        vb, eb = b.loc[idx, q].to_numpy(float), b.loc[idx, f"{q}_err"].to_numpy(float)
        sigma = np.hypot(ea, eb)
        with np.errstate(divide="ignore", invalid="ignore"):
            z = np.where(sigma > 0, (vb - va) / sigma, np.nan)
        t[f"{q}_{na}"], t[f"{q}_err_{na}"], t[f"{q}_{nb}"], t[f"{q}_err_{nb}"] = va, ea, vb, eb
        t[f"{q}_sigma"], t[f"{q}_z"] = sigma, z
    return t


def ensemble(runs: list) -> pd.DataFrame:
    """Mean of n >= 2 independent runs of one engine (seeds of the same scene) per r bin, with its 1-sigma error.

    Per bin and quantity, over the k runs that have a value: the mean, and the error of the mean sigma =
    sqrt(max(s^2 / k, sum(err_i^2) / k^2)), s the sample standard deviation over runs (ddof 1): the run-to-run scatter
    (which holds every source of variation between runs: packing, shear history, pressure) unless the runs' own
    errors say more. Bins with k < 2 get a NaN error.

    Parameters
    ----------
    runs : list
        Tables from load(), or run directories.

    Returns
    -------
    pandas.DataFrame
        Index r_lo (d); columns r_hi (d), then per quantity q in v, Drr, Dtt: q, q_err, q_scatter (d/s or d^2/s),
        q_runs (k).

    Raises
    ------
    ValueError
        With fewer than two runs.
    """
    tabs = [r if isinstance(r, pd.DataFrame) else load(r) for r in runs]
    if len(tabs) < 2:
        raise ValueError(f"cross-engine ensemble: needs >= 2 runs (seeds) per engine, got {len(tabs)}")
    idx = tabs[0].index
    for t in tabs[1:]:
        idx = idx.union(t.index)
    idx = idx.sort_values()
    r_hi = pd.concat([t["r_hi"] for t in tabs], axis=1).reindex(idx).bfill(axis=1).iloc[:, 0]
    out = pd.DataFrame({"r_hi": r_hi.to_numpy(float)}, index=idx)
    out.index.name = "r_lo"
    for q in QUANTITIES:
        val = np.column_stack([t[q].reindex(idx).to_numpy(float) for t in tabs])
        err = np.column_stack([t[f"{q}_err"].reindex(idx).to_numpy(float) for t in tabs])
        ok = np.isfinite(val)
        k = ok.sum(1)
        with np.errstate(invalid="ignore", divide="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # bins with < 2 runs: NaN, set below
            mean = np.nanmean(val, axis=1)
            s = np.nanstd(val, axis=1, ddof=1)
            own = np.sqrt(np.nansum(np.where(ok, err, np.nan) ** 2, axis=1)) / k
            sig = np.sqrt(np.fmax(s ** 2 / k, own ** 2))
        out[q] = np.where(k >= 1, mean, np.nan)
        out[f"{q}_err"] = np.where(k >= 2, sig, np.nan)
        out[f"{q}_runs"] = k
        out[f"{q}_scatter"] = np.where(k >= 2, s, np.nan)
    return out


def paired_relative(runs: list, refs: list, bins=None) -> pd.DataFrame:
    """A variant against a reference run from the same k starting states: the mean relative difference per r bin.

    rel_s = (x_s - x_ref,s) / x_ref,s per state s; its 1-sigma error is sqrt(max(var_s(rel) / k, sum(e_s^2) / k^2))
    with e_s = hypot(err_s, err_ref,s) / |x_ref,s| (the larger of the scatter between states and the runs' own errors,
    as in ensemble()). Pairing per state removes what the states differ in (each seed's pressure), so a small
    systematic change shows through a large seed-to-seed scatter.

    Parameters
    ----------
    runs, refs : list
        Tables from load() (or run directories), state by state.
    bins : sequence of float, optional
        r_lo values (d) to keep (default: those every table has).

    Returns
    -------
    pandas.DataFrame
        Index r_lo (d); per quantity q in v, Drr, Dtt: q_rel, q_rel_err (fractions), q_z (= rel / err).

    Raises
    ------
    ValueError
        When there are no runs or not one reference per run.
    """
    runs = [r if isinstance(r, pd.DataFrame) else load(r) for r in runs]
    refs = [r if isinstance(r, pd.DataFrame) else load(r) for r in refs]
    if not runs or len(runs) != len(refs):
        raise ValueError(f"paired_relative: need one reference per run, got {len(runs)} runs and {len(refs)} references")
    if bins is None:
        idx = runs[0].index
        for t in runs[1:] + refs:
            idx = idx.intersection(t.index)
        bins = idx.sort_values()
    k = len(runs)
    out = pd.DataFrame(index=pd.Index(list(bins), name="r_lo", dtype=float))
    for q in QUANTITIES:
        x = np.array([t[q].reindex(out.index).to_numpy(float) for t in runs])
        xr = np.array([t[q].reindex(out.index).to_numpy(float) for t in refs])
        e = np.hypot(np.array([t[f"{q}_err"].reindex(out.index).to_numpy(float) for t in runs]),
                     np.array([t[f"{q}_err"].reindex(out.index).to_numpy(float) for t in refs])) / np.abs(xr)
        rel = (x - xr) / xr
        mean = rel.mean(axis=0)
        own = np.sqrt((e ** 2).sum(axis=0)) / k
        scatter = rel.std(axis=0, ddof=1) / np.sqrt(k) if k > 1 else np.zeros_like(mean)
        err = np.fmax(own, scatter)
        out[f"{q}_rel"], out[f"{q}_rel_err"], out[f"{q}_z"] = mean, err, mean / err
    return out


def seed_groups(run_dirs) -> list[list[int]]:
    """Groups of run directories whose scenes differ only in protocol.seed (and run.engine, run.ranks).

    Parameters
    ----------
    run_dirs : sequence of str or Path
        Run directories; those without a scene.json are in no group.

    Returns
    -------
    list of list of int
        Indices into run_dirs, groups of >= 2 runs, in order of first appearance.
    """
    keys = []
    for d in run_dirs:
        c = json.loads(json.dumps(_scene(d)))
        if not c:
            keys.append(None)
            continue
        c.get("protocol", {}).pop("seed", None)
        c.get("run", {}).pop("engine", None)
        c.get("run", {}).pop("ranks", None)
        keys.append(json.dumps(c, sort_keys=True))
    groups: dict = {}
    for i, k in enumerate(keys):
        if k is not None:
            groups.setdefault(k, []).append(i)
    return [g for g in groups.values() if len(g) >= 2]


def compare_ensembles(pairs, time_blocks: int = 3, loaded: list | None = None) -> dict:
    """Seed ensembles of the two engines compared bin by bin, one (LAMMPS, LIGGGHTS) pair per seed of one scene.

    Parameters
    ----------
    pairs : sequence of (path, path)
        (lammps_dir, liggghts_dir) per seed, at least two.
    time_blocks : int
        Time blocks for each run's errors (see load).
    loaded : list, optional
        Per pair, {engine: load() table} already loaded (compare_pair's "runs"); then the directories are not read
        again.

    Returns
    -------
    dict
        pairs; table (compare() of the two ensemble() means, plus q_runs_<engine>; d/s, d^2/s); summary; runs (per
        engine, the per-run load() tables); throughput {engine: atom_steps, loop_s (s), runs, ranks, n_atoms,
        atom_steps_per_s}; seeds (protocol.seed of each pair's LAMMPS run, None when unknown); scene_differences
        (between the pairs' LAMMPS runs beyond protocol.seed: these pool runs that are not seeds of one scene);
        same_engine (summary of the z between the first two runs of each engine, the seed-to-seed scatter a single
        pair's comparison has to live with).

    Raises
    ------
    ValueError
        With fewer than two pairs, or when a directory's scene says the other engine.
    """
    pairs = [(Path(a), Path(b)) for a, b in pairs]
    if len(pairs) < 2:
        raise ValueError(f"cross-engine ensemble: needs >= 2 (LAMMPS, LIGGGHTS) pairs (seeds), got {len(pairs)}")
    runs = {e: [] for e in ENGINES}
    for k, (a, b) in enumerate(pairs):
        if loaded is not None:  # the pairs' tables, already loaded by compare_pair (its "runs")
            for e in ENGINES:
                runs[e].append(loaded[k][e])
            continue
        for want, d in (("lammps", a), ("liggghts", b)):
            got = engine_of(d)
            if got is not None and got != want:
                raise ValueError(f"cross-engine: {d} is a {got} run (its scene.json run.engine), given as the "
                                 f"{ENGINE_LABELS[want]} run; the order is LAMMPS_RUN_DIR LIGGGHTS_RUN_DIR")
            try:
                runs[want].append(load(d, time_blocks=time_blocks))
            except (FileNotFoundError, KeyError, ValueError):
                runs[want].append(load(d))
    means = {e: ensemble(runs[e]) for e in ENGINES}
    table = compare(means["lammps"], means["liggghts"])
    for q in QUANTITIES:
        for e in ENGINES:
            table[f"{q}_runs_{e}"] = means[e][f"{q}_runs"].reindex(table["r_lo"].round(9)).to_numpy()
    diffs = sorted({k for a, _ in pairs[1:] for k in scene_differences(pairs[0][0], a)} - {"protocol.seed"})
    speed = {}
    for i, e in enumerate(ENGINES):
        tots = [throughput(p[i]) for p in pairs]
        steps = sum(t["atom_steps"] for t in tots)
        loop = sum(t["loop_s"] for t in tots)
        speed[e] = {"atom_steps": steps, "loop_s": loop, "runs": len(tots), "ranks": ranks_of(pairs[0][i]),
                    "n_atoms": tots[-1]["n_atoms"], "atom_steps_per_s": steps / loop if loop > 0 else None}
    same = {e: summary(compare(runs[e][0], runs[e][1], names=("a", "b"))) for e in ENGINES}
    return {"pairs": pairs, "table": table, "summary": summary(table), "runs": runs, "throughput": speed,
            "seeds": [_scene(a).get("protocol", {}).get("seed") for a, _ in pairs], "scene_differences": diffs,
            "same_engine": same}


def summary(table: pd.DataFrame) -> dict:
    """Per quantity (v, Drr, Dtt): how many bins agree within 1 and 2 sigma, the largest |z| and mean z^2.

    Parameters
    ----------
    table : pandas.DataFrame
        The table of compare().

    Returns
    -------
    dict
        {q: {bins (with a finite z), within_1sigma, within_2sigma, max_abs_z, mean_z2}}; the last two None when no
        bin has a finite z.
    """
    res = {}
    for q in QUANTITIES:
        z = table[f"{q}_z"].to_numpy(float)
        z = np.abs(z[np.isfinite(z)])
        res[q] = {"bins": int(len(z)), "within_1sigma": int((z <= 1).sum()), "within_2sigma": int((z <= 2).sum()),
                  "max_abs_z": float(z.max()) if len(z) else None, "mean_z2": float(np.mean(z ** 2)) if len(z) else None}
    return res


def throughput(run_dir, stages=STAGES) -> dict:
    """Loop throughput of a run's stages from log.<stage>.lammps (the engines' "Loop time" lines).

    Parameters
    ----------
    run_dir : str or Path
        A run directory; absent logs are skipped.
    stages : sequence of str
        The stages whose logs are read.

    Returns
    -------
    dict
        atom_steps (sum N A), loop_s (wall s, sum T), steps (sum N), n_atoms (last loop's A), atom_steps_per_s
        (atom-steps per wall second; None without any loop) and stages (the logs read).
    """
    from inputs.runner.logs import parse_log

    steps = atom_steps = loop_s = 0.0
    atoms, found = 0, []
    for stage in stages:
        log = Path(run_dir) / f"log.{stage}.lammps"
        if not log.exists():
            continue
        found.append(stage)
        for t, n, a in parse_log(log.read_text(errors="replace"))["loops"]:
            steps += n
            atom_steps += n * a
            loop_s += t
            atoms = a
    return {"atom_steps": atom_steps, "loop_s": loop_s, "steps": int(steps), "n_atoms": atoms,
            "atom_steps_per_s": atom_steps / loop_s if loop_s > 0 else None, "stages": found}


def _scene(run_dir) -> dict:
    """The run's scene config (scene.json), {} when it has none."""
    return RunDir(run_dir).config_or_empty()


def engine_of(run_dir) -> str | None:
    """The DEM engine a run directory was rendered for: scene.json run.engine, else run.yaml's engine.

    Parameters
    ----------
    run_dir : str or Path
        The run directory (its scene.json, else run.yaml, is read).

    Returns
    -------
    str or None
        "lammps", "liggghts", or None when neither file says.
    """
    return RunDir(run_dir).engine_or_none()


def ranks_of(run_dir) -> int | None:
    """MPI ranks of a run (scene.json run.ranks).

    Parameters
    ----------
    run_dir : str or Path
        A run directory with or without scene.json.

    Returns
    -------
    int or None
        The rank count, None when unknown.
    """
    r = _scene(run_dir).get("run", {}).get("ranks")
    return int(r) if r is not None else None


def config_differences(a: dict, b: dict, ignore=()) -> list[str]:
    """The keys of every value that differs between two scene configs.

    Parameters
    ----------
    a, b : dict
        Scene configs (sections of key -> value).
    ignore : sequence of str
        "section.key" (or "section") entries to leave out.

    Returns
    -------
    list of str
        "section.key", or "section" for a top-level value, sorted.
    """
    out = []
    for sec in sorted(set(a) | set(b)):
        sa, sb = a.get(sec, {}), b.get(sec, {})
        if not (isinstance(sa, dict) and isinstance(sb, dict)):
            if sa != sb and sec not in ignore:
                out.append(sec)
            continue
        out += [f"{sec}.{k}" for k in sorted(set(sa) | set(sb))
                if sa.get(k) != sb.get(k) and f"{sec}.{k}" not in ignore]
    return out


def scene_differences(a_dir, b_dir) -> list[str]:
    """The keys of every scene value (scene.json config) that differs between two runs, except run.engine and run.ranks.

    run.engine and run.ranks are what a cross-engine pair changes on purpose.

    Parameters
    ----------
    a_dir, b_dir : str or Path
        Run directories.

    Returns
    -------
    list of str
        "section.key" entries; [] when either run has no scene.json.
    """
    a, b = _scene(a_dir), _scene(b_dir)
    if not a or not b:
        return []
    return config_differences(a, b, ignore=("run.engine", "run.ranks"))


def compare_pair(lammps_dir, liggghts_dir, time_blocks: int = 3) -> dict:
    """A LAMMPS run and its LIGGGHTS twin compared bin by bin, with each engine's loop throughput.

    Errors come from time blocks where the trajectory is at hand, else from the spread over grains only.

    Parameters
    ----------
    lammps_dir, liggghts_dir : str or Path
        The two run directories, in this order.
    time_blocks : int
        Time blocks for each run's errors (see load).

    Returns
    -------
    dict
        dirs, runs ({engine: load() table}), table (compare(); d/s, d^2/s), summary, throughput ({engine: throughput()
        plus ranks}), scene_differences, time_blocks (as used by both runs, else 0).

    Raises
    ------
    ValueError
        When a directory's scene says the other engine (arguments swapped).
    """
    dirs = {"lammps": Path(lammps_dir), "liggghts": Path(liggghts_dir)}
    for want, d in dirs.items():
        got = engine_of(d)
        if got is not None and got != want:
            raise ValueError(f"cross-engine: {d} is a {got} run (its scene.json run.engine), given as the "
                             f"{ENGINE_LABELS[want]} run; the order is LAMMPS_RUN_DIR LIGGGHTS_RUN_DIR")
    runs = {}
    for e, d in dirs.items():  # errors from time blocks where the trajectory is at hand, else over grains only
        try:
            runs[e] = load(d, time_blocks=time_blocks)
        except (FileNotFoundError, KeyError, ValueError):
            runs[e] = load(d)
    table = compare(runs["lammps"], runs["liggghts"])
    blocks = {e: bool(time_blocks >= 2 and "v_err_source" in r) for e, r in runs.items()}
    speed = {e: dict(throughput(d), ranks=ranks_of(d)) for e, d in dirs.items()}
    return {"dirs": dirs, "runs": runs, "table": table, "summary": summary(table), "throughput": speed,
            "scene_differences": scene_differences(dirs["lammps"], dirs["liggghts"]),
            "time_blocks": time_blocks if all(blocks.values()) else 0}
