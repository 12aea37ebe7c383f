"""A scene to its run directory: the decks of its engine (LAMMPS or LIGGGHTS), scene.json, run.yaml and plan.json."""
from __future__ import annotations

from pathlib import Path

from . import liggghts, render
from .guards import check_render_target
from .plan import make_plan
from .rundir import RunDir
from .scene import Scene, validate


def render_run(scene: Scene) -> tuple[dict[str, str], dict]:
    """The decks and run.yaml contents of a scene on its engine (run.engine: LAMMPS or LIGGGHTS).

    Parameters
    ----------
    scene : Scene
        A validated scene of either engine.

    Returns
    -------
    decks : dict of str to str
        Deck text per stage (prepare, shear, produce).
    meta : dict
        The run.yaml contents (render.run_metadata or liggghts.run_metadata).
    """
    if scene.config["run"]["engine"] == "liggghts":
        return liggghts.render_decks(scene), liggghts.run_metadata(scene)
    return render.render_decks(scene), render.run_metadata(scene)


def write_run_dir(scene: Scene, out: str | Path, force: bool = False) -> Path:
    """Write a scene's run directory: in.<stage>.lmp, scene.json, run.yaml and plan.json.

    scene.json holds the config and the derived numbers (Scene.summary); plan.json is inputs.plan's plan on the
    scene's run.ranks. The scene is validated again first (a caller may have changed run.ranks). Nothing is
    written when a check fails.

    Parameters
    ----------
    scene : Scene
        The scene to render.
    out : str or Path
        The run directory (created if absent).
    force : bool
        Overwrite decks (and a rendered scene) already in `out`.

    Returns
    -------
    Path
        The run directory.

    Raises
    ------
    FileExistsError
        `out` already holds decks or a rendered scene and force is False, or force would leave a different
        scene's run outputs beside the new run.yaml (guards.check_render_target).
    SceneError
        The scene's config fails validation.
    """
    validate(scene.config)
    rd = RunDir(out)
    existing = [p.name for p in rd.path.glob("in.*.lmp")] if rd.path.is_dir() else []
    if existing and not force:
        raise FileExistsError(f"{rd.path} already holds decks ({', '.join(sorted(existing))}); pass --force to overwrite")
    check_render_target(rd.path, scene.config, force)
    rd.path.mkdir(parents=True, exist_ok=True)
    decks, meta = render_run(scene)
    for stage, text in decks.items():
        rd.deck(stage).write_text(text)
    rd.write_scene({"config": scene.config, "derived": scene.summary()})
    rd.write_run_info(meta)
    rd.write_plan(make_plan(scene))
    return rd.path
