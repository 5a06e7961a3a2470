# The thesis's chapter 6 campaign (§6.3, ERRATA.md): 5 initial configurations x (3 directions
# x 3 lengths + 3 circle diameters), T = 1 s, dt = 0.001 s, with LSV, LMKE, LSE, PMKE and PMCI
# at Table 6-2's parameters, a tuned PMKE (h = 4, hard tracking: see REPRODUCTION.md) and the
# near-global pmke_global; every
# task is also solved by IBGKP from the same fixed initial configuration (the gap to the global
# optimum), and once more with the singularity rule (100 W per joint) as a constraint: whether any
# trajectory from that start can stay under the rule.
problems: [../problems/chapter6]
baseline: lsv
methods:
  lsv:  {method: lsv}
  lse:  {method: lse}
  lmke: {method: lmke}
  pmke: {method: pmke, horizon: 2, prediction_step: 0.1, update_interval: 0.05}   # [s]
  pmci: {method: pmci, horizon: 1, prediction_step: 0.1, update_interval: 0.05}
  pmke_tuned: {method: pmke, horizon: 4, prediction_step: 0.1, update_interval: 0.05, hard_tracking: true}
  # PMKE with a multi-start first prediction over the whole path, then shrinking-window
  # updates (h = 20, dT = 0.05 s, soft tracking; the levers: configs/chapter6_ablation.yaml)
  pmke_global: {method: pmke_global}
global_optimum:                  # IBGKP settings of the global comparison
  first_dt: 0.08                 # [s]
  final_dt: 0.01                 # [s]
feasibility:                     # IBGKP (the settings above) with the singularity rule as a constraint
  power_limit: 100.0             # [W] per joint, |tau_i qd_i| (thesis §6.3.3)
processes: 0                     # global solves in parallel (0 = all cores)
output:
  dir: results/chapter6
