# Every local method on the Panda pose line and pose circle from fixed starts (dt =
# 0.001 s, feedback 50 1/s), each task also solved by IBGKP from the same fixed start for the gap
# to the global optimum, and once more with the singularity rule (100 W per joint) as a
# constraint: whether any trajectory from that start can keep it.
problems: [../../problems/spatial/panda_pose_line_fixed.yaml, ../../problems/spatial/panda_pose_circle_fixed.yaml]
baseline: lsv
methods:
  lsv:  {method: lsv, feedback_gain: 50.0}                 # [1/s]
  lmke: {method: lmke, feedback_gain: 50.0}
  lse:  {method: lse, feedback_gain: 50.0}
  pmke: {method: pmke, feedback_gain: 50.0}
  pmci: {method: pmci, feedback_gain: 50.0}
  pmke_global: {method: pmke_global, feedback_gain: 50.0}  # h = 20 over the whole path
  pmke_global_h10: {method: pmke_global, horizon: 10, feedback_gain: 50.0}   # the update's cost
  pmke_global_h5: {method: pmke_global, horizon: 5, feedback_gain: 50.0}     # on the Panda
global_optimum:                  # IBGKP settings of the global comparison
  levels: [7, 13, 25]            # intervals per level
  initial_configurations: 16
  n_runs: 12
feasibility:                     # IBGKP (the settings above) with the singularity rule as a constraint
  power_limit: 100.0             # [W] per joint, |tau_i qd_i| (thesis §6.3.3)
processes: 0                     # tasks in parallel (0 = all cores)
output:
  dir: results/spatial/campaign_spatial
seed: 0
