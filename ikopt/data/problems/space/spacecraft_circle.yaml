# A spacecraft with an arm: the Panda (example-robot-data, fingers locked) on a 200 kg
# free-floating base, no reaction wheels, zero gravity and zero momentum. The base is a uniform
# 1.0 m x 1.0 m x 1.2 m box (a small servicing spacecraft's size class, illustrative, not a given
# mission's): I = m (b^2 + c^2) / 12 about each axis. The arm's root is at the centre of the +z
# face. The hand draws a closed horizontal circle of 0.1 m diameter in the inertial frame while
# the base floats: its attitude is disturbed unless a method holds it.
name: spacecraft_circle
robot:
  builtin: panda
  floating_base:
    mass: 200.0                    # [kg]
    inertia: [40.667, 40.667, 33.333]  # [kg m^2] principal, about the centre of mass
    com: [0.0, 0.0, 0.0]           # [m] in the base frame
    mount:
      translation: [0.0, 0.0, 0.6] # [m] the arm's root in the base frame
    linear_momentum: [0.0, 0.0, 0.0]   # [N s] conserved, inertial
    angular_momentum: [0.0, 0.0, 0.0]  # [N m s] conserved, about the inertial origin
task:
  kind: circle
  # [m, -, rad]: base position (3), base attitude quaternion (x, y, z, w), Panda joints (7)
  start_configuration: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785]
  diameter: 0.1                    # [m]
  centre_direction: [0.0, 1.0, 0.0]  # [-] from the start point towards the centre (inertial)
  normal: [0.0, 0.0, 1.0]          # [-] the circle's plane normal (horizontal circle)
  duration: 3.0                    # [s]
cost: kinetic_energy
constraints:
  joint_velocity: robot            # [rad/s] the URDF's limits (arm joints)
initial:
  kind: fixed                      # the spacecraft starts at rest in the task's start configuration
  configuration: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785]
