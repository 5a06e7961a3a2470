# Panda (example-robot-data), a closed horizontal circle of 0.2 m diameter with the hand's
# orientation held constant (6-D pose task: one degree of redundancy), cyclic: q(T) = q(0).
# URDF joint, velocity and torque limits; kinetic-energy cost.
name: panda_pose_circle_fixed
robot: panda                       # example-robot-data Panda, fingers locked; ee = panda_hand_tcp
task:
  kind: circle
  space: pose                      # position [m] + orientation [rad]
  start_configuration: [-0.3, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785]   # [rad] start pose = fk(this)
  diameter: 0.2                    # [m]
  centre_direction: [0.0, 1.0, 0.0]  # [-] from the start point towards the centre
  normal: [0.0, 0.0, 1.0]          # [-] the circle's plane normal (horizontal circle)
  duration: 2.0                    # [s]
cost: kinetic_energy
constraints:
  joint_position: true             # [rad] the URDF's limits
  joint_velocity: robot            # [rad/s] the URDF's limits
  joint_torque: robot              # [N m] the URDF's limits (gravity is on)
initial:
  kind: fixed                      # the campaign's fixed start: the task's start configuration
  configuration: [-0.3, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785]   # [rad]
  zero_velocity: true
