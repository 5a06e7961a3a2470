# Kinetic-energy integral [J s] against squared-torque-norm integral [N^2 m^2 s] on the Panda's
# constant-orientation pose line (6-D task, URDF limits), epsilon-constraint and weighted sums.
problem: ../../problems/spatial/panda_pose_line.yaml
objectives: [kinetic_energy, torque]        # f1, f2
points: 4                                   # epsilon levels per direction, and weights
method: both                                # epsilon | weighted | both
planner:                                    # IBGKP settings of every solve
  levels: [7, 13, 25]                       # intervals per level (dt 0.04 s at the end)
  initial_configurations: 16
  n_runs: 12
processes: 0                                # sweeps in parallel (0 = all cores)
output:
  dir: results/spatial/pareto_panda_pose
seed: 0
