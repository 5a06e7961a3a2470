"""Where IBGKP's time goes on the Panda, and each speed choice as a ratio measured in
one process (A and B interleaved):

1. the final-level NLP (100 intervals) built and solved from one GKP start by four derivative
   paths: CasADi's derivatives of the mapped MX graph (the previous default on the Panda), of the
   expanded SX graph, and the per-node structured derivatives interpreted and compiled; with
   Ipopt's wall time per callback;
2. the compiler flags of the compiled per-node functions (compile time and Hessian evaluation);
3. candidate rollouts and scoring, compiled against interpreted, and the weighted pseudoinverse
   with W inverted once against a solve per step;
4. the final level re-solving from the first level every optimum or only those whose chain
   drifted (full plans; same optima?);
5. case 1a (the planar validation line, thesis settings): each speed choice
   (the planner time halved) against what it replaced, A and B interleaved, with whether the
   numbers are the same.

    python -m scripts.bench.bench_ibgkp_profile --write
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

from ikopt.config import load_run
from ikopt.local import engine, methods
from ikopt.local.methods import random_spd
from ikopt.local.terms import BatchTerms
from ikopt.model import cache
from ikopt.model.batch import BatchFunction
from ikopt.model.symbolic import SymbolicFunctions
from ikopt.planners.candidates import start_configurations, weighted_trajectories
from ikopt.planners.ibgkp import IbgkpPlanner
from ikopt.task.projection import BatchProjector
from ikopt.transcription.nlp import IpoptOptions, Transcription
from scripts.report import ROOT, commit, machine, write_section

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
        return methods.gram_solve(J, Winv_JT, v, self.damping)


def candidates(problem, first: Transcription, rounds: int):
    rng = np.random.default_rng(0)
    S = start_configurations(problem, 66, rng)
    count = first.n_positions**2
    W = random_spd(count, problem.robot.nv, rng)
    starts = S[rng.permutation(count) % len(S)]
    res = {k: [] for k in ("rollouts compiled", "rollouts interpreted", "rollouts solve per step",
                           "scoring compiled", "scoring interpreted")}  # fmt: skip
    weighted_trajectories(problem, starts, W, first.intervals, 4)  # fill the cache
    first.objectives(np.zeros((2, first.nodes, problem.robot.nq)))
    for _ in range(rounds):
        for key in res:
            env = {"IKOPT_COMPILE": "0"} if "interpreted" in key else {}
            old = {k: os.environ.get(k) for k in env}
            os.environ.update(env)
            saved = engine.WeightedPseudoinverse
            if key == "rollouts solve per step":
                engine.WeightedPseudoinverse = _SolveEveryStep
            try:
                t0 = time.perf_counter()
                if key.startswith("rollouts"):
                    Qc = weighted_trajectories(problem, starts, W, first.intervals, 4)
                else:
                    first.clear_integrals()
                    compiled = False if "interpreted" in key else None
                    first.options = dataclasses.replace(first.options, compiled=compiled)
                    first.objectives(Qc)
                res[key].append(time.perf_counter() - t0)
            finally:
                engine.WeightedPseudoinverse = saved
                for k, v in old.items():
                    if v is None:
                        os.environ.pop(k, None)
                    else:
                        os.environ[k] = v
    return {k: min(v) for k, v in res.items()}, count


def _best_of(fns: dict, rounds: int) -> dict:
    """Interleaved rounds of each callable; the least wall time [s] of each."""
    times = {k: [] for k in fns}
    for _ in range(rounds):
        for k, fn in fns.items():
            t0 = time.perf_counter()
            fn()
            times[k].append(time.perf_counter() - t0)
    return {k: min(v) for k, v in times.items()}


def _old_scoring(first: Transcription, C: int):
    """The previous scoring: the MX graph mapping the compiled node integrands, itself mapped
    over the candidates and called with DM conversions."""
    fn = first.integrals_function()  # the interpreted graph; rebuilt with the compiled node inside
    X = ca.MX.sym("x", fn.size1_in(0))
    robot = first.problem.robot
    q, qd = ca.SX.sym("q", robot.nq), ca.SX.sym("qd", robot.nv)
    qdd = ca.SX.sym("qdd", robot.nv)
    qdc, qddc = ca.SX.sym("qdc", robot.nv), ca.SX.sym("qddc", robot.nv)
    from ikopt.transcription.nlp import split_integrand

    parts = [split_integrand(c, robot, q, qd, qdd, qdc, qddc) for c in (first.cost, *first.extra)]
    node = cache.compiled(
        ca.Function(
            "node_integrands",
            [q, qd, qdd, qdc, qddc],
            [ca.vertcat(*[p[0] for p in parts]), ca.vertcat(*[p[1] for p in parts])],
            {"cse": True},
        )
    )
    Xm = ca.reshape(X, robot.nq, first.free_nodes)
    Qfull, QD, QDD, QDC, QDDC = first.node_differences(Xm)
    Gb, Gc = node.map(first.nodes)(Qfull, QD.T, QDD.T, QDC.T, QDDC.T)
    values = ca.mtimes(Gb, ca.DM(first.weights)) + ca.mtimes(Gc, ca.DM(first.trapezoid))
    mapped = ca.Function("integrals", [X], [values]).map(C)

    def score(Qs):
        Xs = Qs[:, : first.free_nodes].reshape(len(Qs), -1).T
        return np.asarray(mapped(Xs))[0]

    return score


def _old_solve(trans: Transcription):
    """The previous solve call: the nlpsol called with numpy arrays (DM conversions)."""

    def solve(Q0):
        x0 = np.clip(trans.variables(Q0), trans.lbx, trans.ubx)
        sol = trans.solver(x0=x0, p=trans.x_ref.reshape(-1, order="F"), lbx=trans.lbx,
                           ubx=trans.ubx, lbg=trans.lbg, ubg=trans.ubg)  # fmt: skip
        trans.solver.stats()
        x, g = np.asarray(sol["x"]).ravel(), np.asarray(sol["g"]).ravel()
        trans.violation(x, g)
        return trans.full_grid(x), float(sol["f"]), np.asarray(sol["lam_g"]).ravel()

    return solve


def _sx_node_map(trans: Transcription):
    """The previous node map: the SX Jacobian of the stacked node variables."""
    xs = ca.SX.sym("x", trans.n_variables)
    Z = ca.vec(ca.vertcat(*trans.node_inputs(xs)))
    A = ca.Function("node_map", [xs], [ca.jacobian(Z, xs)])
    return A(np.zeros(trans.n_variables)).sparse().tocsr()


def rollout_choices(s, W, C, first, settings, problem, starts, ab, n0, q0, dt, tasks):
    """Case 1a's candidate rollouts, rollout terms and candidate scoring, each against what it
    replaced."""
    lean = engine.weighted_rollouts(
        problem.robot, tasks, q0, W, dt, s.candidate_substeps, compiled=True
    )
    full = engine.run_batch(problem.robot, methods.WeightedPseudoinverse(W), tasks, q0, settings)
    ab(
        "candidate rollouts (1,521, 52 steps)",
        "engine scheme, no per-node bookkeeping",
        "run_batch",
        lambda: engine.weighted_rollouts(
            problem.robot, tasks, q0, W, dt, s.candidate_substeps, compiled=True
        ),
        lambda: engine.run_batch(
            problem.robot, methods.WeightedPseudoinverse(W), tasks, q0, settings
        ),
        "bit for bit" if np.array_equal(lean.q, full.q, equal_nan=True) else "DIFFERENT",
    )
    single = BatchTerms(problem.robot, problem.task, C, dynamics=False).single
    qs, qds = q0, np.zeros_like(q0)
    loop, calls = BatchFunction(single, C, compiled=True), BatchFunction(single, C)
    calls.use(cache.compiled(single, cache.EVALUATION_FLAGS).map(C, "serial"))
    same = all(np.array_equal(x, y) for x, y in zip(loop(qs, qds), calls(qs, qds), strict=True))
    ab(
        "rollout terms, one call for 1,521 configurations",
        "compiled map (one C loop)",
        "map of the compiled function",
        lambda: loop(qs, qds),
        lambda: calls(qs, qds),
        "bit for bit" if same else "DIFFERENT",
    )
    Qc = weighted_trajectories(problem, starts[np.arange(C) % len(starts)], W, n0, 4)
    old = _old_scoring(first, C)
    same = np.array_equal(first.objectives(Qc)[0], old(Qc))
    ab(
        "scoring 1,521 candidates",
        "compiled map of the integrals (-O2)",
        "MX map of the compiled node integrands",
        lambda: first.objectives(Qc),
        lambda: old(Qc),
        "bit for bit" if same else "DIFFERENT",
    )


def solve_choices(s, first, planner, problem, starts, ab, cfg, n0):
    """Case 1a's start configurations, first-level solves and node maps, each against what it
    replaced."""
    proj = {c: BatchProjector(problem.robot, problem.task, len(starts) * 20, compiled=c)
            for c in (True, False)}  # fmt: skip
    Q = np.random.default_rng(1).uniform(-np.pi, np.pi, (len(starts) * 20, problem.robot.nq))
    outs = {c: p(Q, problem.task.start_value, iterations=30, max_step=0.5) for c, p in proj.items()}
    diff = float(np.max(np.abs(outs[True][0] - outs[False][0])))
    ab(
        "start configurations (1,320 x 30 Gauss-Newton steps)",
        "compiled terms",
        "interpreted terms",
        lambda: proj[True](Q, problem.task.start_value, iterations=30, max_step=0.5),
        lambda: proj[False](Q, problem.task.start_value, iterations=30, max_step=0.5),
        f"{diff:.1e} rad",
    )
    picked = planner.gkp_candidates(problem, first, n0, np.random.default_rng(cfg.seed))
    guesses = [picked.Q[i] for i in picked.best]  # the multi-start's
    old_solve = _old_solve(first)
    same = all(np.array_equal(first.solve(g).Q, old_solve(g)[0]) for g in guesses[:8])
    ab(
        "48 first-level Ipopt solves",
        "function buffer",
        "nlpsol called with numpy arrays",
        lambda: [first.solve(g) for g in guesses],
        lambda: [old_solve(g) for g in guesses],
        "bit for bit" if same else "DIFFERENT",
    )
    levels = [
        planner.level_transcription(problem, n) for n in s.level_intervals(problem.task.duration)
    ]
    same = all(np.array_equal(t.node_map().toarray(), _sx_node_map(t).toarray()) for t in levels)
    ab(
        "node maps of the four levels",
        "difference coefficients (numpy)",
        "SX Jacobian",
        lambda: [t.node_map() for t in levels],
        lambda: [_sx_node_map(t) for t in levels],
        "bit for bit" if same else "DIFFERENT",
    )


def small_choices(W, C, first, problem, ab):
    """Case 1a's symbolic functions, W^-1 J^T and the scoring map's cache key, each against what
    it replaced."""
    model = problem.robot.model
    ab(
        "the robot's symbolic functions a kinetic-energy plan needs",
        "kinetic energy only",
        "all five",
        lambda: SymbolicFunctions(model).kinetic_energy,
        lambda: [getattr(SymbolicFunctions(model), n) for n in SymbolicFunctions.NAMES],
        "same",
    )
    J = np.ascontiguousarray(np.random.default_rng(2).standard_normal((C, 2, 3)))
    JT = np.ascontiguousarray(J.transpose(0, 2, 1))
    Winv = np.linalg.inv(W)
    same = np.array_equal(Winv @ JT, Winv @ np.swapaxes(J, 1, 2))
    ab(
        "W^-1 J^T of 1,521 configurations",
        "contiguous J^T",
        "transposed view of J",
        lambda: Winv @ JT,
        lambda: Winv @ np.swapaxes(J, 1, 2),
        "bit for bit" if same else "DIFFERENT",
    )
    fn = first.integrals_function()
    ab(
        "cache key of the compiled scoring map",
        "serialise the function, add the batch size",
        "serialise the map",
        lambda: fn.serialize(),
        lambda: fn.map(C, "serial").serialize(),
        "-",
    )


def case_1a_choices(rounds: int) -> list[tuple[str, str, str, float, float, str]]:
    """(choice, A, B, A [ms], B [ms], same numbers?) of each kept change on case 1a."""
    cfg = load_run(ROOT / "configs/global/case_1a.yaml")
    problem, s = cfg.problem, cfg.settings
    planner = IbgkpPlanner(s, seed=cfg.seed)
    n0 = s.level_intervals(problem.task.duration)[0]
    first = planner.level_transcription(problem, n0)
    rng = np.random.default_rng(0)
    starts = start_configurations(problem, s.initial_configurations, rng)
    C = first.n_positions**2
    W = random_spd(C, problem.robot.nv, rng)
    q0 = starts[rng.permutation(C) % len(starts)]
    dt = problem.task.duration / (n0 * s.candidate_substeps)
    tasks = [problem.task] * C
    settings = engine.EngineSettings(dt=dt, feedback_gain=1 / dt, rules=(), indices=False,
                                     log_every=s.candidate_substeps, dynamics=False,
                                     compiled=True)  # fmt: skip
    rows = []

    def ab(choice, a_name, b_name, a, b, same):
        t = _best_of({"a": a, "b": b}, rounds)
        rows.append((choice, a_name, b_name, t["a"] * 1e3, t["b"] * 1e3, same))
        print(rows[-1])

    rollout_choices(s, W, C, first, settings, problem, starts, ab, n0, q0, dt, tasks)
    solve_choices(s, first, planner, problem, starts, ab, cfg, n0)
    small_choices(W, C, first, problem, ab)
    return rows


def evaluation_flags(rounds: int) -> list[tuple[str, float, float, float, float, bool]]:
    """The evaluation-only batch functions of the Panda pose line compiled with -O0 and with
    cache.EVALUATION_FLAGS: (function, compile -O0 [s], compile flags [s], eval -O0 [ms],
    eval flags [ms], bit for bit)."""
    from ikopt.local.terms import BatchTerms
    from ikopt.model.batch import BatchFunction
    from ikopt.task.projection import BatchProjector

    cfg = load_run(CONFIGS["Panda pose line"])
    problem = cfg.problem
    first = Transcription(problem, 13)
    C = first.n_positions**2
    rng = np.random.default_rng(0)
    cases = {
        "rollout terms (9,604)": (BatchTerms(problem.robot, problem.task, C, dynamics=False).single,
                                  C, (rng.uniform(-1, 1, (C, 7)), np.zeros((C, 7)))),
        "projection terms (1,320)": (BatchProjector(problem.robot, problem.task, 1320).fn.single,
                                     1320, (rng.uniform(-1, 1, (1320, 7)),
                                            np.tile(problem.task.start_value, (1320, 1)))),
        "scoring integrals (9,604)": (first.integrals_function(), C,
                                      (0.1 * rng.uniform(-1, 1, (C, first.n_positions)),)),
    }  # fmt: skip
    out = []
    saved = {k: os.environ.get(k) for k in ("IKOPT_CACHE_DIR", "IKOPT_CFLAGS")}
    with tempfile.TemporaryDirectory() as tmp:
        os.environ["IKOPT_CACHE_DIR"] = tmp
        cache.clear_memory()  # compile here, not a function this process holds already
        try:
            for name, (single, B, args) in cases.items():
                built, compile_s = {}, {}
                for flags in ("-O0", cache.EVALUATION_FLAGS):
                    os.environ["IKOPT_CFLAGS"] = flags
                    t0 = time.perf_counter()
                    built[flags] = BatchFunction(single, B, compiled=True)
                    compile_s[flags] = time.perf_counter() - t0
                a, b = (built[f](*args) for f in ("-O0", cache.EVALUATION_FLAGS))
                same = all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
                fns = {f: (lambda f=f, b=built, x=args: b[f](*x)) for f in built}
                t = _best_of(fns, max(rounds, 3))
                out.append((name, compile_s["-O0"], compile_s[cache.EVALUATION_FLAGS],
                            t["-O0"] * 1e3, t[cache.EVALUATION_FLAGS] * 1e3, same))  # fmt: skip
                print(out[-1])
        finally:
            for k, v in saved.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v
    return out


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


def panda_sections(args, text):
    """Each Panda line: the derivative paths of the final-level NLP, the candidate phase, the
    refinement and (position line) the compiler flags, as lines of text."""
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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--intervals", type=int, default=100)
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--write", action="store_true")
    args = ap.parse_args()
    text = []
    panda_sections(args, text)
    text.append(
        f"\nCase 1a (thesis settings): each speed choice against "
        f"what it replaced, best of {max(args.rounds, 3)} interleaved rounds:\n"
    )
    text.append("| choice | A (kept) | B (replaced) | A [ms] | B [ms] | B / A | numbers |")
    text.append("| --- | --- | --- | ---: | ---: | ---: | --- |")
    for choice, a, b, ta, tb, same in case_1a_choices(max(args.rounds, 3)):
        text.append(f"| {choice} | {a} | {b} | {ta:.2f} | {tb:.2f} | {tb / ta:.1f}x | {same} |")
    text.append(
        f"\nPanda pose line, evaluation-only batch functions compiled with -O0 and with "
        f"`{cache.EVALUATION_FLAGS}` (fresh cache):\n"
    )
    text.append(
        "| function | compile -O0 [s] | compile -O2 [s] | eval -O0 [ms] | eval -O2 [ms] "
        "| speed-up | numbers |"
    )
    text.append("| --- | ---: | ---: | ---: | ---: | ---: | --- |")
    for name, c0, c2, e0, e2, same in evaluation_flags(args.rounds):
        text.append(
            f"| {name} | {c0:.2f} | {c2:.2f} | {e0:.2f} | {e2:.2f} | {e0 / e2:.1f}x "
            f"| {'bit for bit' if same else 'DIFFERENT'} |"
        )
    body = (
        "### Where IBGKP's time goes on the Panda, and each choice's ratio\n\n"
        f"Command: `python -m scripts.bench.bench_ibgkp_profile --write` — commit {commit()}, "
        f"{machine()}. One process; A and B interleaved; {cache.describe()}.\n"
        + "\n".join(text)
        + "\n"
    )
    print(body)
    if args.write:
        write_section(ROOT / "BENCHMARKS.md", "bench_ibgkp_profile", body)


if __name__ == "__main__":
    main()
