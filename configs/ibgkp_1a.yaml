problem: ../problems/global/case_1a.yaml
planner:
  kind: ibgkp
output:
  dir: results/ibgkp_1a
