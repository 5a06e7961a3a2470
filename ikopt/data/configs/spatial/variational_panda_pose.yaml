# Nedungadi's variational method on the Panda's constant-orientation pose line (6-D task, one
# degree of redundancy; limits off, problems/spatial/panda_pose_line_free.yaml): every solution
# of the two-point boundary value problem found by a scan along the start pose's self-motion
# manifold, each classified as minimum or not.
problem: ../../problems/spatial/panda_pose_line_free.yaml
planner:
  kind: variational
  dt: 0.001                      # [s] output grid
  scan_points: 120               # samples of the start parameter along the self-motion manifold
  manifold_step: 0.01            # [rad] continuation step tracing the manifold
  stabilisation: 20.0            # [1/s] Baumgarte rate keeping the ODE on the path
  check_intervals: 100           # grid of the NLP that classifies each solution
  seeds: 40                      # seed configurations to find every manifold component
output:
  dir: results/spatial/variational_panda_pose
