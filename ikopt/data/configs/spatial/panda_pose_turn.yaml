# IBGKP on problems/spatial/panda_pose_turn.yaml (6-D pose task on the Panda, one degree of redundancy).
problem: ../../problems/spatial/panda_pose_turn.yaml
planner:
  kind: ibgkp
  first_dt: 0.08                 # [s]
  final_dt: 0.01                 # [s]
  initial_configurations: 66
  n_runs: 48
output:
  dir: results/spatial/panda_pose_turn
seed: 0
