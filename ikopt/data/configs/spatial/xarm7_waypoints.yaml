# IBGKP on problems/spatial/xarm7_waypoints.yaml (one degree of redundancy).
problem: ../../problems/spatial/xarm7_waypoints.yaml
planner:
  kind: ibgkp
  first_dt: 0.08                 # [s]
  final_dt: 0.01                 # [s]
  initial_configurations: 66
  n_runs: 48
output:
  dir: results/spatial/xarm7_waypoints
seed: 0
