# The Panda pose line with the illustrative actuators of problems/electrical/panda_pose_line.yaml
# (Franka publishes no motor data: every actuator number is ILLUSTRATIVE), from the FIXED start
# configuration q0 (the one whose hand pose starts the line), minimising the electrical energy
# [J]. Fixed rather than free: on a free start the plan may begin with the arm high
# on the self-motion manifold and let it sink, and with braking energy recovered the potential
# energy it sheds makes "energy drawn" small or negative (-1.55 J measured, REPRODUCTION.md).
# The thesis's chapter 6 compares fixed starts too. The end stays free: the reproduction reports the
# potential-energy change beside E.
name: panda_pose_line_fixed_electrical
description: "Panda pose line from a fixed start with illustrative actuators: electrical_energy"
robot:
  builtin: panda                  # example-robot-data Panda, fingers locked; ee = panda_hand_tcp
  actuators:
    - &big                        # joints 1-4
      gear_ratio: 100.0           # [-] illustrative (harmonic drive)
      torque_constant: 0.1        # [N m/A] illustrative
      resistance: 0.5             # [ohm] illustrative
      rotor_inertia: 1.0e-5       # [kg m^2] illustrative; reflected 0.1 kg m^2
      viscous_friction: 0.1       # [N m s/rad] illustrative, joint side
      coulomb_friction: 0.5       # [N m] illustrative, joint side
      efficiency: 0.8             # [-] illustrative
      regeneration: 0.0           # [-] braking energy not recovered
      max_current: 10.0           # [A] illustrative
      max_voltage: 48.0           # [V] illustrative supply
      source: "illustrative (chosen for the electrical-energy study), not a Franka datasheet"
    - *big
    - *big
    - *big
    - &small                      # joints 5-7
      gear_ratio: 100.0           # [-] illustrative
      torque_constant: 0.05       # [N m/A] illustrative
      resistance: 1.0             # [ohm] illustrative
      rotor_inertia: 2.0e-6       # [kg m^2] illustrative; reflected 0.02 kg m^2
      viscous_friction: 0.05      # [N m s/rad] illustrative
      coulomb_friction: 0.2       # [N m] illustrative
      efficiency: 0.8             # [-] illustrative
      regeneration: 0.0           # [-]
      max_current: 3.0            # [A] illustrative
      max_voltage: 48.0           # [V] illustrative
      source: "illustrative (chosen for the electrical-energy study), not a Franka datasheet"
    - *small
    - *small
task:
  kind: line
  space: pose                     # position [m] + orientation [rad]
  start_configuration: [-0.3, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785]   # [rad] start pose = fk(this)
  direction: [0.0, 1.0, 0.0]      # [-] unit vector in the world frame
  length: 0.3                     # [m]
  duration: 1.0                   # [s]
cost: electrical_energy
constraints:
  joint_position: true            # [rad] the URDF's limits
  joint_velocity: robot           # [rad/s]
  joint_torque: robot             # [N m]
initial:
  kind: fixed
  configuration: [-0.3, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785]   # [rad]
  zero_velocity: true
