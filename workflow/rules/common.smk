# Shared helpers: config validation, run names, per-run numbers read from the presets.
import sys

from snakemake.utils import validate

from inputs.scene import Scene, load_config

validate(config, os.path.join(workflow.basedir, "workflow", "schemas", "config.schema.yaml"))

RUNS = list(config["runs"])
ANALYSIS_TABLES = ["profile", "msd", "diffusivity", "diffusivity_gk", "angles", "phi_min"]
SCENES = {run: Scene(load_config(preset=run)) for run in RUNS}  # validated before any job starts


def ranks(wildcards):
    return int(SCENES[wildcards.run].config["run"]["ranks"])


# the project's CLI through this interpreter, so rules work without an activated venv
COUETTE = f"{sys.executable} -m postproc.cli"
