"""A small chapter 6 campaign: LSV and PMKE on three lines, with the IBGKP global optimum.

Run: python planar_campaign.py  (a copy: ikopt examples copy planar_campaign)
"""

import ikopt
from ikopt import shipped
from ikopt.studies.campaign import CampaignResult, run_method, solve_global


def main(count: int = 3) -> CampaignResult:
    # the shipped chapter 6 problems, by name (ikopt configs lists them)
    names = [n for n in shipped.names("problems") if n.startswith("chapter6/") and "line" in n]
    problems = [ikopt.load_problem(name) for name in names[:count]]
    records = []
    for label, method in (("lsv", "lsv"), ("pmke", "pmke")):
        records += run_method(problems, label, ikopt.LocalSettings(method=method))
    settings = ikopt.IbgkpSettings(final_dt=0.02, n_runs=8, processes=1)
    optima = {p.name: solve_global(p, settings, seed=0) for p in problems}
    for r in records:
        best = optima[r.problem]["objective"]
        print(f"{r.problem} {r.method}: {r.kinetic_energy_integral:.5f} J s "
              f"({r.kinetic_energy_integral / best - 1:+.1%} against IBGKP)")  # fmt: skip
    return CampaignResult(records=records, methods=["lsv", "pmke"], baseline="lsv")


if __name__ == "__main__":
    main()
