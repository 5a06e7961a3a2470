# The 3-D straight-path workspace study of a spacecraft with an arm (beyond the thesis, whose
# free-floating study is planar): the Panda on panda_spacecraft_wheels (200 kg free-floating base,
# three reaction wheels), zero momentum, from one start configuration; constant-speed lines of
# the hand in directions spread evenly over the sphere (Fibonacci lattice), the base attitude
# held: lsv_attitude on the attitude-constrained generalised Jacobian over the arm (eq. 5-16,
# wheels locked), lmke_wheel on the wheel-augmented one (eq. 5-17); until an arm joint speed
# exceeds 2 rad/s or the error 0.03 m. `ikopt workspace space/workspace_spacecraft` (add
# --lines 20 for a quick run).
description: "Spacecraft with an arm: 3-D floating workspace, attitude held"
robot: panda_spacecraft_wheels
configurations:                  # [m, -, rad, rad]: base position, quaternion (x, y, z, w), Panda joints, wheels
  "1": [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785, 0.0, 0.0, 0.0]
methods: [lsv_attitude, lmke_wheel]  # eq. 5-16 (wheels locked) and eq. 5-17 (with the wheels)
directions: 200                  # Fibonacci lattice over the sphere
speed: 0.1                       # [m/s] constant end-effector speed
dt: 0.001                        # [s] integration step
max_duration: 10.0               # [s] 1.0 m
joint_speed_limit: 2.0           # [rad/s] stop rule (arm joints; the wheels' speed is not limited)
tracking_error_limit: 0.03       # [m] stop rule
log_every: 50                    # [steps] log every 50th node
lines_per_batch: 25              # lines per task
ki_method: lmke_wheel
processes: 0                     # local processes (0 = all cores)
output:
  dir: results/workspace_spacecraft
  figures: true                  # reach over the direction sphere
