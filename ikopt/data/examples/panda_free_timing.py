"""Free timing on the Panda pose line at a chosen cycle time: the 0.3 m line (the hand's
orientation held, joint velocity and torque limits) done in 0.6 s instead of its 1 s, IBGKP
optimising where the hand is on the line at every node as well as the redundancy, and the
kinetic energy against the smooth profile's at the same cycle time. The energy against cycle
time over a whole range of T is `ikopt front configs/timing_front_panda.yaml`.

Run: python panda_free_timing.py [OUT_DIR]  (a copy: ikopt examples copy panda_free_timing)
"""

import dataclasses
import sys

import ikopt
from ikopt.studies.timing_front import with_duration

PROBLEM = "spatial/panda_pose_line"  # a shipped problem, by its built-in name
CYCLE_TIME = 0.6  # [s]


def main(out_dir: str | None = None) -> ikopt.Result:
    problem = with_duration(ikopt.load_problem(PROBLEM), CYCLE_TIME)  # the same line in 0.6 s
    # at rest at both ends; the path acceleration bounded [m/s^2] so that the motion starts and
    # stops gradually (kinetic energy alone does not price how it starts and stops)
    free = dataclasses.replace(problem, timing=ikopt.FreeTiming(max_acceleration=5.0))
    result = ikopt.plan(free, "ibgkp", levels=(10, 30), initial_configurations=4, n_runs=2,
                         candidates=20)
    timing = result.evaluation.summary()["timing"]  # T, s at the nodes, ds/dt, their units
    print(
        f"{result.status.value}: kinetic-energy integral {result.evaluation.objective:.5f} J s "
        f"with free timing, {result.details['timing']['fixed_law_objective']:.5f} J s on the "
        f"smooth profile, T = {timing['duration_s']:g} s"
    )
    print(f"peak path speed {timing['peak_rate']:.3f} {timing['units']['rate']}, worst limit "
          f"excess {result.evaluation.summary()['max_limit_violation']:.1e}")  # fmt: skip
    if out_dir:
        result.save(out_dir)  # result.json (metrics.timing), trajectory.npz with s
    return result


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else None)
