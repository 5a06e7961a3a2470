# A drifting spacecraft: the spacecraft of spacecraft_line_wheels.yaml (three reaction wheels)
# and its 0.2 m line of the hand along the inertial y axis in 2 s, but the system carries a
# nonzero momentum when the arm starts to move. Illustrative values, not a given mission's:
# what is left when the attitude and orbit control hand the base over to free floating (the
# residual of a rendezvous or a capture): linear momentum (2.0, -1.0, 0.5) N s, a drift of
# 1.07 cm/s of the 217.5 kg system, and angular momentum (0.05, 0.08, -0.1) N m s about the
# inertial origin, a tumble of the base of 3.1 mrad/s while the arm and wheels are still.
# Momentum conservation (H_b v_b + H_bm qd_m = h_0) moves the base even when the arm does not;
# the task is in the inertial frame, so every method must follow the drift. Holding the
# attitude, the wheels take up the angular momentum.
name: spacecraft_line_wheels_drift
robot:
  builtin: panda
  floating_base:
    mass: 200.0                    # [kg]
    inertia: [40.667, 40.667, 33.333]  # [kg m^2] principal, about the centre of mass
    mount:
      translation: [0.0, 0.0, 0.6] # [m] the arm's root in the base frame
    linear_momentum: [2.0, -1.0, 0.5]      # [N s] conserved, inertial (the drift above)
    angular_momentum: [0.05, 0.08, -0.1]  # [N m s] conserved, about the inertial origin
  wheels:                          # spin axes in the base frame
    - {axis: [1.0, 0.0, 0.0], inertia: 0.1, speed: 600.0, torque: 5.0, name: wheel_x}  # [kg m^2, rad/s, N m]
    - {axis: [0.0, 1.0, 0.0], inertia: 0.1, speed: 600.0, torque: 5.0, name: wheel_y}
    - {axis: [0.0, 0.0, 1.0], inertia: 0.1, speed: 600.0, torque: 5.0, name: wheel_z}
task:
  kind: line
  # [m, -, rad, rad]: base position, base quaternion (x, y, z, w), Panda joints (7), wheels (3)
  start_configuration: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785, 0.0, 0.0, 0.0]
  direction: [0.0, 1.0, 0.0]       # [-] inertial frame
  length: 0.2                      # [m]
  duration: 2.0                    # [s]
cost: kinetic_energy
constraints:
  joint_velocity: robot            # [rad/s] the URDF's arm limits and the wheels' 600 rad/s
  joint_torque: robot              # [N m] the URDF's arm limits and the wheels' 5 N m
initial:
  kind: fixed                      # the task's start configuration; every velocity conserves h_0
  configuration: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785, 0.0, 0.0, 0.0]
