# The lmke local method on chapter 6's 0.40 m line from configuration 4 (Table 6-1), dt = 0.001 s.
problem: ../problems/chapter6/c4_line_7_8pi_040.yaml
planner:
  kind: local
  method: lmke                     # lsv | lmke | lse
  dt: 0.001                      # [s]
  feedback_gain: 0.0             # [1/s] 0 = open loop (the thesis)
  damping: 0.0                   # [m/rad] damped least squares, 0 = off
  power_limit: 100.0             # [W] singular above this (thesis §6.3.3)
output:
  dir: results/local_lmke
