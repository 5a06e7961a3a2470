# The spacecraft of spacecraft_line.yaml with three orthogonal reaction wheels on its base
# (rotor inertia 0.1 kg m^2, 600 rad/s, 5 N m: wheels sized to hold the attitude against the
# arm's reaction in a 2-3 s motion, larger than a small satellite's; illustrative). The same 0.2 m line of the hand along the inertial y axis.
name: spacecraft_line_wheels
robot:
  builtin: panda
  floating_base:
    mass: 200.0                    # [kg]
    inertia: [40.667, 40.667, 33.333]  # [kg m^2] principal, about the centre of mass
    mount:
      translation: [0.0, 0.0, 0.6] # [m] the arm's root in the base frame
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
  kind: fixed                      # the spacecraft starts at rest in the task's start configuration
  configuration: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785, 0.0, 0.0, 0.0]
