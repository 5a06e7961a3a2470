# The Panda pose line of panda_pose_line.yaml without inequality constraints (joint, velocity
# and torque limits off): the kinetic-energy problem the variational method solves (it takes no
# inequality constraints), for the comparison with IBGKP on the same problem.
name: panda_pose_line_free
robot: panda                       # example-robot-data Panda, fingers locked; ee = panda_hand_tcp
task:
  kind: line
  space: pose                      # position [m] + orientation [rad]
  start_configuration: [-0.3, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785]   # [rad] start pose = fk(this)
  direction: [0.0, 1.0, 0.0]       # [-] unit vector in the world frame
  length: 0.3                      # [m]
  duration: 1.0                    # [s]
cost: kinetic_energy
initial:
  kind: free
  zero_velocity: true
