# IBGKP on problems/spatial/ur5_torch.yaml (one degree of redundancy).
problem: ../../problems/spatial/ur5_torch.yaml
planner:
  kind: ibgkp
  first_dt: 0.08                 # [s]
  final_dt: 0.01                 # [s]
  initial_configurations: 66
  n_runs: 48
output:
  dir: results/spatial/ur5_torch
seed: 0
