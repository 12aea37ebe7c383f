# Report: the paper's figures (Figs. 1-20) and numbers beside the simulated ones, from every run's analysis.
# The first run in RUNS is the main run (single-run figures); all runs feed the multi-run figures
# (Fig. 3 frame rates, Fig. 9 wheel rates, Fig. 16 phi_min). Needs RUNS, ANALYSIS_TABLES and COUETTE
# from common.smk; include after it:  include: "workflow/rules/report.smk"

REPORT_DIR = "results/report"


rule report:
    input:
        expand("results/{run}/analysis/{table}.csv", run=RUNS, table=ANALYSIS_TABLES),
    output:
        md=f"{REPORT_DIR}/report.md",
        numbers=f"{REPORT_DIR}/numbers.csv",
    params:
        runs=lambda wildcards: " ".join(f"results/{run}" for run in RUNS),
        out=REPORT_DIR,
    log:
        f"{REPORT_DIR}/logs/report.log",
    shell:
        "{COUETTE} report {params.runs} --out {params.out} > {log} 2>&1"
