# Issue 16: electrical energy drawn by the motors [J] against the kinetic-energy integral [J s]
# on the validation line with the illustrative actuators of problems/electrical/, by the
# epsilon-constraint method (braking power not recovered: the file's regeneration 0).
problem: ../problems/electrical/validation_line.yaml
objectives: [kinetic_energy, electrical_energy]   # f1 [J s], f2 [J]
smoothing: {velocity: 0.01}                       # [rad/s] width of the Coulomb sign (clips are lifted)
points: 4                                         # epsilon levels per direction
method: epsilon
planner:                                          # IBGKP settings of every solve
  first_dt: 0.08                                  # [s]
  final_dt: 0.02                                  # [s]
  initial_configurations: 24
  n_runs: 16
processes: 1
output:
  dir: results/pareto_electrical_ke
seed: 0
