# xArm7 (example-robot-data), a 6-D pose path through the 7 time-stamped waypoints of
# data/xarm7_waypoints.csv (2 s; positions on a clamped C2 cubic spline, orientations on the
# tangent-space C2 spline of ikopt.task.waypoints), one degree of redundancy; URDF joint,
# velocity and torque limits, kinetic-energy cost.
name: xarm7_waypoints
robot: xarm7                       # example-robot-data xArm7; ee = link_eef
task:
  kind: waypoints
  space: pose                      # position [m] + orientation [rad]
  waypoints: data/xarm7_waypoints.csv   # t, x, y, z, qx, qy, qz, qw [s, m, -]
cost: kinetic_energy
constraints:
  joint_position: true             # [rad] the URDF's limits
  joint_velocity: robot            # [rad/s] the URDF's limits
  joint_torque: robot              # [N m] the URDF's limits (gravity is on)
initial:
  kind: free
  zero_velocity: true
