"""The variational method (Nedungadi): every solution of the Euler-Lagrange boundary value
problem on the validation line, each classified minimum or not.

Run: python planar_variational.py  (a copy: ikopt examples copy planar_variational)
"""

import ikopt

PROBLEM = "validation_line"  # a shipped problem, by name (ikopt configs lists them)


def main() -> ikopt.Result:
    problem = ikopt.load_problem(PROBLEM)
    result = ikopt.plan(problem, "variational", dt=0.01, scan_points=60, seeds=16)
    for sol in result.details["optima"]:
        kind = "minimum" if sol["minimum"] else "not a minimum"
        print(f"{sol['objective']:.6f} J s, {kind}")
    return result


if __name__ == "__main__":
    main()
