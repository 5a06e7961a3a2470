# The 3-D straight-path workspace study of the Panda (beyond the thesis, whose study is planar):
# from each of 10 start configurations, 1,000 constant-speed lines of the end effector (position
# task on the 3 world axes), in directions spread evenly over the sphere (Fibonacci lattice),
# with LSV, LMKE and LSE until a joint speed exceeds 2 rad/s or the error 0.03 m (30,000 lines).
# Each line starts at its configuration's own end-effector point. The configurations are drawn by
# scripts/generate/generate_panda_workspace.py (seed 17, the middle 60 % of every joint range, end effector
# >= 0.2 m above the base). Joint position limits do not stop a line (as in the planar study).
# Indices from the 3 x 7 task Jacobian: manipulability is the translational one [m^3].
# About 5 CPU-hours: run it on a cluster (README, "Studies on a Dask cluster"):
#   ikopt workspace configs/workspace_panda.yaml --scheduler tcp://HOST:8786
# or reduced here: --lines 50.
description: "Panda 3-D workspace study: 10 start configurations x 1,000 directions on the sphere"
robot: panda
configurations:                  # [rad] start configurations (line start = their end-effector point)
  "1": [1.1997, -0.7172, 0.2008, -1.8084, -0.9911, 1.6092, -0.2498]
  "2": [0.3871, 0.5, -1.6852, -2.0138, 0.3621, 0.9259, 1.7306]
  "3": [1.1555, -0.9799, 0.2348, -1.3739, -1.7143, 1.1416, -1.165]
  "4": [-0.1323, 0.1417, -0.1672, -0.8147, 1.0949, 1.6439, -1.032]
  "5": [-0.4926, 0.7658, -0.5256, -0.6863, 0.2287, 1.2722, 0.5518]
  "6": [0.5571, 0.0309, -0.768, -1.3368, -0.0723, 2.2142, 0.1469]
  "7": [-1.317, 0.8646, -1.6785, -1.9117, -1.1426, 1.5125, 0.4086]
  "8": [0.1767, 0.4571, -0.0367, -0.9557, -0.5286, 1.9762, 0.0154]
  "9": [-1.6617, -0.5754, -1.4475, -2.0232, -1.7155, 1.3997, -0.4385]
  "10": [0.5105, 0.7271, -0.2938, -1.3336, 0.0687, 1.2584, -1.0468]
methods: [lsv, lmke, lse]
directions: 1000                 # Fibonacci lattice over the sphere (each 4 pi / 1000 sr)
speed: 0.1                       # [m/s] constant end-effector speed
dt: 0.001                        # [s] integration step
max_duration: 15.0               # [s] 1.5 m: longer than any line inside the Panda's reach
joint_speed_limit: 2.0           # [rad/s] stop rule (the Panda's limits are 2.175-2.61 rad/s)
tracking_error_limit: 0.03       # [m] stop rule
log_every: 50                    # [steps] log every 50th node (every 50 ms): ~5e6 logged nodes
lines_per_batch: 25              # lines per task (1,200 tasks)
ki_method: lmke
processes: 0                     # local processes when no scheduler is given (0 = all cores)
output:
  dir: results/workspace_panda
  figures: true                  # reach and total energy over the direction sphere
