"""IBGKP per level on the Panda, merged chains stopped or followed, and the grid's growth.

1. ``--levels``: the Panda pose line planned in this process (one multi-start process, so that
   every solve is counted here), per level: solves, Ipopt iterations, the solves' wall time,
   Ipopt's own wall time per callback (function, constraints, gradient, Jacobian, Hessian of
   the Lagrangian), Ipopt itself (the solves' time less the callbacks: the KKT factorisations
   and Ipopt's bookkeeping), and the level's time outside the solves (interpolation,
   clustering: Python); plus the level builds (cache filled) and the candidates.
2. ``--merged``: each problem planned twice in this process, A (``stop_repeated``: a chain at
   a better optimum's very point is stopped) and B (the default: it is solved on every level),
   interleaved; the best objective, the optima count, the solves and time of the final level.
   The Panda, UR5 torch and xArm7 problems and the fifteen planar cases.
3. ``--ipopt``: one Panda pose line solve from a GKP start on the first (13) and the final
   (100 intervals) grid, Ipopt's own timing statistics (``print_timing_statistics``, a fresh
   process; its CPU seconds, which the machine's load does not inflate): the whole algorithm,
   the function evaluations, the linear systems (MUMPS), and of these the symbolic analysis.
4. ``--sqp``: the same first-level NLP (13 intervals, CasADi's derivatives of the expanded
   graph, which every nlpsol plugin accepts) from one GKP start solved by Ipopt and by CasADi's
   sqpmethod on its QP solvers qrqp and HPIPM (CPU seconds, iterations, objective, status).
5. ``--grid``: the Panda pose line with a final level of 100, 400, 1,000 and 4,000 intervals
   (levels halved from the final count down to 25 or fewer, then 13), each a fresh process
   under ``/usr/bin/time -v`` (peak memory), the planner's per-level timings from its result.

Absolute times depend on the machine's load (a shared 2-core VM here); A and B in part 2 run in
the same process in turn, so their ratio holds when the load drifts.

    python -m scripts.bench.bench_ibgkp_levels --levels --merged --grid --write
"""

from __future__ import annotations

import argparse
import collections
import dataclasses
import json
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from ikopt.config import load_run
from ikopt.planners.ibgkp import IbgkpPlanner
from ikopt.transcription import nlp
from scripts.report import ROOT, commit, machine, write_section

PANDA = "configs/spatial/panda_pose_line.yaml"
MERGED = {
    "Panda pose line": PANDA,
    "Panda position line": "configs/global/panda_line.yaml",
    "UR5 torch": "configs/spatial/ur5_torch.yaml",
    "xArm7 waypoints": "configs/spatial/xarm7_waypoints.yaml",
    **{f"case {c}": f"configs/global/case_{c}.yaml"
       for c in ("1a", "2a", "3a", "1b", "2b", "3b", "1c", "2c", "3c",
                 "1d", "2d", "3d", "1e", "2e", "3e")},
}  # fmt: skip
CALLBACKS = ("nlp_f", "nlp_g", "nlp_grad_f", "nlp_jac_g", "nlp_hess_l")
GRID = (100, 400, 1000, 4000)


class Counter:
    """Every Transcription.solve in this process counted per level (its interval count)."""

    def __init__(self) -> None:
        self.per_level = collections.defaultdict(collections.Counter)
        self.original = nlp.Transcription.solve
        counter = self

        def solve(trans, *args, **kwargs):
            out = counter.original(trans, *args, **kwargs)
            c = counter.per_level[trans.intervals]
            c["solves"] += 1
            c["iterations"] += out.iterations
            c["wall"] += out.time
            for key, value in trans.last_stats.items():
                if key.startswith("t_wall_"):
                    c[key[7:]] += value
            return out

        nlp.Transcription.solve = solve

    def reset(self) -> None:
        self.per_level.clear()


def plan(path: str, counter: Counter, **changes):
    run = load_run(ROOT / path)
    settings = dataclasses.replace(run.settings, processes=1, **changes)
    counter.reset()
    t0 = time.perf_counter()
    result = IbgkpPlanner(settings, run.seed).plan(run.problem)
    wall = time.perf_counter() - t0
    return result, wall, {n: dict(c) for n, c in counter.per_level.items()}


def levels_table(counter: Counter) -> str:
    plan(PANDA, counter)  # warm: the cache filled, the process's imports done
    result, wall, per = plan(PANDA, counter)
    levels = result.details["levels_intervals"]
    lines = [
        f"Panda pose line (levels {', '.join(map(str, levels))} intervals), one process, cache "
        f"filled, planner {wall:.2f} s ({result.message}); candidates "
        f"{result.timings['candidates']:.2f} s, level builds "
        f"{sum(v for k, v in result.timings.items() if k.startswith('build')):.2f} s.",
        "",
        "| level | intervals | solves | iterations | level [s] | solves [s] | per iteration [ms] "
        "| f + g [s] | grad_f [s] | jac_g [s] | hess_l [s] | Ipopt itself [s] | outside solves [s] |",
        "| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for li, n in enumerate(levels):
        c = per[n]
        callbacks = sum(c.get(k, 0.0) for k in CALLBACKS)
        level = result.timings[f"level_{li}"]
        lines.append(
            f"| {li} | {n} | {c['solves']} | {c['iterations']} | {level:.3f} | {c['wall']:.3f} "
            f"| {1e3 * c['wall'] / max(c['iterations'], 1):.2f} "
            f"| {c.get('nlp_f', 0) + c.get('nlp_g', 0):.3f} | {c.get('nlp_grad_f', 0):.3f} "
            f"| {c.get('nlp_jac_g', 0):.3f} | {c.get('nlp_hess_l', 0):.3f} "
            f"| {c['wall'] - callbacks:.3f} | {level - c['wall']:.3f} |"
        )
    return "\n".join(lines)


def summary(result) -> tuple[float, int]:
    return float(result.details["optima"][0]["objective"]), len(result.details["optima"])


def merged_table(counter: Counter, names: list[str]) -> str:
    lines = [
        "| problem | best objective, stopped | best, followed | largest relative difference "
        "| optima stopped / followed | final-level solves stopped / followed "
        "| their Ipopt iterations stopped / followed "
        "| final level stopped [s] | followed [s] | followed / stopped | planner followed / stopped |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for name in names:
        path = MERGED[name]
        runs = {}
        for follow in (False, True):  # A then B, one after the other in this process
            result, wall, per = plan(path, counter, stop_repeated=not follow)
            levels = result.details["levels_intervals"]
            final = f"level_{len(levels) - 1}"
            c = per[levels[-1]]
            runs[follow] = (result, wall, result.timings[final], c["solves"], c["iterations"])
        (ra, wa, fa, sa, ia), (rb, wb, fb, sb, ib) = runs[False], runs[True]
        (ba, na), (bb, nb) = summary(ra), summary(rb)
        oa = sorted(o["objective"] for o in ra.details["optima"])
        ob = sorted(o["objective"] for o in rb.details["optima"])
        rel = max(abs(a - b) / max(abs(b), 1e-300) for a, b in zip(oa, ob, strict=False))
        lines.append(
            f"| {name} | {ba:.10g} | {bb:.10g} | {rel:.1e} | {na} / {nb} | {sa} / {sb} | {ia} / {ib} "
            f"| {fa:.3f} | {fb:.3f} | {fb / fa:.2f}x | {wb / wa:.2f}x |"
        )
        print(lines[-1], flush=True)
    return "\n".join(lines)


IPOPT_CODE = """
import casadi as ca
orig = ca.nlpsol
def nlpsol(name, plugin, nlp, opts):
    ipopt = {**opts["ipopt"], "print_timing_statistics": "yes", "print_level": 3}
    return orig(name, plugin, nlp, {**opts, "ipopt": ipopt})
ca.nlpsol = nlpsol
from ikopt.config import load_run
from ikopt.transcription.nlp import Transcription
from scripts.bench.bench_ibgkp_profile import gkp_start
run = load_run(%r)
trans = Transcription(run.problem, %d)
Q0 = gkp_start(run.problem, %d)
trans.solve(Q0)
print("SECOND SOLVE", flush=True)
print("ITERATIONS", trans.solve(Q0).iterations, flush=True)
"""
IPOPT_ROWS = {
    "OverallAlgorithm": "whole algorithm",
    "Function Evaluations": "function evaluations",
    "PDSystemSolverTotal": "linear systems (MUMPS)",
    "LinearSystemSymbolicFactorization": "symbolic analysis",
    "LinearSystemBackSolve": "back solves",
}


def ipopt_table() -> str:
    cols = {}
    for n in (13, 100):
        proc = subprocess.run([sys.executable, "-c", IPOPT_CODE % (str(ROOT / PANDA), n, n)],
                              cwd=ROOT, capture_output=True, text=True)  # fmt: skip
        text = proc.stdout.split("SECOND SOLVE", 1)[1]  # the second solve (warm process)
        iterations = int(re.search(r"ITERATIONS (\d+)", text)[1])
        cpu = {}
        for key in IPOPT_ROWS:
            cpu[key] = float(re.search(re.escape(key) + r"\.*:\s+([0-9.]+)", text)[1])
        cols[n] = (iterations, cpu)
    lines = [
        "| Ipopt's statistic (CPU) | 13 intervals [ms] | share | 100 intervals [ms] | share |",
        "| --- | ---: | ---: | ---: | ---: |",
    ]
    for key, label in IPOPT_ROWS.items():
        row = [label]
        for n in (13, 100):
            cpu = cols[n][1]
            row += [f"{1e3 * cpu[key]:.1f}", f"{100 * cpu[key] / cpu['OverallAlgorithm']:.0f} %"]
        lines.append("| " + " | ".join(row) + " |")
    lines.append(f"| iterations | {cols[13][0]} | | {cols[100][0]} | |")
    return "\n".join(lines)


def first_level_nlp():
    """(transcription, its NLP dict, a GKP start) of the Panda pose line's 13-interval level,
    CasADi's derivatives of the expanded graph."""
    import casadi as ca

    from ikopt.transcription.nlp import IpoptOptions, Transcription
    from scripts.bench.bench_ibgkp_profile import gkp_start

    run = load_run(ROOT / PANDA)
    built, nlpsol = {}, ca.nlpsol

    def capture(name, plugin, problem, opts):
        built.update(nlp=problem)
        return nlpsol(name, plugin, problem, opts)

    ca.nlpsol = capture
    try:
        trans = Transcription(run.problem, 13, options=IpoptOptions(derivatives="casadi",
                                                                     expand=True))  # fmt: skip
    finally:
        ca.nlpsol = nlpsol
    return trans, built["nlp"], gkp_start(run.problem, 13)


def sqp_table() -> str:
    import casadi as ca
    import numpy as np

    trans, nlp_dict, Q0 = first_level_nlp()
    trans.solve(Q0)  # warm
    t0 = time.process_time()
    out = trans.solve(Q0)
    rows = [("Ipopt", time.process_time() - t0, out.iterations, out.objective, out.status)]
    x0 = np.clip(trans.variables(Q0), trans.lbx, trans.ubx)
    args = dict(x0=x0, p=trans.x_ref.reshape(-1, order="F"), lbx=trans.lbx, ubx=trans.ubx,
                lbg=trans.lbg, ubg=trans.ubg)  # fmt: skip
    for qp in ("qrqp", "hpipm"):
        opts = {"expand": True, "qpsol": qp, "print_header": False, "print_iteration": False,
                "print_status": False, "tol_pr": 1e-10, "tol_du": 1e-10, "max_iter": 200,
                "convexify_strategy": "regularize",
                "qpsol_options": {"error_on_fail": False, **({"print_iter": False,
                                  "print_header": False} if qp == "qrqp" else {})}}  # fmt: skip
        try:
            solver = ca.nlpsol("sqp", "sqpmethod", nlp_dict, opts)
            t0 = time.process_time()
            res = solver(**args)
            st = solver.stats()
            rows.append((f"sqpmethod, {qp}", time.process_time() - t0, st.get("iter_count"),
                         float(res["f"]), st.get("return_status")))  # fmt: skip
        except RuntimeError as err:
            rows.append((f"sqpmethod, {qp}", float("nan"), "-", float("nan"),
                         str(err).strip().splitlines()[-1][:120]))  # fmt: skip
    lines = ["| solver | CPU [s] | iterations | objective | status |",
             "| --- | ---: | ---: | ---: | --- |"]  # fmt: skip
    lines += [f"| {n} | {t:.3f} | {i} | {f:.10g} | {st} |" for n, t, i, f, st in rows]
    return "\n".join(lines)


def grid_levels(final: int) -> list[int]:
    levels = [final]
    while levels[-1] > 25:
        levels.append(-(-levels[-1] // 2))
    return [13, *reversed(levels)] if levels[-1] != 13 else list(reversed(levels))


def grid_table() -> str:
    lines = [
        "| final intervals | levels | variables | planner [s] | final level [s] "
        "| final level per interval [ms] | level before [s] | its per interval [ms] "
        "| peak memory [MB] | best objective | optima |",
        "| ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for final in GRID:
        levels = grid_levels(final)
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / "result.json"
            code = (
                "import dataclasses, json, sys\n"
                "from ikopt.config import load_run\n"
                "from ikopt.planners.ibgkp import IbgkpPlanner\n"
                f"run = load_run({str(ROOT / PANDA)!r})\n"
                f"s = dataclasses.replace(run.settings, levels={tuple(levels)!r})\n"
                "r = IbgkpPlanner(s, run.seed).plan(run.problem)\n"
                "json.dump({'timings': r.timings, 'optima': [o['objective'] for o in "
                f"r.details['optima']]}}, open({str(out)!r}, 'w'))\n"
            )
            proc = subprocess.run(
                ["/usr/bin/time", "-v", sys.executable, "-c", code],
                cwd=ROOT, capture_output=True, text=True,
            )  # fmt: skip
            if proc.returncode != 0:
                raise SystemExit(proc.stderr[-2000:])
            rss = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", proc.stderr)[1])
            data = json.loads(out.read_text())
        t, li = data["timings"], len(levels) - 1
        before = t[f"level_{li - 1}"]
        lines.append(
            f"| {final} | {', '.join(map(str, levels))} | {7 * (final + 1)} | {t['total']:.1f} "
            f"| {t[f'level_{li}']:.1f} | {1e3 * t[f'level_{li}'] / final:.2f} | {before:.1f} "
            f"| {1e3 * before / levels[-2]:.2f} | {rss / 1024:.0f} | {data['optima'][0]:.9g} "
            f"| {len(data['optima'])} |"
        )
        print(lines[-1], flush=True)
    return "\n".join(lines)


#: (flag, the table's introduction) in the section's order
PARTS = (
    ("levels", ""),
    ("ipopt", "One Panda pose line solve from a GKP start (the second in a fresh process), "
              "Ipopt's own timing statistics in CPU seconds:"),
    ("sqp", "The first-level NLP (13 intervals) from one GKP start, Ipopt against CasADi's "
            "sqpmethod (tol 1e-10, at most 200 iterations, the Hessian regularised):"),
    ("merged", "A chain at a better optimum's very point: stopped (`stop_repeated`) or followed "
               "to the final level (the default), each problem planned by both in turn (one "
               "process, cache filled); the relative difference is the largest over the "
               "optima, best to best, second to second, ...:"),
    ("grid", "The Panda pose line on longer grids (the same 1 s line; final step 10 ms to "
             "0.25 ms), each a fresh process, peak memory from `/usr/bin/time -v`:"),
)  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--levels", action="store_true", help="the per-level profile")
    ap.add_argument("--merged", action="store_true", help="merged chains stopped vs followed")
    ap.add_argument("--only", nargs="*", default=list(MERGED), help="problems of --merged")
    ap.add_argument("--ipopt", action="store_true", help="Ipopt's own timing statistics")
    ap.add_argument("--sqp", action="store_true", help="Ipopt against sqpmethod (qrqp, HPIPM)")
    ap.add_argument("--grid", action="store_true", help="the grid-growth table")
    ap.add_argument("--write", action="store_true", help="write BENCHMARKS.md's section")
    args = ap.parse_args()
    counter = Counter()
    tables = {
        "levels": lambda: levels_table(counter),
        "ipopt": ipopt_table,
        "sqp": sqp_table,
        "merged": lambda: merged_table(counter, args.only),
        "grid": grid_table,
    }
    parts = [
        "### IBGKP per level on the Panda, merged chains, and long paths",
        "",
        f"Command: `python -m scripts.bench.bench_ibgkp_levels {' '.join(sys.argv[1:])}` — "
        f"commit {commit()}, {machine()}. A shared 2-core VM: absolute times move with its "
        "load; A and B of the merged-chain table run in turn in one process.",
    ]
    for flag, intro in PARTS:
        if getattr(args, flag):
            parts += ["", intro, ""] if intro else [""]
            parts.append(tables[flag]())
            print(parts[-1], flush=True)
    body = "\n".join(parts)
    print(body)
    if args.write:
        write_section(ROOT / "BENCHMARKS.md", "bench_ibgkp_levels", body)


if __name__ == "__main__":
    main()
