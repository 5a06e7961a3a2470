"""LSV and LMKE on the Panda's problem line (problems/panda_line.yaml), with error feedback.
LMKE minimises the instantaneous kinetic energy and knows no joint limits: a result that
leaves the Panda's joint range says so (status infeasible, the limit named in its message).

Run: python panda_local.py  (a copy: ikopt examples copy panda_local)
"""

import ikopt

PROBLEM = "panda_line"  # a shipped problem, by name (ikopt configs lists them)


def main() -> dict[str, ikopt.Result]:
    problem = ikopt.load_problem(PROBLEM)
    results = {}
    for method in ("lsv", "lmke"):
        result = ikopt.plan(problem, "local", method=method, feedback_gain=50.0)
        results[method] = result
        print(f"{method}: {result.status.value} ({result.message}), KE integral "
              f"{result.evaluation.kinetic_energy_integral:.5f} J s, "
              f"tracking {result.evaluation.tracking_error.max():.1e} m")  # fmt: skip
    return results


if __name__ == "__main__":
    main()
