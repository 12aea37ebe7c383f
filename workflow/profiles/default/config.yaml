# Local runs: the LAMMPS rules start their ranks with `mpirun` from the mpich wheel
# (resources.mpi = "mpirun", set in workflow/rules/scene.smk), one core per rank.
#   snakemake --workflow-profile workflow/profiles/default --config 'runs=[tiny]'
# Snakemake picks this profile up by itself only when it sits at profiles/default next to
# the Snakefile or in the working directory; the top-level Snakefile needs --workflow-profile.
cores: all
printshellcmds: true
show-failed-logs: true
rerun-incomplete: true
