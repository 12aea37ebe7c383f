"""The run-directory contract: file names per engine, and readers/writers of scene.json, run.yaml, timing files.

A run directory, written by `couette render` and filled by `couette run`, holds:

  in.<stage>.lmp         the decks (both engines use this name)
  scene.json             {"config": validated scene config, "derived": Scene.summary()} (sim units: d, lj time)
  run.yaml               what an analysis needs to read the trajectory (geometry in trajectory length units)
  system.data            the prepared packing (LAMMPS data file)
  traj.dcd | traj.dump   the production trajectory, LAMMPS | LIGGGHTS; traj.partial.* until production completes
  timing.<stage>.json    the stage record of `couette run` (wall seconds, steps, checks)
  plan.json              the run's plan before it starts (inputs.plan: atoms, steps, predicted seconds, bytes)

Every reader and writer of these files goes through this module; the text formats are fixed
(scene.json and timing files: JSON indented by 2 with a final newline; run.yaml: yaml.safe_dump, key order kept).
"""
from __future__ import annotations

import json
from pathlib import Path

import yaml

SCENE_JSON = "scene.json"
RUN_YAML = "run.yaml"
DATA_FILE = "system.data"
CONTACTS = "contacts.dump"
PLAN_JSON = "plan.json"
ENGINES = ("lammps", "liggghts")
STAGES = ("prepare", "shear", "produce")  # in order; each has its deck in.<stage>.lmp and log log.<stage>.lammps
TRAJECTORY = {"lammps": "traj.dcd", "liggghts": "traj.dump"}
PARTIAL_TRAJECTORY = {"lammps": "traj.partial.dcd", "liggghts": "traj.partial.dump"}
RESUME_FILES = ("produce.a.restart", "produce.b.restart")  # production restarts, written alternately
SHEAR_RESTARTS = ("shear.a.restart", "shear.b.restart")  # the shear's restarts at chunk boundaries, alternately
# a resumed shear's chunk means (appended to the shear's own once its deck ends) and the stopped deck's log
SHEAR_RESUMED = {"torque_shear.resume.dat": "torque_shear.dat", "shear_trace.resume.dat": "shear_trace.dat"}
SHEAR_STOPPED_LOG = "log.shear.stopped.lammps"
# config keys added after runs already existed -> the value every earlier run was rendered with; RunDir.config()
# fills them in, so that an older scene.json still validates and means what it did
ADDED_CONFIG_KEYS = {("contact", "base_v_reg_over_wheel"): 0.01}


def stage_outputs(engine: str = "lammps") -> dict[str, tuple[str, ...]]:
    """The files each stage writes on `engine` (a stage whose outputs exist has run).

    Parameters
    ----------
    engine : str
        lammps or liggghts (the trajectory's name differs).

    Returns
    -------
    dict of str to tuple of str
        File names (relative to the run directory) per stage: prepare, shear, produce.

    Raises
    ------
    ValueError
        For an engine that is neither of ENGINES.
    """
    if engine not in ENGINES:
        raise ValueError(f"run.engine = {engine!r}: must be one of {', '.join(ENGINES)}")
    return {"prepare": ("prepared.restart", DATA_FILE), "shear": ("steady.restart",),
            "produce": (TRAJECTORY[engine], "produced.restart")}


def timing_name(stage: str) -> str:
    """The file name of a stage's record: timing.<stage>.json.

    Parameters
    ----------
    stage : str
        A stage name (prepare, shear, produce, resume).

    Returns
    -------
    str
        The file name.
    """
    return f"timing.{stage}.json"


def _json_text(d: dict) -> str:
    return json.dumps(d, indent=2) + "\n"


class RunDir:
    """One run directory: its file names (by the run's engine) and its metadata files.

    Parameters
    ----------
    path : str or Path
        The run directory (need not exist yet for the writers).

    Attributes: path, scene_file (scene.json), run_file (run.yaml), data_file (system.data), contacts
    (contacts.dump); trajectory and partial_trajectory depend on the engine (properties).
    """

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.scene_file, self.run_file = self.path / SCENE_JSON, self.path / RUN_YAML
        self.data_file, self.contacts = self.path / DATA_FILE, self.path / CONTACTS

    def __repr__(self) -> str:
        return f"RunDir({str(self.path)!r})"

    def __truediv__(self, name: str) -> Path:
        return self.path / name

    # ---- readers ----
    def has_scene(self) -> bool:
        """Whether scene.json exists.

        Returns
        -------
        bool
            True when scene.json is there; False e.g. for a bare trajectory directory.
        """
        return self.scene_file.is_file()

    def has_run_info(self) -> bool:
        """Whether run.yaml exists.

        Returns
        -------
        bool
            True once `couette render` has written it.
        """
        return self.run_file.is_file()

    def scene(self) -> dict:
        """The contents of scene.json.

        Returns
        -------
        dict
            {"config": the validated scene config, "derived": Scene.summary()} (sim units: d, lj time).

        Raises
        ------
        FileNotFoundError
            scene.json is absent (the message names it).
        """
        if not self.scene_file.is_file():
            raise FileNotFoundError(f"{self.scene_file} does not exist; render the scene first "
                                    f"(couette render --out {self.path})")
        return json.loads(self.scene_file.read_text())

    def config(self) -> dict:
        """The scene config stored in scene.json, with keys added since the run was rendered filled in.

        Not re-validated (see inputs.scene.validate); a key in ADDED_CONFIG_KEYS that the file lacks gets the value
        the run was rendered with.

        Returns
        -------
        dict
            The config.
        """
        cfg = self.scene()["config"]
        for (section, key), value in ADDED_CONFIG_KEYS.items():
            if section in cfg:
                cfg[section].setdefault(key, value)
        return cfg

    def config_or_empty(self) -> dict:
        """The scene config, or {} for a directory without scene.json (e.g. a trajectory from elsewhere).

        Returns
        -------
        dict
            The config, or {}.
        """
        return self.scene().get("config", {}) if self.has_scene() else {}

    def run_info(self) -> dict:
        """run.yaml as a dict (file names in it are relative to the run directory).

        Returns
        -------
        dict
            The run metadata (render.run_metadata; geometry in trajectory length units, frame_dt in paper s).

        Raises
        ------
        FileNotFoundError
            run.yaml is absent.
        ValueError
            run.yaml is not a mapping.
        """
        if not self.run_file.is_file():
            raise FileNotFoundError(f"{self.run_file} does not exist (give a run directory made by `couette render`)")
        info = yaml.safe_load(self.run_file.read_text()) or {}
        if not isinstance(info, dict):
            raise ValueError(f"{self.run_file} must be a YAML mapping")
        return info

    @property
    def engine(self) -> str:
        """"lammps" or "liggghts": scene.json's run.engine, else run.yaml's engine, else "lammps"."""
        return self.engine_or_none() or "lammps"

    def engine_or_none(self) -> str | None:
        """The engine recorded in scene.json (run.engine) or run.yaml (engine).

        Returns
        -------
        str or None
            lammps or liggghts; None when neither file says.
        """
        eng = self.config_or_empty().get("run", {}).get("engine")
        if eng is None and self.has_run_info():
            eng = self.run_info().get("engine")
        return eng

    @property
    def trajectory(self) -> Path:
        """The complete production trajectory: traj.dcd (lammps) or traj.dump (liggghts)."""
        return self.path / TRAJECTORY[self.engine]

    @property
    def partial_trajectory(self) -> Path:
        """Where production writes until it is complete: traj.partial.dcd or traj.partial.dump."""
        return self.path / PARTIAL_TRAJECTORY[self.engine]

    def stage_outputs(self) -> dict[str, tuple[str, ...]]:
        """The files each stage writes on this run's engine (the module's stage_outputs).

        Returns
        -------
        dict of str to tuple of str
            File names per stage.
        """
        return stage_outputs(self.engine)

    def deck(self, stage: str) -> Path:
        """A stage's deck, in.<stage>.lmp.

        Parameters
        ----------
        stage : str
            prepare, shear or produce; resume is the deck that continues a stopped production.

        Returns
        -------
        Path
            in.<stage>.lmp below the run directory (it may not exist yet).
        """
        return self.path / f"in.{stage}.lmp"

    def log(self, stage: str) -> Path:
        """A stage's engine log, log.<stage>.lammps.

        Parameters
        ----------
        stage : str
            The stage whose engine wrote the log (LIGGGHTS too uses the .lammps ending).

        Returns
        -------
        Path
            Where the engine writes it.
        """
        return self.path / f"log.{stage}.lammps"

    def timing_file(self, stage: str) -> Path:
        """A stage's record file, timing.<stage>.json.

        Parameters
        ----------
        stage : str
            Named as in timing_name.

        Returns
        -------
        Path
            The record's file, whether or not `couette run` has written it.
        """
        return self.path / timing_name(stage)

    def timing(self, stage: str) -> dict | None:
        """The stage record timing.<stage>.json.

        Parameters
        ----------
        stage : str
            Whose record: prepare, shear, produce, or resume after a stopped production.

        Returns
        -------
        dict or None
            The record (wall_s in wall seconds, steps, ...), or None if that stage has none or it is unreadable.
        """
        f = self.timing_file(stage)
        try:
            return json.loads(f.read_text())
        except (OSError, ValueError):
            return None

    def timings(self) -> dict[str, dict]:
        """Every readable stage record, by stage name, in sorted file order.

        Returns
        -------
        dict of str to dict
            Stage records by stage name.
        """
        out = {}
        for f in sorted(self.path.glob("timing.*.json")):
            record = self.timing(f.stem.split(".", 1)[1])
            if record is not None:
                out[f.stem.split(".", 1)[1]] = record
        return out

    # ---- writers ----
    def write_scene(self, d: dict) -> Path:
        """Write scene.json, creating the directory if needed.

        Parameters
        ----------
        d : dict
            {"config": ..., "derived": ...}.

        Returns
        -------
        Path
            scene.json.
        """
        self.path.mkdir(parents=True, exist_ok=True)
        self.scene_file.write_text(_json_text(d))
        return self.scene_file

    def write_run_info(self, d: dict) -> Path:
        """Write run.yaml, keys in the order given, creating the directory if needed.

        Parameters
        ----------
        d : dict
            The run metadata (render.run_metadata).

        Returns
        -------
        Path
            run.yaml.
        """
        self.path.mkdir(parents=True, exist_ok=True)
        self.run_file.write_text(yaml.safe_dump(d, sort_keys=False))
        return self.run_file

    def write_plan(self, d: dict) -> Path:
        """Write plan.json.

        Parameters
        ----------
        d : dict
            The plan (inputs.plan.make_plan).

        Returns
        -------
        Path
            plan.json.
        """
        f = self.path / PLAN_JSON
        f.write_text(_json_text(d))
        return f

    def plan(self) -> dict | None:
        """The contents of plan.json.

        Returns
        -------
        dict or None
            The plan, or None if the run has none (rendered before plans existed).
        """
        f = self.path / PLAN_JSON
        return json.loads(f.read_text()) if f.is_file() else None

    def write_timing(self, stage: str, d: dict) -> Path:
        """Write timing.<stage>.json.

        Parameters
        ----------
        stage : str
            The stage name.
        d : dict
            A JSON-serialisable stage record.

        Returns
        -------
        Path
            The written file.
        """
        f = self.timing_file(stage)
        f.write_text(_json_text(d))
        return f
