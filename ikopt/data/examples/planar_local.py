"""The local methods LSV, LMKE and LSE on the validation line, loaded from its YAML file.
Each minimises its own instantaneous quantity; on this line from the loader's start
configuration their kinetic-energy integrals are within 1.2 % of each other.

Run: python planar_local.py  (a copy: ikopt examples copy planar_local)
"""

import ikopt

PROBLEM = "validation_line"  # a shipped problem, by name (ikopt configs lists them)


def main() -> dict[str, float]:
    problem = ikopt.load_problem(PROBLEM)
    energies = {}
    for method in ("lsv", "lmke", "lse"):
        result = ikopt.plan(problem, "local", method=method, feedback_gain=50.0)
        energies[method] = result.evaluation.kinetic_energy_integral
        print(f"{method}: {result.status.value}, KE integral {energies[method]:.5f} J s, "
              f"max tracking error {result.evaluation.tracking_error.max():.2e} m")  # fmt: skip
    return energies


if __name__ == "__main__":
    main()
