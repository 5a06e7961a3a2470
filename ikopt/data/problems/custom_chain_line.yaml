# A user-defined planar 3R chain (Table 3-1 with a heavier last link) on the validation line:
# shows the chain form of `robot`. Every key carries its unit.
name: custom_chain_line
robot:
  chain:
    name: heavy_tip_3r
    task_space: xy                 # xy (planar position) | xyz
    gravity: [0.0, 0.0, 0.0]       # [m/s^2] horizontal plane
    links:
      - {joint: revolute_z, mass: 0.615, length: 0.176, inertia: 0.001811, com: 0.0950,
         lower: -1.5708, upper: 1.5708, velocity: 3.8, friction: 0.3}   # [kg], [m], [kg m^2], [m], [rad], [rad/s], [N m s/rad]
      - {joint: revolute_z, mass: 0.615, length: 0.176, inertia: 0.003173, com: 0.0717,
         lower: -2.0944, upper: 2.0944, velocity: 3.8, friction: 0.3}
      - {joint: revolute_z, mass: 0.500, length: 0.1375, inertia: 0.002500, com: 0.0700,
         lower: -2.0944, upper: 2.0944, velocity: 3.8, friction: 0.3}
task:
  kind: line
  start: [0.4678, 0.0]             # [m]
  end: [0.0983, 0.1526]            # [m]
  duration: 1.0                    # [s]
cost:
  - {kind: kinetic_energy, weight: 1.0}    # [J s] x [-]
  - {kind: torque_friction, weight: 0.1}   # [N^2 m^2 s] x [-]
constraints:
  joint_position: true             # [rad] the chain's limits
  joint_velocity: robot            # [rad/s] the chain's limits
initial:
  kind: free
