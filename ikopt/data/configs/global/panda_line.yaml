# IBGKP on the Panda: a 0.3 m straight line in 3-D (position task, 4 redundant joints) with the
# URDF's joint, velocity and torque limits, kinetic-energy cost.
problem: ../../problems/panda_line.yaml
planner:
  kind: ibgkp
  first_dt: 0.08                 # [s]
  final_dt: 0.01                 # [s]
  initial_configurations: 66
  n_runs: 48
output:
  dir: results/global/panda_line
seed: 0
