# IBGKP's exact-tracking NLP on the spacecraft with reaction wheels: the hand's 0.2 m line in the
# inertial frame, momentum conserved at every node, the base pose integrated on SE(3) between
# nodes, the base attitude within 1e-3 rad of its start at every node and 1e-4 rad at the end;
# whole-system kinetic energy (the problem's cost), seeded by the local methods.
problem: ../../problems/space/spacecraft_line_wheels.yaml
planner:
  kind: ibgkp_floating
  intervals: 20                    # grid intervals N (dt = T / N)
  max_attitude_deviation: 0.001    # [rad] at every node
  final_attitude_deviation: 0.0001 # [rad] at the end
  seeds: [lmke, lsv]               # local methods whose plans seed the NLP
output:
  dir: results/space_ibgkp_line_wheels
