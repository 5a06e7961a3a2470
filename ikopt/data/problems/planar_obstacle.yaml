# The validation line (problems/validation_line.yaml) with a circular obstacle (a vertical post
# seen from above) across the elbow region of its obstacle-free optimum: kinetic-energy integral
# [J s], every link a capsule that keeps 0.01 m from the post.
name: planar_obstacle
description: "validation line, kinetic_energy, a post across the elbow's path"
robot: planar3r                  # Table 3-1 arm, horizontal plane
task:
  kind: line
  start: [0.4678, 0]             # [m]
  end: [0.0983, 0.1526]          # [m] 0.40 m, direction about 7/8 pi
  duration: 1.0                  # [s]
cost: kinetic_energy
initial:
  kind: free                     # any q0 on the start point (eq. 4-8)
  zero_velocity: true            # qd(0) = 0 [rad/s] (eq. 4-7)
scene:
  margin: 0.01                   # [m] clearance every link keeps
  tolerance: 0.005               # [m] ball-chain bound (unused: a sphere is exact)
  obstacles:
    - kind: sphere
      name: post
      centre: [0.135, -0.105, 0.0]   # [m]
      radius: 0.035                  # [m]
  robot:                         # one capsule per link, axis along the link [m], radius [m]
    - {frame: link1, a: [0.0, 0.0, 0.0], b: [0.176, 0.0, 0.0], radius: 0.015}
    - {frame: link2, a: [0.0, 0.0, 0.0], b: [0.176, 0.0, 0.0], radius: 0.015}
    - {frame: link3, a: [0.0, 0.0, 0.0], b: [0.1375, 0.0, 0.0], radius: 0.015}
