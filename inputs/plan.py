"""A run's plan before it starts: atoms, steps and atom-steps per stage, predicted CPU and wall seconds, disk bytes
and the analysis's peak memory.

Exact: atoms, steps (prepare = grow + relax; shear between its minimum and maximum; production) and the DCD
trajectory's bytes (inputs.runner.dcd.dcd_size, production_frames + 1 frames: step 0 is written too).
Estimates: the contact dumps and restart files (bytes per contact and per atom measured on the tiny preset),
the analysis's peak memory (bytes per grain-frame), and the CPU and wall seconds (throughput.py). CPU and wall
seconds of the shear stage are for its maximum (what a job must ask for); "shear_min" is its minimum.
LIGGGHTS runs (run.engine) are planned with LAMMPS's rates (bench_cross_engine.md: LIGGGHTS ran 1.19x faster).
"""
from __future__ import annotations

import math

from .render import layout
from .runner.dcd import dcd_size
from .scene import Scene
from .throughput import Throughput, base_friction_factor, default_throughput

# contact dumps: LAMMPS's `dump local` text, one line per touching pair (index, 2 ids, 5 floats at %.10g) and a
# 9-line header per dump; 1.8 contacts per flowing grain, walls included, ~78 bytes a line: tiny preset, both styles.
CONTACT_LINE_BYTES = 78
CONTACT_DUMP_HEADER_BYTES = 200
CONTACTS_PER_GRAIN = 1.8
# restarts: binary, ~270 bytes per atom with the contact histories (tiny 265, small 275, both pair styles);
# prepared, steady and produced, and production's two alternating ones
RESTART_BYTES_PER_ATOM = 270
RESTART_FILES = 5
# the analysis holds the frames x grains positions several times over (float32 x, y from the DCD, float64 r,
# theta, unwrapped angles and displacements): bytes per grain-frame at its peak (counted, not measured)
ANALYSIS_BYTES_PER_GRAIN_FRAME = 64


def stage_steps(scene: Scene) -> dict[str, int]:
    """Steps per stage (exact: the decks' own numbers).

    Parameters
    ----------
    scene : Scene
        The validated scene: its protocol and derived step counts.

    Returns
    -------
    dict of str to int
        prepare (grow + relax), shear_min, shear_max, produce, in steps.
    """
    p = scene.config["protocol"]
    return {"prepare": p["grow_steps"] + p["relax_steps"], "shear_min": scene.shear_min_steps,
            "shear_max": scene.shear_max_steps, "produce": scene.production_steps}


def disk_bytes(scene: Scene) -> dict[str, int]:
    """Bytes a run writes: trajectory (exact), contacts and restarts (estimates).

    Parameters
    ----------
    scene : Scene
        The validated scene; its atom count, frames and dump intervals set the sizes.

    Returns
    -------
    dict of str to int
        trajectory, contacts (0 without contact dumps), restarts, in bytes.
    """
    frames = scene.production_frames + 1
    traj = dcd_size(scene.n_atoms, frames)
    contacts = 0
    if scene.contact_every > 0:
        dumps = scene.production_steps // scene.contact_every + 1
        contacts = int(dumps * (CONTACT_DUMP_HEADER_BYTES
                                + CONTACTS_PER_GRAIN * scene.n_flow * CONTACT_LINE_BYTES))
    restarts = RESTART_FILES * RESTART_BYTES_PER_ATOM * scene.n_atoms
    return {"trajectory": traj, "contacts": contacts, "restarts": restarts}


def make_plan(scene: Scene, ranks: int | None = None, throughput: Throughput | None = None) -> dict:
    """The run's plan (JSON-ready): its size, predicted CPU and wall seconds, disk bytes and analysis memory.

    Parameters
    ----------
    scene : Scene
        The validated scene to plan.
    ranks : int, optional
        MPI ranks (default: the scene's run.ranks).
    throughput : Throughput, optional
        The throughput model (default: the measured one, throughput.default_throughput()).

    Returns
    -------
    dict
        scene, engine, ranks, pair_style, atoms, grains; steps (stage_steps) and atom_steps per stage;
        cpu_s and wall_s per stage and total (seconds; shear at its maximum); disk_bytes (bytes);
        analysis_memory_bytes; throughput (atom-steps per CPU second per stage, where measured, ghost factor,
        base_friction_factor,
        imbalance, layout); which entries are exact and which estimates; cpu_s_per_revolution (CPU seconds of
        production per wheel revolution).
    """
    tp = throughput or default_throughput()
    ranks = int(ranks or scene.config["run"]["ranks"])
    style = scene.config["contact"]["pair_style"]
    steps = stage_steps(scene)
    n = scene.n_atoms
    per_stage = {"prepare": steps["prepare"], "shear": steps["shear_max"], "produce": steps["produce"]}
    atom_steps = {st: n * s for st, s in per_stage.items()}
    bf = base_friction_factor(scene.config)
    cpu = {st: tp.cpu_seconds(style, st, a, n, ranks, bf) for st, a in atom_steps.items()}
    imbalance = tp.imbalance(scene, ranks)
    wall = {st: c / ranks * imbalance for st, c in cpu.items()}
    for d in (atom_steps, cpu, wall):
        d["total"] = sum(d.values())
    grain_frames = scene.n_flow * (scene.production_frames + 1)
    return {
        "scene": scene.config["name"], "engine": scene.config["run"]["engine"], "ranks": ranks, "pair_style": style, "atoms": n, "grains": scene.n_flow,
        "steps": steps, "atom_steps": atom_steps,
        "cpu_s": {k: round(v, 3) for k, v in cpu.items()}, "wall_s": {k: round(v, 3) for k, v in wall.items()},
        "disk_bytes": disk_bytes(scene),
        "analysis_memory_bytes": int(ANALYSIS_BYTES_PER_GRAIN_FRAME * grain_frames),
        "throughput": {"atom_steps_per_cpu_s": tp.rates[style], "measured": tp.source,
                       "ghost_factor": round(tp.ghost_factor(n, ranks), 4), "imbalance": round(imbalance, 4),
                       "base_friction_factor": round(bf, 4),
                       "layout": layout(scene.config, ranks)},
        "exact": ["atoms", "steps", "atom_steps", "disk_bytes.trajectory"],
        "estimates": ["cpu_s", "wall_s", "disk_bytes.contacts", "disk_bytes.restarts", "analysis_memory_bytes"],
        "cpu_s_per_revolution": round(tp.cpu_seconds(style, "produce", n * scene.wheel_period / scene.dt, n, ranks,
                                                     bf), 3),
    }


def _human_bytes(b: float) -> str:
    for unit in ("B", "kB", "MB", "GB", "TB"):
        if b < 1000 or unit == "TB":
            return f"{b:.3g} {unit}"
        b /= 1000
    return f"{b:.3g} TB"


def _human_seconds(s: float) -> str:
    if s < 120:
        return f"{s:.3g} s"
    if s < 7200:
        return f"{s / 60:.3g} min"
    return f"{s / 3600:.3g} h"


def plan_line(plan: dict) -> str:
    """The one line the workflow prints for a run: atoms, steps, predicted wall time on its ranks.

    Parameters
    ----------
    plan : dict
        The run's plan (make_plan's dict, or plan.json read back).

    Returns
    -------
    str
        The line (times in s, min or h; trajectory size in B, kB, MB, ...).
    """
    st = plan["steps"]
    return (f"couette plan: {plan['scene']}: {plan['atoms']} atoms; steps prepare {st['prepare']}, shear "
            f"{st['shear_min']}-{st['shear_max']}, produce {st['produce']}; predicted {_human_seconds(plan['wall_s']['total'])} "
            f"wall on {plan['ranks']} rank(s) ({plan['cpu_s']['total'] / 3600:.3g} CPU-h, shear at its maximum); "
            f"trajectory {_human_bytes(plan['disk_bytes']['trajectory'])}")


def plan_text(plan: dict) -> str:
    """A human-readable table of the plan.

    Parameters
    ----------
    plan : dict
        A plan, as make_plan returns it or plan.json holds it.

    Returns
    -------
    str
        The table: steps, atom-steps, CPU and wall time per stage; disk, memory and throughput lines.
    """
    rows = [f"couette plan: scene {plan['scene']}, {plan['atoms']} atoms ({plan['grains']} grains), "
            f"pair style {plan['pair_style']}, {plan['ranks']} rank(s)",
            f"{'stage':<10}{'steps':>14}{'atom-steps':>14}{'CPU':>12}{'wall':>12}"]
    st = plan["steps"]
    steps = {"prepare": str(st["prepare"]), "shear": f"{st['shear_min']}-{st['shear_max']}",
             "produce": str(st["produce"]), "total": ""}
    for stage in ("prepare", "shear", "produce", "total"):
        rows.append(f"{stage:<10}{steps[stage]:>14}{plan['atom_steps'][stage]:>14.3g}"
                    f"{_human_seconds(plan['cpu_s'][stage]):>12}{_human_seconds(plan['wall_s'][stage]):>12}")
    d = plan["disk_bytes"]
    rows.append(f"disk: trajectory {_human_bytes(d['trajectory'])} (exact), contacts {_human_bytes(d['contacts'])}, "
                f"restarts {_human_bytes(d['restarts'])} (estimates); analysis peak memory "
                f"~{_human_bytes(plan['analysis_memory_bytes'])}")
    t = plan["throughput"]
    rows.append(f"throughput: {t['measured']}; ghost factor {t['ghost_factor']}, imbalance {t['imbalance']} "
                f"({t['layout']} layout); shear times at its maximum")
    return "\n".join(rows)


def runtime_minutes(plan: dict, stage: str, safety: float, floor: int = 10) -> int:
    """Minutes a cluster job for `stage` should ask for: the plan's wall seconds x safety, at least `floor`.

    Parameters
    ----------
    plan : dict
        A plan from make_plan.
    stage : str
        prepare, shear, produce or total.
    safety : float
        Factor on the predicted wall time (dimensionless).
    floor : int
        Least minutes asked for.

    Returns
    -------
    int
        Minutes, rounded up.
    """
    return max(floor, int(math.ceil(plan["wall_s"][stage] * safety / 60.0)))
