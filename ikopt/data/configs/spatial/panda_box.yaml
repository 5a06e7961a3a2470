# IBGKP on the Panda pose line past a box (problems/spatial/panda_box.yaml).
problem: ../../problems/spatial/panda_box.yaml
planner:
  kind: ibgkp
  levels: [7, 13, 25, 50]        # [-] intervals per level (final dt 0.02 s)
  initial_configurations: 16
  n_runs: 8
output:
  dir: results/panda_box
seed: 0
