"""A reduced straight-path workspace study (thesis chapter 5): LSV and LMKE from one start
configuration along 8 directions, with the correlation of energy and kinematic indices.

Run: python planar_workspace.py  (a copy: ikopt examples copy planar_workspace)
"""

import dataclasses

import numpy as np

import ikopt
from ikopt.studies.correlation import workspace_statistics
from ikopt.studies.workspace import run_workspaces

CONFIG = "workspace"  # the shipped workspace config, by name (ikopt configs lists them)


def main(lines: int = 8):
    cfg = ikopt.load_workspace(CONFIG, lines=lines)
    first = next(iter(cfg.configurations))
    cfg = dataclasses.replace(
        cfg, configurations={first: cfg.configurations[first]}, methods=("lsv", "lmke")
    )
    result = run_workspaces(cfg, processes=1)
    for w in result.workspaces:
        stats = workspace_statistics(w)
        reach = np.mean([r.length for r in w.lines])
        best = max(stats.canonical.items(), key=lambda kv: kv[1].correlation)
        print(f"{w.label}: mean reach {reach:.3f} m over {len(w.lines)} lines; best canonical "
              f"correlation {best[1].correlation:.3f} ({best[0]})")  # fmt: skip
    return result


if __name__ == "__main__":
    main()
