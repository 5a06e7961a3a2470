# Nedungadi's variational method on the validation line (thesis §4.4.2, Table 4-4): every
# solution of the two-point boundary value problem, each classified as minimum or not.
problem: ../problems/validation_line.yaml
planner:
  kind: variational
  dt: 0.001                      # [s] output grid
  scan_points: 240               # samples of the start position along the self-motion manifold
  manifold_step: 0.005           # [rad] continuation step tracing the manifold
  stabilisation: 20.0            # [1/s] Baumgarte rate keeping the ODE on the path
  check_intervals: 100           # grid of the NLP that classifies each solution
output:
  dir: results/variational_validation
