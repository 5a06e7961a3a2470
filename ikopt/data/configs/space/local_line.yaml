# A local method on the spacecraft with an arm (no wheels): the hand's 0.2 m line in the
# inertial frame on the generalised Jacobian J* (eq. 3-26), the base attitude free (it turns in
# reaction; the result reports its deviation), dt = 0.001 s.
problem: ../../problems/space/spacecraft_line.yaml
planner:
  kind: local
  method: lmke                    # lsv | lmke | lse (on the generalised Jacobian)
  hold_attitude: false            # true: also hold the attitude (eq. 5-16, 3 rows over 7 joints;
                                  # on this line that runs into a singularity at 1.35 s)
  dt: 0.001                       # [s]
  feedback_gain: 0.0              # [1/s] 0 = open loop
output:
  dir: results/space_local_line
