"""What run directories' scenes (scene.json) say: each run's engine and MPI ranks, how two scenes differ, seed groups.

Used by postproc.cross_engine to check a pair's order and to pool seeds of one scene, and by the benchmarks.
No physical units: engine names, rank counts and "section.key" names of scene values.
"""
from __future__ import annotations

import json

from inputs.rundir import RunDir

ENGINES = ("lammps", "liggghts")
ENGINE_LABELS = {"lammps": "LAMMPS", "liggghts": "LIGGGHTS"}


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
        c = json.loads(json.dumps(scene_of(d)))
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


def scene_of(run_dir) -> dict:
    """The run's scene config (scene.json), {} when it has none.

    Parameters
    ----------
    run_dir : str or Path
        A run directory.

    Returns
    -------
    dict
        The scene's sections (key -> value, in the scene's own units), or {}.
    """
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
    r = scene_of(run_dir).get("run", {}).get("ranks")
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
    a, b = scene_of(a_dir), scene_of(b_dir)
    if not a or not b:
        return []
    return config_differences(a, b, ignore=("run.engine", "run.ranks"))
