# IBGKP on the validation line with a post across the elbow's path (problems/planar_obstacle.yaml):
# the validation settings (first dt 0.08 s, final 0.01 s).
problem: ../problems/planar_obstacle.yaml
planner:
  kind: ibgkp
  first_dt: 0.08                 # [s]
  final_dt: 0.01                 # [s]
  initial_configurations: 66
  n_runs: 48
output:
  dir: results/planar_obstacle_ibgkp
seed: 0
