# UR5 (example-robot-data) with a welding torch declared as a tool frame: tilted 45 degrees about
# the flange's x axis, its tip 0.15 m out along the torch. The torch tip follows a 0.3 m line
# with the torch axis (the tool frame's z) held in its start direction; the spin about the
# torch axis is free (5-D position_axis task on 6 joints: one degree of redundancy). URDF joint,
# velocity and torque limits, kinetic-energy cost.
name: ur5_torch
robot:
  builtin: ur5                     # ee = tool0 (the flange)
  tools:
    - name: torch_tip
      parent: tool0
      translation: [0.0, -0.10606601717798213, 0.10606601717798213]   # [m] 0.15 m along the torch axis
      orientation: {rpy: [45.0, 0.0, 0.0], unit: deg}                 # torch axis = Rx(45 deg) z
task:
  kind: line
  space: position_axis             # tip position [m] + torch axis direction [rad]
  frame: torch_tip
  axis: [0.0, 0.0, 1.0]            # [-] the torch axis in the tool frame
  start_configuration: [0.0, -1.7, 1.9, -1.8, -1.5708, 0.3]   # [rad] start = fk(this)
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
