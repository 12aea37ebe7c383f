# couette: LAMMPS 2D Couette shear -> trajectories -> the paper's diffusion measurements.
#   snakemake --cores 2                          the small preset (the README's main job)
#   snakemake --cores 2 --config runs='[tiny]'   any presets, by name
#   snakemake --cores 2 --configfile workflow/sweeps.yaml   the paper's sweeps (Paramspace)
#   snakemake --cores 2 --config runs='[tiny]' cross_engine='[tiny]'   tiny on LAMMPS and on LIGGGHTS, compared
from snakemake.utils import min_version

min_version("8.0")


configfile: os.path.join(workflow.basedir, "workflow", "config.yaml")


include: "workflow/rules/common.smk"
include: "workflow/rules/scene.smk"
include: "workflow/rules/analysis.smk"
include: "workflow/rules/report.smk"


rule all:
    default_target: True
    input:
        expand("results/{run}/analysis/{table}.csv", run=RUNS, table=ANALYSIS_TABLES),
        expand("results/{run}/model/walk/msd.csv", run=RUNS),
        expand("results/{sweep}/aggregate/shear_scaling.csv", sweep=SWEEPS),
        f"{REPORT_DIR}/report.md" if RUNS else [],


onsuccess:
    print("\ncouette: results are in " + ", ".join(os.path.abspath(f"results/{r}") for r in RUNS)
          + "  (analysis/*.csv: profile, msd, diffusivity, ...; model/: random walk, moments; log.*.lammps: LAMMPS logs)"
          + (f"\ncouette: the report is {os.path.abspath(REPORT_DIR)}/report.md (figures in figures/)" if RUNS else ""))
