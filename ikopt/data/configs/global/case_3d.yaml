# IBGKP on Table 4-1 case 3d with the thesis's settings (§4.4.1, ERRATA.md).
problem: ../../problems/global/case_3d.yaml
planner:
  kind: ibgkp
  first_dt: 0.08                 # [s] first level (13 intervals)
  final_dt: 0.01                 # [s] final level (100 intervals, 303 variables)
  initial_configurations: 66     # start configurations over the self-motion manifold
  n_runs: 48                     # multi-start size
  k_jl: 0.01                     # joint-limit ranking penalty (eq. 4-17)
output:
  dir: results/global/case_3d
seed: 0
