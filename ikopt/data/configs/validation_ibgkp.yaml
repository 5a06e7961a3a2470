# IBGKP on the validation line for the comparison with the variational method (Table 4-4):
# the thesis's settings with one more level (final dt 0.005 s), because the backward-difference
# transcription (eq. 3-20) is first-order accurate: at dt = 0.01 s one optimum sits 0.016 rad
# (mean) from its continuous counterpart, at 0.005 s 0.008 rad (see REPRODUCTION.md).
problem: ../problems/validation_line.yaml
planner:
  kind: ibgkp
  first_dt: 0.08                 # [s]
  final_dt: 0.005                # [s] levels of 13, 25, 50, 100, 200 intervals
  initial_configurations: 66
  n_runs: 48
output:
  dir: results/validation_ibgkp
seed: 0
