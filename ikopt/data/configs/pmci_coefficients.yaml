# PMCI (thesis §6.2, eq. 5-15 as the prediction cost) at Table 6-2's parameters on the chapter-6
# set with two KI coefficient sets: the thesis's (KI = 31.0116 w_d + 0.1234 k) and the ones
# ikopt's workspace study derives from LMKE's canonical coefficients (REPRODUCTION.md, "Eq. 5-15";
# `python -m scripts.reproduce.reproduce_workspace` writes them to ki.yaml). LSV is the baseline; IBGKP
# from the same fixed start gives the gap to the global optimum on the lines.
# Run by scripts/reproduce/reproduce_pmke_singular.py.
problems: [../problems/chapter6]
baseline: lsv
methods:
  lsv: {method: lsv}
  pmci_thesis: {method: pmci, horizon: 1, prediction_step: 0.1, update_interval: 0.05,
                ki_coefficients: [31.0116, 0.1234]}
  pmci_ikopt: {method: pmci, horizon: 1, prediction_step: 0.1, update_interval: 0.05,
               ki_coefficients: [105.1, 0.04797]}
global_optimum:                  # IBGKP settings of the global comparison (as configs/chapter6.yaml)
  first_dt: 0.08                 # [s]
  final_dt: 0.01                 # [s]
processes: 0                     # global solves in parallel (0 = all cores)
output:
  dir: results/pmci_coefficients
