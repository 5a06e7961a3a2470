# Replay: evaluate a given joint trajectory (here a pseudoinverse one, made by
# scripts/generate/make_quickstart_trajectory.py) against the validation line.
problem: ../problems/validation_line.yaml   # relative to this file
planner:
  kind: replay
  trajectory: data/quickstart_lsv.csv       # t [s], q_joint1..3 [rad]
  tracking_tolerance: 0.001                 # [m]
output:
  dir: results/replay_lsv
