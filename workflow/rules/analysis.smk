# Post-processing: the paper's measurements on the production trajectory.

rule analyze:
    input:
        traj="results/{run}/traj.dcd",
        data="results/{run}/system.data",
        meta="results/{run}/run.yaml",
    output:
        expand("results/{{run}}/analysis/{table}.csv", table=ANALYSIS_TABLES),
    params:
        bin_width=config["analysis"]["bin_width"],
        fit=" ".join(str(t) for t in config["analysis"]["fit_window"]),
        flow=config["analysis"]["flow_removal"],
    log:
        "results/{run}/logs/analyze.log",
    shell:
        "{COUETTE} analyze --config {input.meta} --bin-width {params.bin_width} --fit-window {params.fit} "
        "--flow-removal {params.flow} --out results/{wildcards.run}/analysis > {log} 2>&1"


rule aggregate:
    input:
        lambda wc: expand("{run}/analysis/diffusivity.csv", run=sweep_runs(wc)),
    output:
        "results/{sweep}/aggregate/shear_scaling.csv",
        "results/{sweep}/aggregate/rate_independence.csv",
        "results/{sweep}/aggregate/diffusivity_all.csv",
    params:
        runs=lambda wc: " ".join(sweep_runs(wc)),
    wildcard_constraints:
        sweep="[A-Za-z0-9_-]+",
    log:
        "results/{sweep}/aggregate/aggregate.log",
    shell:
        "{COUETTE} aggregate {params.runs} --out results/{wildcards.sweep}/aggregate > {log} 2>&1"
