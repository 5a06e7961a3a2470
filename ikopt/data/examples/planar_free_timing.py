"""Free timing on the validation line: IBGKP optimises where the arm is on the path at every node
as well as the redundancy, with the duration fixed (1 s), and reports how much lower the kinetic
energy goes than on the smooth profile.

Run: python planar_free_timing.py [OUT_DIR]  (a copy: ikopt examples copy planar_free_timing)
"""

import dataclasses
import sys

import ikopt

PROBLEM = "validation_line"  # a shipped problem, by its built-in name (ikopt configs lists them)


def main(out_dir: str | None = None) -> ikopt.Result:
    fixed = ikopt.load_problem(PROBLEM)  # the smooth rest-to-rest profile over 1 s
    # at rest at both ends; the path acceleration bounded for gradual ends [m/s^2]
    free = dataclasses.replace(fixed, timing=ikopt.FreeTiming(max_acceleration=5.0))
    result = ikopt.plan(free, "ibgkp", final_dt=0.02, n_runs=16)
    timing = result.details["timing"]
    print(
        f"kinetic-energy integral: {result.evaluation.objective:.6f} J s with free timing, "
        f"{timing['fixed_law_objective']:.6f} J s on the smooth profile"
    )
    print(f"peak path speed {max(timing['rate']):.3f} m/s over T = {timing['duration_s']} s")
    if out_dir:
        result.save(out_dir)
    return result


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else None)
