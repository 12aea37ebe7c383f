# Scene stages: render decks and the run's plan.json (its one line printed), then prepare -> shear -> produce in LAMMPS (or LIGGGHTS: the run's engine).
# `couette run` fails the job with LAMMPS's own ERROR line, and also when a stage ends early
# with exit code 0 (fewer steps than asked) or loses grains. Production writes traj.partial.dcd
# and restarts; a stopped production resumes from its newest restart (`run N upto`) when the
# rule runs again, and traj.dcd appears only once it is complete (no --keep-incomplete needed).
# A shear stopped inside its deck resumes from its last chunk restart (shear.a/b.restart) the same way.

rule render:
    output:
        decks=expand("results/{{run}}/in.{stage}.lmp", stage=STAGES),
        meta=f"results/{{run}}/{RUN_YAML}",
        scene=f"results/{{run}}/{SCENE_JSON}",
    params:
        args=render_args,
    log:
        "results/{run}/logs/render.log",
    shell:
        "{COUETTE} render {params.args} --out results/{wildcards.run} --force > {log} 2>&1 && grep '^couette plan:' {log}"


rule prepare:
    input:
        rules.render.output.decks[0],
    output:
        restart="results/{run}/prepared.restart",
        data=f"results/{{run}}/{DATA_FILE}",
    wildcard_constraints:
        run=runs_on("lammps"),
    threads: lambda wc: ranks(wc)
    resources:
        tasks=lambda wc: ranks(wc),
        mpi="mpirun",
        runtime=planned_runtime("prepare"),
    log:
        "results/{run}/logs/prepare.log",
    shell:
        "{COUETTE} run results/{wildcards.run} --stage prepare --ranks {resources.tasks} --launcher {resources.mpi} --force > {log} 2>&1"


rule shear:
    input:
        rules.render.output.decks[1],
        rules.prepare.output.restart,
    output:
        "results/{run}/steady.restart",
    wildcard_constraints:
        run=runs_on("lammps"),
    threads: lambda wc: ranks(wc)
    resources:
        tasks=lambda wc: ranks(wc),
        mpi="mpirun",
        runtime=planned_runtime("shear"),
    log:
        "results/{run}/logs/shear.log",
    shell:
        "{COUETTE} run results/{wildcards.run} --stage shear --ranks {resources.tasks} --launcher {resources.mpi} "
        "--force --resume-if-stopped > {log} 2>&1"


rule produce:
    input:
        rules.render.output.decks[2],
        rules.shear.output[0],
    output:
        traj=f"results/{{run}}/{TRAJECTORY['lammps']}",
        restart="results/{run}/produced.restart",
    wildcard_constraints:
        run=runs_on("lammps"),
    threads: lambda wc: ranks(wc)
    resources:
        tasks=lambda wc: ranks(wc),
        mpi="mpirun",
        runtime=planned_runtime("produce"),
    log:
        "results/{run}/logs/produce.log",
    shell:
        "{COUETTE} run results/{wildcards.run} --stage produce --ranks {resources.tasks} --launcher {resources.mpi} "
        "--force --resume-if-stopped > {log} 2>&1"


# the same stages on LIGGGHTS (engine: liggghts, and the cross_engine twins <run>-liggghts): `couette run`
# reads the engine from the run's scene; the trajectory is a text dump (traj.dump). Rules of their own so
# that a profile can tell them apart: LIGGGHTS runs on one rank, never as an MPI job (the SLURM
# profile's srun and its 2-task minimum apply to the LAMMPS rules only).
use rule prepare as prepare_liggghts with:
    wildcard_constraints:
        run=runs_on("liggghts"),


use rule shear as shear_liggghts with:
    wildcard_constraints:
        run=runs_on("liggghts"),


use rule produce as produce_liggghts with:
    output:
        traj=f"results/{{run}}/{TRAJECTORY['liggghts']}",
        restart="results/{run}/produced.restart",
    wildcard_constraints:
        run=runs_on("liggghts"),
