# Shared helpers: config validation, the runs (presets and Paramspace sweeps), per-run numbers.
import shlex
import sys

import pandas as pd
from snakemake.utils import Paramspace, validate

from inputs.scene import Scene, load_config, parse_set

validate(config, os.path.join(workflow.basedir, "workflow", "schemas", "config.schema.yaml"))

ANALYSIS_TABLES = ["profile", "msd", "diffusivity", "diffusivity_gk", "angles", "phi_min"]

# run name -> (preset, overrides); a plain preset runs under its own name, a sweep row under
# <sweep>/<params>, its params spelled by Paramspace (single_wildcard: one wildcard, `instance` filled)
RUN_SPECS = {name: {"preset": name, "set": []} for name in config["runs"]}
SWEEPS = {}
for sweep, spec in config.get("sweeps", {}).items():
    rows = pd.DataFrame(spec["rows"])
    # Paramspace spells params as name~value; a dotted name would not survive its formatting, so the
    # columns are the keys' leaf names (section.key -> key), which must then be unique in the sweep
    full = {key.split(".", 1)[1]: key for key in rows.columns}
    if len(full) != len(rows.columns):
        raise ValueError(f"sweeps.{sweep}: two swept keys share a name after the section: {list(rows.columns)}")
    space = Paramspace(rows.rename(columns=lambda k: k.split(".", 1)[1]), filename_params="*", param_sep="~",
                       single_wildcard="params")
    SWEEPS[sweep] = space
    for pattern in space.instance_patterns:
        row = space.instance({"params": pattern})
        RUN_SPECS[f"{sweep}/{pattern}"] = {"preset": spec["preset"],
                                           "set": [f"{full[k]}={v}" for k, v in row.items() if pd.notna(v)]}
ENGINE = config.get("engine", "lammps")
TRAJ = "traj.dump" if ENGINE == "liggghts" else "traj.dcd"
for spec in RUN_SPECS.values():
    spec["set"] += [f"run.engine={ENGINE}"] + (["run.ranks=1"] if ENGINE == "liggghts" else [])
RUNS = list(RUN_SPECS)
# every run's scene is validated now, before any job starts: a bad value fails the whole workflow at once
SCENES = {run: Scene(load_config(preset=s["preset"], overrides=parse_set(s["set"]))) for run, s in RUN_SPECS.items()}


def ranks(wildcards):
    return int(SCENES[wildcards.run].config["run"]["ranks"])


def render_args(wildcards):
    spec = RUN_SPECS[wildcards.run]
    return " ".join(["--preset", spec["preset"]] + [f"--set {shlex.quote(s)}" for s in spec["set"]])


def sweep_runs(wildcards):
    return [f"results/{wildcards.sweep}/{p}" for p in SWEEPS[wildcards.sweep].instance_patterns]


# the project's CLI through this interpreter, so rules work without an activated venv
COUETTE = f"{sys.executable} -m postproc.cli"
