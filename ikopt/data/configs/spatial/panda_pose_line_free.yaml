# IBGKP on the Panda pose line without limits (problems/spatial/panda_pose_line_free.yaml), for
# the comparison with the variational method (scripts/reproduce/reproduce_validation.py --spatial).
problem: ../../problems/spatial/panda_pose_line_free.yaml
planner:
  kind: ibgkp
  first_dt: 0.08                 # [s]
  final_dt: 0.01                 # [s]
  initial_configurations: 66
  n_runs: 48
output:
  dir: results/spatial/panda_pose_line_free
seed: 0
