# The paper's sweeps, on the tiny preset so that they run on a laptop in minutes; put `small`
# (or `paper` on a cluster) for real statistics. Use: snakemake --cores 2 --configfile workflow/sweeps.yaml
runs: []
sweeps:
  # three simulated wheel speeds, each mapped onto a paper frequency so that the clock mapping is the
  # same: D/γ̇ must not depend on the speed if the flow is quasi-static (Fig. 9, rate independence)
  rates:
    preset: tiny
    rows:
      - {drive.wheel_speed: 0.075, drive.paper_frequency_mhz: 0.5}
      - {drive.wheel_speed: 0.15, drive.paper_frequency_mhz: 1.0}
      - {drive.wheel_speed: 0.3, drive.paper_frequency_mhz: 2.0}
  # independent packings: the seed-to-seed spread of every measurement
  seeds:
    preset: tiny
    rows:
      - {protocol.seed: 101}
      - {protocol.seed: 202}
  # frame intervals (Fig. 3: which velocities a frame rate resolves)
  frames:
    preset: tiny
    rows:
      - {output.frame_dt_s: 0.5}
      - {output.frame_dt_s: 2.0}
