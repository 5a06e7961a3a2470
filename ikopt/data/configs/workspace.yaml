# The thesis's fixed-base straight-path workspace study (§5.3-5.4, ERRATA.md chapter 5):
# 5 initial configurations x LSV, LMKE, LSE = 15 workspaces, each 512 constant-speed lines from
# x0 = (0.4678, 0) in directions pi/256 apart at 0.05 m/s, dt = 0.001 s, until a joint speed
# exceeds 2 rad/s or the end-effector error 0.03 m. `ikopt workspace configs/workspace.yaml`
# (add --lines 64 for a quick run).
description: "Thesis chapter 5 fixed-base workspace study (Tables 5-2 to 5-8, Figures 5-2 to 5-9)"
robot: planar3r                  # Table 3-1 arm, horizontal plane
start: [0.4678, 0.0]             # [m] x0, the start of every line
configurations:                  # [rad] Table 5-1 = Table 6-1 with ERRATA.md's row 2; two joints
  # solved onto fk(q) = x0 to full precision (as problems/chapter6, scripts/generate/generate_problems.py)
  "1": [0.4021229176, -0.6236483796, 0]
  "2": [0.2004, -0.0352787253, -0.648975734]
  "3": [0, 0.3286279554, -0.7544979569]
  "4": [-0.2014, 0.6027588142, -0.6478515673]
  "5": [-0.4021229176, 0.6236483796, 0]
methods: [lsv, lmke, lse]        # fixed base: lsv (eq. 3-9), lmke (eq. 5-1), lse (eq. 5-4)
directions: 512                  # number of lines D, 2 pi / D = pi/256 apart, the first along +x
speed: 0.05                      # [m/s] constant end-effector speed (eq. 3-35)
dt: 0.001                        # [s] integration step
max_duration: 20.0               # [s] 1.0 m: longer than any line inside the 0.98 m-wide workspace
joint_speed_limit: 2.0           # [rad/s] stop rule
tracking_error_limit: 0.03       # [m] stop rule
log_every: 10                    # [steps] log every 10th node (every 10 ms)
lines_per_batch: 128             # lines per engine batch (0 = a whole workspace at once)
damping: 0.0                     # [m/rad] damped least squares (0 = the thesis's methods)
feedback_gain: 0.0               # [1/s] error feedback (0 = open loop, the thesis's)
ki_method: lmke                  # eq. 5-15 averages this method's canonical coefficients
save_points: false               # true: also write every logged node (points_<workspace>.npz)
processes: 0                     # batches in parallel processes (0 = all cores)
output:
  dir: results/workspace
  figures: true                  # contour maps of total energy, kinetic energy, manipulability
