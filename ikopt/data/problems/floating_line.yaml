# The free-floating arm of Table 3-2 (planar base, reaction wheel), a 0.1 m line from the start
# point of configuration 4 (chapter 5's free-floating study), zero initial momentum (at rest).
name: floating_line
robot: planar3r_floating           # base x [m], y [m], yaw [rad]; joints 1-3 [rad]; wheel [rad]
task:
  kind: line
  start_configuration: [0.0, 0.0, 0.0, -0.2014, 0.6015, -0.6484, 0.0]   # [m, m, rad, rad...]
  direction: 3.14159265359         # [rad]
  length: 0.1                      # [m]
  duration: 1.0                    # [s]
cost: kinetic_energy
initial:
  kind: free
