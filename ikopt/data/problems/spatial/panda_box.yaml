# The Panda pose line (panda_pose_line.yaml) past a box above the forearm's path near the line's
# end: the obstacle-free optimum's forearm (link 5) runs into it. Every collision mesh of the
# URDF is bounded by a fitted capsule (scene.robot: fitted) that keeps 0.01 m from the box.
name: panda_box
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
  kind: free
  zero_velocity: true
scene:
  margin: 0.01                     # [m] clearance every fitted capsule keeps
  tolerance: 0.02                  # [m] ball-chain bound of the capsule-box rows (conservative)
  robot: fitted                    # a bounding capsule per URDF collision mesh
  obstacles:
    - kind: box
      name: box
      centre: [0.25, 0.2, 0.75]        # [m]
      half_extents: [0.06, 0.06, 0.04] # [m]
      smoothing: 0.001                 # [m] bound of the smoothed box distance
