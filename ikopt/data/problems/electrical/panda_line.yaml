# The Panda position line (problems/panda_line.yaml: 0.3 m straight line, URDF joint, velocity
# and torque limits, gravity on) with a motor and harmonic drive per joint, minimising the
# electrical energy [J]. Franka publishes no motor data: every actuator number is
# ILLUSTRATIVE, scaled so that each joint's URDF torque limit (87 N m on joints 1-4, 12 N m on
# 5-7) needs about 8.7 A and 2.4 A, and the URDF speed limits about 22 V and 13 V of back-EMF.
name: panda_line_electrical
description: "Panda position line with illustrative actuators: electrical_energy"
robot:
  builtin: panda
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
  start_configuration: [-0.3, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785]   # [rad] start point = fk(this)
  direction: [0.0, 1.0, 0.0]      # [-]
  length: 0.3                     # [m]
  duration: 1.0                   # [s]
cost: electrical_energy
constraints:
  joint_position: true            # [rad] the URDF's limits
  joint_velocity: robot           # [rad/s]
  joint_torque: robot             # [N m]
initial:
  kind: free
  zero_velocity: true
