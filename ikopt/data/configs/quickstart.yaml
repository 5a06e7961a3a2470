# Quick start: IBGKP on the validation line (thesis §4.4.2, case 1a): kinetic-energy-optimal
# joint motion tracking a 0.40 m line with the planar 3R arm, every distinct optimum reported.
# Writes results/quickstart/{result.json, trajectory.npz, trajectory.csv, energy.png, joints.png}.
problem: ../problems/validation_line.yaml   # relative to this file
planner:
  kind: ibgkp
  first_dt: 0.08                 # [s] first level (13 intervals, 42 variables)
  final_dt: 0.01                 # [s] final level (100 intervals, 303 variables)
  initial_configurations: 66     # start configurations over the whole self-motion manifold
  n_runs: 48                     # multi-start size
output:
  dir: results/quickstart        # relative to the working directory
  figures: true
seed: 0
