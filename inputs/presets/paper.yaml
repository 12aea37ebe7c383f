# paper: the experiment's cell at full size (R_i = 44.6 d, R_o = 110.9 d, ~37,000 grains at 0.82); for HPC.
name: paper
geometry: {wheel_radius: 44.6, ring_radius: 110.9}
grains: {small_diameter: 0.42, large_diameter: 0.50, small_fraction: 0.75, area_fraction: 0.82, density: 1.0}
walls: {tooth_diameter: 0.913, tooth_gap: 0.0}
contact: {model: hooke, kn: 10000.0, kt_over_kn: 0.8, restitution: 0.5, friction: 0.5, pair_style: granular, base_friction: 0.0, rolling_friction: 0.0, gravity: 1.0}
time: {dt_over_tc: 0.1}
drive: {wheel_speed: 0.05, paper_frequency_mhz: 1.0, max_inertial_number: 0.1}
protocol: {seed: 2004, grow_from: 0.5, grow_steps: 200000, relax_steps: 100000, shear_revolutions: 1.0, steady_chunk_revolutions: 0.1, steady_tolerance: 0.05, require_steady: true, max_shear_revolutions: 5.0, production_s: 1500.0}
output: {frame_dt_s: 1.0, contact_dt_s: 10.0, restart_dt_s: 50.0, thermo_every: 10000}
run: {engine: lammps, ranks: 64}
