# Quick start: evaluate (replay) a pseudoinverse trajectory on the validation line (case 1a).
# Writes results/quickstart/{result.json, trajectory.npz, trajectory.csv, energy.png, joints.png}.
problem: ../problems/validation_line.yaml   # relative to this file
planner:
  kind: replay
  trajectory: data/quickstart_lsv.csv       # t [s], q_joint1..3 [rad]; made by scripts/make_quickstart_trajectory.py
  tracking_tolerance: 0.001                 # [m]
output:
  dir: results/quickstart                   # relative to the working directory
  figures: true
seed: 0
