# A local method on the spacecraft with three reaction wheels: the hand's 0.2 m circle in the
# inertial frame, the base attitude held by the wheel-augmented generalised Jacobian (eq. 5-17,
# 3 attitude rows over 7 joints and 3 wheels), dt = 0.001 s.
problem: ../../problems/space/spacecraft_circle_wheels.yaml
planner:
  kind: local
  method: lmke                    # lsv | lmke | lse (on the generalised Jacobian)
  hold_attitude: true             # false: J* alone, the base attitude free (wheels locked)
  dt: 0.001                       # [s]
  feedback_gain: 0.0              # [1/s] 0 = open loop
output:
  dir: results/space_local_circle_wheels
