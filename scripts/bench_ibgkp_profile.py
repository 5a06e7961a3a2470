"""Where IBGKP's time goes on the Panda, and each speed choice of issue 13 as a ratio measured in
one process (A and B interleaved):

1. the final-level NLP (100 intervals) built and solved from one GKP start by four derivative
   paths: CasADi's derivatives of the mapped MX graph (the previous default on the Panda), of the
   expanded SX graph, and the per-node structured derivatives interpreted and compiled; with
   Ipopt's wall time per callback;
2. the compiler flags of the compiled per-node functions (compile time and Hessian evaluation);
3. candidate rollouts and scoring, compiled against interpreted, and the weighted pseudoinverse
   with W inverted once against a solve per step;
4. the final level re-solving from the first level every optimum or only those whose chain
   drifted (full plans; same optima?).

    python scripts/bench_ibgkp_profile.py --write
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import casadi as ca
import numpy as np
from _report import ROOT, commit, machine, write_section

from ikopt.config import load_run
from ikopt.local import methods
from ikopt.local.methods import random_spd
from ikopt.model import cache
from ikopt.planners.candidates import start_configurations, weighted_trajectories
from ikopt.planners.ibgkp import IbgkpPlanner
from ikopt.transcription.nlp import IpoptOptions, Transcription

CONFIGS = {
    "Panda position line": ROOT / "configs/global/panda_line.yaml",
    "Panda pose line": ROOT / "configs/spatial/panda_pose_line.yaml",
}
VARIANTS = {
    "CasADi derivatives, MX graph": IpoptOptions(derivatives="casadi", expand=False),
    "CasADi derivatives, expanded SX": IpoptOptions(derivatives="casadi", expand=True),
    "structured, interpreted": IpoptOptions(compiled=False),
    "structured, compiled": IpoptOptions(compiled=None),
}


def gkp_start(problem, intervals: int) -> np.ndarray:
    rng = np.random.default_rng(0)
    S = start_configurations(problem, 1, rng)
    return weighted_trajectories(problem, S, random_spd(1, problem.robot.nv, rng), intervals, 4)[0]


def nlp_paths(problem, intervals: int, rounds: int):
    Q0 = gkp_start(problem, intervals)
    built = {}
    for name, opts in VARIANTS.items():
        t0 = time.perf_counter()
        built[name] = (Transcription(problem, intervals, options=opts), time.perf_counter() - t0)
    solves = {name: [] for name in VARIANTS}
    for _ in range(rounds):  # interleaved
        for name, (trans, _) in built.items():
            o = trans.solve(Q0)
            st = trans.last_stats
            cb = {k[7:]: v for k, v in st.items() if k.startswith("t_wall_") and v > 0}
            solves[name].append((o.time, o, cb))
    rows = []
    for name, (trans, build) in built.items():
        t, o, cb = min(solves[name], key=lambda s: s[0])
        rows.append((name, build, t, o, cb, trans.derivatives_source))
    return rows


def cflags(problem, intervals: int, flags=("-O0", "-O1")):
    trans = Transcription(problem, intervals, options=IpoptOptions(compiled=False))
    nd = trans.node_derivatives
    N = trans.nodes
    args = [np.random.default_rng(0).random((nd.hessian.size1_in(i), N)) for i in range(3)]
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        gen = ca.CodeGenerator("ikopt_bench.c", {"with_header": False})
        for f in (nd.value, nd.jacobian, nd.hessian, nd.objective_gradient):
            gen.add(f)
        src = gen.generate(tmp + os.sep)
        cc = shutil.which("gcc") or shutil.which("cc")
        interp = nd.hessian.map(N)
        libs = {}
        for fl in flags:
            so = str(Path(tmp) / f"b{fl}.so")
            t0 = time.perf_counter()
            subprocess.run([cc, fl, "-shared", "-fPIC", src, "-o", so], check=True)
            libs[fl] = (time.perf_counter() - t0, ca.external("node_hessian", so).map(N))
        evals = {k: [] for k in ["interpreted", *flags]}
        for _ in range(5):
            for k in evals:
                fn = interp if k == "interpreted" else libs[k][1]
                t0 = time.perf_counter()
                for _ in range(10):
                    fn(*args)
                evals[k].append((time.perf_counter() - t0) / 10)
        for k, v in evals.items():
            out.append((k, libs[k][0] if k in libs else 0.0, min(v)))
    return out, N


class _SolveEveryStep(methods.WeightedPseudoinverse):
    """The previous weighted pseudoinverse: a batched solve with W at every step."""

    def joint_velocity(self, terms, v, secondary=None):
        J = terms.J
        W = np.broadcast_to(self.W, (J.shape[0], *self.W.shape[-2:]))
        Winv_JT = np.linalg.solve(W, np.swapaxes(J, 1, 2))
        return methods._gram_solve(J, Winv_JT, v, self.damping)


def candidates(problem, first: Transcription, rounds: int):
    rng = np.random.default_rng(0)
    S = start_configurations(problem, 66, rng)
    count = first.n_positions**2
    W = random_spd(count, problem.robot.nv, rng)
    starts = S[rng.permutation(count) % len(S)]
    import ikopt.planners.candidates as cand

    res = {k: [] for k in ("rollouts compiled", "rollouts interpreted", "rollouts solve per step",
                           "scoring compiled", "scoring interpreted")}  # fmt: skip
    weighted_trajectories(problem, starts, W, first.intervals, 4)  # fill the cache
    first.objectives(np.zeros((2, first.nodes, problem.robot.nq)))
    for _ in range(rounds):
        for key in res:
            env = {"IKOPT_COMPILE": "0"} if "interpreted" in key else {}
            old = {k: os.environ.get(k) for k in env}
            os.environ.update(env)
            saved = cand.WeightedPseudoinverse
            if key == "rollouts solve per step":
                cand.WeightedPseudoinverse = _SolveEveryStep
            try:
                t0 = time.perf_counter()
                if key.startswith("rollouts"):
                    Qc = weighted_trajectories(problem, starts, W, first.intervals, 4)
                else:
                    first.__dict__.pop("_integrals", None)
                    compiled = False if "interpreted" in key else None
                    first.options = dataclasses.replace(first.options, compiled=compiled)
                    first.objectives(Qc)
                res[key].append(time.perf_counter() - t0)
            finally:
                cand.WeightedPseudoinverse = saved
                for k, v in old.items():
                    if v is None:
                        os.environ.pop(k, None)
                    else:
                        os.environ[k] = v
    return {k: min(v) for k, v in res.items()}, count


def refinement(cfg):
    out = {}
    for drifted in (True, False):
        s = dataclasses.replace(cfg.settings, refine_drifted_only=drifted)
        planner = IbgkpPlanner(s, seed=cfg.seed)
        t0 = time.perf_counter()
        result = planner.solve(cfg.problem)
        wall = time.perf_counter() - t0
        optima = sorted(o["objective"] for o in result.details["optima"])
        final = max(k for k in result.timings if k.startswith("level_"))
        out[drifted] = (wall, result.timings[final], optima)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--intervals", type=int, default=100)
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--write", action="store_true")
    args = ap.parse_args()
    text = []
    for label, path in CONFIGS.items():
        cfg = load_run(path)
        rows = nlp_paths(cfg.problem, args.intervals, args.rounds)
        ref = rows[0][2]
        text.append(f"\n{label}, {args.intervals} intervals, one GKP start (best of {args.rounds} "
                    "interleaved solves); Ipopt's wall time per callback [s]:\n")  # fmt: skip
        text.append("| derivatives | build [s] | solve [s] | solve ratio to MX | iterations | "
                    "objective | hess_l | jac_g | grad_f | f + g | Ipopt itself |")  # fmt: skip
        text.append("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
        for name, build, t, o, cb, _src in rows:
            rest = t - sum(cb.values())
            text.append(
                f"| {name} | {build:.2f} | {t:.3f} | {ref / t:.1f}x | {o.iterations} "
                f"| {o.objective:.9g} | {cb.get('nlp_hess_l', 0):.3f} | {cb.get('nlp_jac_g', 0):.3f} "
                f"| {cb.get('nlp_grad_f', 0):.3f} | {cb.get('nlp_f', 0) + cb.get('nlp_g', 0):.3f} "
                f"| {rest:.3f} |"
            )
            print(text[-1])
        first = Transcription(cfg.problem, 13)
        cands, count = candidates(cfg.problem, first, args.rounds)
        text.append(f"\n{label}, candidate phase ({count} weighted-pseudoinverse rollouts on "
                    "13 intervals, best of interleaved rounds) [s]: "
                    + ", ".join(f"{k} {v:.2f}" for k, v in cands.items())
                    + f"; rollouts compiled/interpreted "
                    f"{cands['rollouts interpreted'] / cands['rollouts compiled']:.2f}x faster, "
                    f"inverse once/solve per step "
                    f"{cands['rollouts solve per step'] / cands['rollouts compiled']:.2f}x, scoring "
                    f"{cands['scoring interpreted'] / cands['scoring compiled']:.2f}x.")  # fmt: skip
        print(text[-1])
        ref = refinement(cfg)
        (w1, f1, o1), (w0, f0, o0) = ref[True], ref[False]
        same = len(o1) == len(o0) and np.allclose(o1, o0, rtol=1e-9)
        text.append(f"\n{label}, full plan, final level re-solving only drifted optima vs every "
                    f"optimum: plan {w1:.1f} s vs {w0:.1f} s, final level {f1:.1f} s vs {f0:.1f} s "
                    f"({f0 / f1:.2f}x); optima {len(o1)} vs {len(o0)}, "
                    f"{'the same objectives (1e-9)' if same else 'DIFFERENT'}; best {o1[0]:.9g} "
                    f"vs {o0[0]:.9g}.")  # fmt: skip
        print(text[-1])
        if label == "Panda position line":
            flags, N = cflags(cfg.problem, args.intervals)
            interp = flags[0][2]
            text.append(f"\n{label}: per-node Hessian mapped over {N} nodes, compiler flags "
                        "(compile of the four per-node functions [s], evaluation [ms], speed-up "
                        "over interpreted): " + "; ".join(
                            f"{k} {c:.1f} s, {e * 1e3:.2f} ms, {interp / e:.1f}x"
                            for k, c, e in flags))  # fmt: skip
            print(text[-1])
    body = (
        "### Where IBGKP's time goes on the Panda, and each choice's ratio (issue 13)\n\n"
        f"Command: `python scripts/bench_ibgkp_profile.py --write` — commit {commit()}, "
        f"{machine()}. One process; A and B interleaved; {cache.describe()}.\n"
        + "\n".join(text)
        + "\n"
    )
    print(body)
    if args.write:
        write_section(ROOT / "BENCHMARKS.md", "bench_ibgkp_profile", body)


if __name__ == "__main__":
    main()
