# The thesis's free-floating straight-path workspace study (§5.5, ERRATA.md chapter 5):
# planar3r_floating (Table 3-2) with zero initial momentum, configuration 4 of Table 5-1 for the
# arm with the base at the origin, zero attitude and the reaction wheel at 0; 128 constant-speed
# lines from x0 = (0.4678, 0) in directions pi/64 apart at 0.025 m/s, dt = 0.001 s, until an arm
# joint speed exceeds 2 rad/s or the end-effector error 0.03 m. The base attitude is held:
# lsv_attitude and lse_attitude on the square attitude-constrained Jacobian (eq. 5-16, wheel
# locked), lmke_wheel on the reaction-wheel-augmented one (eq. 5-17). Figures 5-10 to 5-12.
# `ikopt workspace configs/workspace_floating.yaml` (add --lines 32 for a quick run).
description: "Thesis chapter 5 free-floating workspace study (Figures 5-10 to 5-12)"
robot: planar3r_floating         # Table 3-2 arm on a planar floating base with a reaction wheel
start: [0.4678, 0.0]             # [m] x0, the start of every line
configurations:                  # [m, m, rad, rad, rad, rad, rad] base x, y, yaw; joints 1-3; wheel
  # configuration 4 solved onto fk(q) = x0 to full precision (as configs/workspace.yaml)
  "4": [0.0, 0.0, 0.0, -0.2014, 0.6027588142, -0.6478515673, 0.0]
methods: [lsv_attitude, lse_attitude, lmke_wheel]  # eq. 5-16 with LSV and LSE; eq. 5-17 with LMKE
directions: 128                  # number of lines D, 2 pi / D = pi/64 apart, the first along +x
speed: 0.025                     # [m/s] constant end-effector speed (eq. 3-35)
dt: 0.001                        # [s] integration step
max_duration: 40.0               # [s] 1.0 m: longer than any line the stop rules let through
joint_speed_limit: 2.0           # [rad/s] stop rule (arm joints; the wheel's speed is not limited)
tracking_error_limit: 0.03       # [m] stop rule
log_every: 10                    # [steps] log every 10th node (every 10 ms)
lines_per_batch: 64              # lines per batch (two batches per method, spread over the cores)
damping: 0.0                     # [m/rad] unused by the floating methods
feedback_gain: 0.0               # [1/s] error feedback (0 = open loop, the thesis's)
ki_method: lmke_wheel            # eq. 5-15 fit of this method (the fixed-base study's is the one PMCI uses)
save_points: false               # true: also write every logged node (points_<workspace>.npz)
processes: 0                     # batches in parallel processes (0 = all cores)
output:
  dir: results/workspace_floating
  figures: true                  # contour maps of total energy, kinetic energy, manipulability
