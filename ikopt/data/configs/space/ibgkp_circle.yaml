# IBGKP's exact-tracking NLP on the spacecraft without wheels: the hand's 0.1 m circle in the
# inertial frame, momentum conserved at every node, the base pose integrated on SE(3) between
# nodes, the attitude free (its deviation is reported); whole-system kinetic energy.
problem: ../../problems/space/spacecraft_circle.yaml
planner:
  kind: ibgkp_floating
  intervals: 20                    # grid intervals N (dt = T / N)
output:
  dir: results/space_ibgkp_circle
