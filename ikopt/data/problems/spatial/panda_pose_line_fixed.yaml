# kinetic-energy cost.
name: panda_pose_line_fixed
robot: panda                       # example-robot-data Panda, fingers locked; ee = panda_hand_tcp
task:
  kind: line
  space: pose                      # position [m] + orientation [rad]
  start_configuration: [-0.3, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785]   # [rad] start pose = fk(this)
  direction: [0.0, 1.0, 0.0]       # [-] unit vector in the world frame
  length: 0.3                      # [m]
  duration: 1.0                    # [s]
cost: kinetic_energy
constraints:
  joint_position: true             # [rad] the URDF's limits
  joint_velocity: robot            # [rad/s] the URDF's limits
  joint_torque: robot              # [N m] the URDF's limits (gravity is on)
initial:
  kind: fixed                      # the campaign's fixed start: the task's start configuration
  configuration: [-0.3, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785]   # [rad]
  zero_velocity: true
