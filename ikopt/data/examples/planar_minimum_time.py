"""Minimum time on the validation line: how fast can the arm follow the path under joint velocity
and torque limits? First along the kinetic-energy optimum's joint path as it is (frozen
redundancy: TOPP-RA's problem), then with the redundancy free as well.

Run: python planar_minimum_time.py  (a copy: ikopt examples copy planar_minimum_time)
"""

import dataclasses

import numpy as np

import ikopt

PROBLEM = "validation_line"  # a shipped problem, by its built-in name (ikopt configs lists them)


def main() -> dict:
    problem = ikopt.load_problem(PROBLEM)  # the kinetic-energy line over 1 s, no limits
    limits = (ikopt.JointVelocityLimit(np.full(3, 2.0)),  # [rad/s]
              ikopt.JointTorqueLimit(np.array([1.0, 0.5, 0.2])))  # [N m]
    limited = dataclasses.replace(problem, constraints=(*problem.constraints, *limits))
    plan = ikopt.plan(problem, "ibgkp", final_dt=0.025, n_runs=6)  # the joint path to time
    out = {}
    for redundancy in ("frozen", "free"):
        fastest = ikopt.minimum_time(limited, plan.trajectory, redundancy, intervals=60)
        worst = max(fastest.evaluation.violations.values())
        print(f"{redundancy} redundancy: T = {fastest.duration:.4f} s ({fastest.status}, "
              f"largest limit violation {worst:.1e})")
        out[redundancy] = fastest
    return out


if __name__ == "__main__":
    main()
