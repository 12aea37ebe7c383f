"""A rendered run directory's stages in order: each stage checked, its record written as timing.<stage>.json;
a stopped production resumed instead when asked."""
from __future__ import annotations

from collections.abc import Iterator

from ..rundir import STAGES, RunDir
from ..scene import Scene, validate
from .resume import can_resume, resume_production
from .shear_resume import can_resume_shear, fold_resumed_records, resume_shear
from .stage import finish_shear, run_checked_stage, shear_deck_finished


def load_scene(run_dir) -> Scene:
    """The validated Scene of a rendered run directory (its scene.json config).

    Parameters
    ----------
    run_dir : str or Path
        A directory written by `couette render`.

    Returns
    -------
    Scene
        The scene.
    """
    return Scene(validate(RunDir(run_dir).config()))


def run_stages(run_dir, stage: str = "all", ranks: int | None = None, launcher: str = "mpirun",
               force: bool = False, resume: bool = False, resume_if_stopped: bool = False,
               echo: bool = True) -> Iterator[dict]:
    """Run a rendered run directory's stages in order (or one), writing timing.<stage>.json after each.

    Parameters
    ----------
    run_dir : str or Path
        A directory written by `couette render` (its scene.json gives the scene and the engine).
    stage : str
        prepare, shear, produce, or all (default).
    ranks : int, optional
        MPI ranks (default: the scene's run.ranks).
    launcher : str
        mpirun or srun, when ranks > 1.
    force : bool
        Run a stage again although its outputs exist (else FileExistsError: nothing is overwritten silently).
    resume : bool
        Continue a stopped production from its newest restart (record written as timing.resume.json).
    resume_if_stopped : bool
        Resume only if a stopped production left a partial trajectory and a restart, else run normally,
        skipping the stages already complete (their record timing.<stage>.json and all their outputs exist). A
        shear stopped inside its deck goes on from its last chunk restart (shear_resume.resume_shear; from its
        prepared packing when it left none), and one whose deck had finished (the runner stopped while extending
        or checking it) is completed from its log (stage.finish_shear) without running the deck again; both
        also with `force`, as production resumes (the workflow's rules pass both). Any other stage that left
        outputs but no record still raises FileExistsError.
    echo : bool
        Echo the engine's screen output.

    Yields
    ------
    dict
        Each stage record (stage.run_checked_stage; resume.resume_production) once it is written.
    """
    rd = RunDir(run_dir)
    scene = load_scene(rd.path)
    stages = STAGES if stage == "all" else (stage,)
    ranks = ranks or scene.config["run"]["ranks"]
    if resume or (resume_if_stopped and stage in ("produce", "all") and can_resume(rd.path)):
        record = resume_production(scene, rd.path, ranks=ranks, launcher=launcher, echo=echo)
        rd.write_timing("resume", record)
        yield record
        return
    outputs = rd.stage_outputs()
    if resume_if_stopped and "shear" in stages:
        fold_resumed_records(rd.path)  # a resumed shear's chunk means, if its runner stopped before folding them
    for st in stages:
        done = [f for f in outputs[st] if (rd.path / f).exists()]
        if resume_if_stopped and not force and rd.timing(st) is not None and len(done) == len(outputs[st]):
            continue
        finished = st == "shear" and resume_if_stopped and shear_deck_finished(rd.path)
        if finished or (st == "shear" and resume_if_stopped and can_resume_shear(rd.path)):
            finish = finish_shear if finished else resume_shear
            record = finish(scene, rd.path, ranks=ranks, launcher=launcher, echo=echo)
            rd.write_timing(st, record)
            yield record
            continue
        if done and not force:
            raise FileExistsError(f"{rd.path}: stage {st} already wrote {', '.join(done)}; pass --force to run it again")
        record = run_checked_stage(scene, rd.path, st, ranks=ranks, launcher=launcher, echo=echo)
        rd.write_timing(st, record)
        yield record
