# Runs to make: each is a preset name (tiny, small, paper). Override on the command line:
#   snakemake --cores 2 --config runs='[tiny]'
runs: [small]
# analysis options passed to `couette analyze`
analysis:
  bin_width: 1.0          # d
  fit_window: [5.0, 30.0] # paper seconds
  flow_removal: current   # current | initial | none
