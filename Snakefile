# couette: LAMMPS 2D Couette shear -> trajectories -> the paper's diffusion measurements.
#   snakemake --cores 2                          the small preset (the README's main job)
#   snakemake --cores 2 --config runs='[tiny]'   any presets, by name
#   snakemake --cores 2 --configfile workflow/sweeps.yaml   the paper's sweeps (Paramspace)
from snakemake.utils import min_version

min_version("8.0")


configfile: os.path.join(workflow.basedir, "workflow", "config.yaml")


include: "workflow/rules/common.smk"
include: "workflow/rules/scene.smk"
include: "workflow/rules/analysis.smk"


rule all:
    default_target: True
    input:
        expand("results/{run}/analysis/{table}.csv", run=RUNS, table=ANALYSIS_TABLES),
        expand("results/{run}/model/walk/msd.csv", run=RUNS),
        expand("results/{sweep}/aggregate/shear_scaling.csv", sweep=SWEEPS),


onsuccess:
    print("\ncouette: results are in " + ", ".join(os.path.abspath(f"results/{r}") for r in RUNS)
          + "  (analysis/*.csv: profile, msd, diffusivity, ...; log.*.lammps: LAMMPS logs)")
