# Thesis §4.4.4, Figure 4-31: kinetic-energy integral [J s] against squared-torque-norm integral
# (no friction) [N^2 m^2 s] on the validation line with Table 4-2's joint and velocity limits,
# by the epsilon-constraint method, with the weighted-sum sweep beside it.
problem: ../problems/global/case_1b.yaml    # validation line, joints +-90/120 deg, 3.8 rad/s
objectives: [kinetic_energy, torque]        # f1, f2
points: 10                                  # epsilon levels per direction, and weights
method: both                                # epsilon | weighted | both
planner:                                    # IBGKP settings of every solve
  first_dt: 0.08                            # [s]
  final_dt: 0.01                            # [s]
  initial_configurations: 66
  n_runs: 48
processes: 0                                # sweeps in parallel (0 = all cores)
output:
  dir: results/pareto_ke_torque
seed: 0
