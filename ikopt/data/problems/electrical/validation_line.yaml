# The validation line (case 1a) on planar3r with a motor and gearhead on every joint, minimising
# the electrical energy drawn from the supply [J]. Every actuator number is
# ILLUSTRATIVE (the thesis's Table 3-1 gives no motors): of the order of a 20 W brushed DC motor
# datasheet behind a 50:1 planetary gearhead, chosen so that the Table 4-2 torque limit
# (0.4 N m) is about 0.3 A and the 3.8 rad/s speed limit about 4.8 V of back-EMF.
name: validation_line_electrical
description: "case 1a with illustrative actuators: electrical_energy"
robot:
  builtin: planar3r              # Table 3-1 arm, horizontal plane
  actuators:                     # one mapping: the same actuator on all three joints
    gear_ratio: 50.0             # [-] illustrative (planetary gearhead)
    torque_constant: 0.025       # [N m/A] illustrative (20 W brushed DC motor)
    resistance: 1.5              # [ohm] illustrative (terminal resistance)
    rotor_inertia: 1.1e-6        # [kg m^2] illustrative; reflected 50^2 J_m = 2.75e-3 kg m^2
    viscous_friction: 0.001      # [N m s/rad] illustrative, joint side
    coulomb_friction: 0.005      # [N m] illustrative, joint side
    efficiency: 0.8              # [-] illustrative (gearhead and drive)
    regeneration: 0.0            # [-] braking energy not recovered (clipped at zero)
    max_current: 2.0             # [A] illustrative rated current
    max_voltage: 24.0            # [V] illustrative supply
    source: "illustrative (chosen for the electrical-energy study), not a datasheet"
task:
  kind: line
  start: [0.4678, 0]             # [m]
  end: [0.0983, 0.1526]          # [m]
  duration: 1.0                  # [s]
cost: electrical_energy
initial:
  kind: free
  zero_velocity: true
