"""A Pareto front of kinetic energy against squared torque (epsilon-constraint over IBGKP).

Run: python planar_pareto.py  (a copy: ikopt examples copy planar_pareto)
"""

import ikopt
from ikopt.studies.pareto import IbgkpBiObjective, ParetoMethod, pareto_front

PROBLEM = "validation_line"  # a shipped problem, by name (ikopt configs lists them)


def main(points: int = 2):
    problem = ikopt.load_problem(PROBLEM)
    settings = ikopt.IbgkpSettings(final_dt=0.04, n_runs=8)
    study = IbgkpBiObjective(problem, (ikopt.KineticEnergy(), ikopt.SquaredTorque()), settings)
    front = pareto_front(study, points, ParetoMethod.EPSILON, processes=1)
    for p in front.front:
        print(f"KE {p.f[0]:.5f} J s, torque {p.f[1]:.5f} N^2 m^2 s")
    return front


if __name__ == "__main__":
    main()
