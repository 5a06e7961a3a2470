# Panda (example-robot-data), 0.3 m straight line in 3-D along which the hand turns 90 degrees
# about its own approach (z) axis, slerp on the line's smooth profile (6-D pose task: one degree
# of redundancy); URDF joint, velocity and torque limits, kinetic-energy cost. T = 1.5 s: the
# profile's peak turn rate, 2 x 90 deg / T = 2.09 rad/s, stays below the wrist's 2.61 rad/s.
name: panda_pose_turn
robot: panda                       # example-robot-data Panda, fingers locked; ee = panda_hand_tcp
task:
  kind: line
  space: pose                      # position [m] + orientation [rad]
  start_configuration: [-0.3, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785]   # [rad] start pose = fk(this)
  direction: [0.0, 1.0, 0.0]       # [-] unit vector in the world frame
  length: 0.3                      # [m]
  duration: 1.5                    # [s]
  end_orientation:                 # slerp from the start orientation to this one
    rpy: [0.0, 0.0, 90.0]          # [deg] about the hand's own z (approach) axis
    unit: deg
    relative: true                 # R_end = R_start Rz(90 deg)
cost: kinetic_energy
constraints:
  joint_position: true             # [rad] the URDF's limits
  joint_velocity: robot            # [rad/s] the URDF's limits
  joint_torque: robot              # [N m] the URDF's limits (gravity is on)
initial:
  kind: free
  zero_velocity: true
