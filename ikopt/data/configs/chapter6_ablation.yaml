# Issue 18's ablation of the near-global predictive method (pmke_global) on the 60 chapter 6
# problems: each lever on or off, everything else fixed. scripts/reproduce/reproduce_local.py runs it and
# takes each task's global reference and feasibility from configs/chapter6.yaml's campaign.
# pmke_global's defaults: horizon 20, prediction_step 0.05 s (the whole 1 s path, then a window
# shrinking to end at T), soft tracking (Q = 1e4 J/m^2), min_prediction_step 0.005 s,
# warm_start_projection 0, start_candidates 1024, start_solves 8, prediction_iterations 20.
problems: [../problems/chapter6]
baseline: lsv
methods:
  lsv: {method: lsv}
  # the window: PMKE without a multi-start, whole path (h dT = T)
  pmke_h10_hard: {method: pmke, horizon: 10, prediction_step: 0.1, hard_tracking: true}
  pmke_h20: {method: pmke, horizon: 20, prediction_step: 0.05, min_prediction_step: 0.005}
  # the multi-start first prediction, step by step to the default
  global_h4_hard: {method: pmke_global, horizon: 4, prediction_step: 0.1, hard_tracking: true,
                   min_prediction_step: 0.002, warm_start_projection: 3}
  global_h10_hard: {method: pmke_global, horizon: 10, prediction_step: 0.1, hard_tracking: true,
                    min_prediction_step: 0.002, warm_start_projection: 3}
  global_h10_hard_frozen: {method: pmke_global, horizon: 10, prediction_step: 0.1,
                           hard_tracking: true, min_prediction_step: 0.002,
                           warm_start_projection: 3, freeze: true}
  global_h20_hard: {method: pmke_global, hard_tracking: true, min_prediction_step: 0.002,
                    warm_start_projection: 3}
  global_h20_hard_min5: {method: pmke_global, hard_tracking: true, warm_start_projection: 3}
  global_h20_hard_min5_p0: {method: pmke_global, hard_tracking: true}
  pmke_global: {method: pmke_global}
  # one lever changed from the default
  global_h16: {method: pmke_global, horizon: 16}
  global_h10: {method: pmke_global, horizon: 10}
  global_h5: {method: pmke_global, horizon: 5}
  global_3_iterations: {method: pmke_global, prediction_iterations: 3}
  global_64_candidates: {method: pmke_global, start_candidates: 64}
  global_1_solve: {method: pmke_global, start_solves: 1}
processes: 0                     # methods in parallel (0 = all cores)
output:
  dir: results/chapter6_ablation
  figures: false
