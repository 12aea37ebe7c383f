"""A LAMMPS run and its LIGGGHTS twin (or seed ensembles of both) compared bin by bin, with each engine's speed.

Used by `couette report --cross-engine LAMMPS_RUN_DIR LIGGGHTS_RUN_DIR` and by benchmarks/bench_cross_engine.py.
The pieces: postproc.run_bins (each run's values and 1-sigma errors per r bin), postproc.bin_comparison (z per
bin, seed-ensemble means), postproc.run_scenes (engine, ranks, scene differences), postproc.loop_throughput.

Units: r = R - R_i in mean grain diameters d from the wheel surface (bins keyed by r_lo, r_hi); v_theta in
d/s and D_rr, D_tt (D_θθ) in d^2/s, both on the paper's clock; errors 1 sigma; z = (b - a) / sqrt(sigma_a^2 +
sigma_b^2) dimensionless (a = LAMMPS, b = LIGGGHTS); throughput in atom-steps per second of wall time.
"""
from __future__ import annotations

from pathlib import Path

from .bin_comparison import compare, ensemble, summary
from .loop_throughput import throughput
from .run_bins import QUANTITIES, load
from .run_scenes import ENGINE_LABELS, ENGINES, engine_of, ranks_of, scene_differences, scene_of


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
            "seeds": [scene_of(a).get("protocol", {}).get("seed") for a, _ in pairs], "scene_differences": diffs,
            "same_engine": same}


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
