"""PMKE, predictive minimisation of kinetic energy (thesis chapter 6), against LSV.

Run: python planar_pmke.py  (a copy: ikopt examples copy planar_pmke)
"""

import ikopt

PROBLEM = "validation_line"  # a shipped problem, by name (ikopt configs lists them)


def main() -> dict[str, float]:
    problem = ikopt.load_problem(PROBLEM)
    out = {}
    for method in ("lsv", "pmke"):
        result = ikopt.plan(problem, "local", method=method, feedback_gain=50.0)
        out[method] = result.evaluation.kinetic_energy_integral
        print(f"{method}: {result.status.value}, KE integral {out[method]:.5f} J s")
    return out


if __name__ == "__main__":
    main()
