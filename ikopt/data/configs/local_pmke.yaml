# pmke (thesis §6.2, Table 6-2 parameters) on chapter 6's 0.40 m line from configuration 4.
problem: ../problems/chapter6/c4_line_7_8pi_040.yaml
planner:
  kind: local
  method: pmke                     # LSV plus the predictive null-space task
  dt: 0.001                      # [s]
  prediction_step: 0.1           # [s] dT
  update_interval: 0.05          # [s] I
  tracking_weight: 10000.0       # [J/m^2] Q of eq. 6-1
  hard_tracking: false
output:
  dir: results/local_pmke
