# The energy against cycle-time front on the Panda pose line (0.3 m in 3-D, the hand's
# orientation held, one degree of redundancy; URDF joint, velocity and torque limits) with the
# illustrative motors and harmonic drives of problems/electrical/panda_pose_line.yaml (Franka
# publishes no motor data: every actuator number is ILLUSTRATIVE). For each cost and each
# duration T from T_min to max_factor T_min: IBGKP on the task's own time law (redundancy only)
# and with free timing (redundancy and timing, T fixed). T_min: the smallest T of a bisection at
# which the free-timing plan converges within the limits.
problem: ../problems/electrical/panda_pose_line.yaml
costs: [kinetic_energy, electrical_energy]   # [J s], [J]
smoothing: {velocity: 0.01}                  # [rad/s] width of the Coulomb sign
durations:
  points: 10                                 # durations from T_min to max_factor T_min
  max_factor: 3.0                            # [-]
  search: [0.1, 0.4]                         # [s] T_min bisected in [low, high]
  bisections: 5
free_timing: {rest: true}                    # path speed zero at both ends
planner:                                     # IBGKP settings of every plan (a reduced effort)
  levels: [10, 40]                           # intervals per level, whatever T
  initial_configurations: 8
  n_runs: 6
processes: 2
output:
  dir: results/timing_front_panda
seed: 0
