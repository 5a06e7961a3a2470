"""Obstacle avoidance (issue 15): the scene's CasADi distances against coal, their derivatives
against finite differences, bad scenes refused with one line, the candidate ranking, and the
planar obstacle case solved by IBGKP and checked by coal at 10x resampling."""

from __future__ import annotations

import functools
import subprocess
import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
import yaml

import ikopt
from ikopt.errors import IkoptError, SceneError
from ikopt.model.builtin import load_builtin
from ikopt.planners.candidates import collision_penalty
from ikopt.planners.ibgkp import IbgkpPlanner, IbgkpSettings
from ikopt.problem import Problem
from ikopt.scene import Box, Capsule, HalfSpace, LinkPrimitive, Scene, Sphere
from ikopt.scene.exact import ExactChecker
from ikopt.scene.fit import bounding_capsule

ROOT = Path(__file__).resolve().parents[1]
PLANAR = ROOT / "problems" / "planar_obstacle.yaml"
SHORT = {"levels": (13, 25), "initial_configurations": 16, "n_runs": 8, "processes": 1}


def planar_primitives():
    return [
        LinkPrimitive("link1", [0, 0, 0], 0.02, b=[0.176, 0, 0]),
        LinkPrimitive("link2", [0, 0, 0], 0.02, b=[0.176, 0, 0]),
        LinkPrimitive("link3", [0, 0, 0], 0.02, b=[0.1375, 0, 0]),
    ]


def mixed_scene(margin=0.01):
    R = ikopt.task.rotation.rpy_matrix(np.array([0.3, -0.2, 0.5]))
    return Scene(
        [Sphere([0.2, 0.15, 0.0], 0.03, name="post"),
         Box([0.0, 0.3, 0.02], [0.05, 0.04, 0.06], R, name="box"),
         HalfSpace([0.0, 1.0, 0.2], -0.3, name="wall"),
         Capsule([0.3, -0.2, -0.1], [0.3, -0.15, 0.1], 0.02, name="rod")],
        planar_primitives(), margin=margin, tolerance=0.005,
    )  # fmt: skip


CONFIGS = np.array([[0.3, 0.8, 0.5], [-0.4, 1.9, 1.0], [1.2, -0.6, 2.0], [2.5, 0.4, -1.1]])


def grouped_min(scene, d):
    """The smallest row of each (primitive, obstacle) pair, in the checker's pair order."""
    pairs = scene.pairs()
    keys = list(dict.fromkeys(pairs))
    return np.array([min(d[i] for i, p in enumerate(pairs) if p == k) for k in keys])


@pytest.mark.parametrize("q", CONFIGS)
def test_exact_pairs_match_coal(q):
    """Sphere and half-space rows equal coal's distances (1e-9 m)."""
    robot, scene = load_builtin("planar3r"), mixed_scene()
    mine = grouped_min(scene, scene.distances(robot, q)[0]).reshape(3, 4)
    coal = ExactChecker(robot, scene, "primitives").distances(q).reshape(3, 4)
    np.testing.assert_allclose(mine[:, [0, 2]], coal[:, [0, 2]], atol=1e-9)


@pytest.mark.parametrize("q", CONFIGS)
def test_chain_and_box_rows_are_conservative_within_their_bound(q):
    """Box and capsule rows lie in [coal - tolerance - eps, coal] (module docstring bound)."""
    robot, scene = load_builtin("planar3r"), mixed_scene()
    mine = grouped_min(scene, scene.distances(robot, q)[0]).reshape(3, 4)
    coal = ExactChecker(robot, scene, "primitives").distances(q).reshape(3, 4)
    bound = np.array([0.005 + 1e-3, 0.005])
    assert np.all(mine[:, [1, 3]] <= coal[:, [1, 3]] + 1e-9)
    assert np.all(mine[:, [1, 3]] >= coal[:, [1, 3]] - bound - 1e-9)


def test_clearance_jacobian_matches_finite_differences():
    """The exact Jacobian of every row against central differences (h = 1e-6 rad, 1e-6 m/rad)."""
    robot, scene = load_builtin("planar3r"), mixed_scene()
    fn = scene.function(robot)
    q = ca.SX.sym("q", 3)
    jac = ca.Function("clearance_jacobian", [q], [ca.jacobian(fn(q), q)])
    x, h = CONFIGS[1], 1e-6
    fd = np.column_stack([(np.asarray(fn(x + h * e)) - np.asarray(fn(x - h * e))).ravel() / (2 * h)
                          for e in np.eye(3)])  # fmt: skip
    np.testing.assert_allclose(np.asarray(jac(x)), fd, atol=1e-6)


def test_clearance_hessian_matches_finite_differences():
    """Second derivatives of the summed rows against differences of the exact gradient."""
    robot, scene = load_builtin("planar3r"), mixed_scene()
    fn = scene.function(robot)
    q = ca.SX.sym("q", 3)
    s = ca.sum1(fn(q))
    grad = ca.Function("clearance_gradient", [q], [ca.gradient(s, q)])
    hess = ca.Function("clearance_hessian", [q], [ca.hessian(s, q)[0]])
    x, h = CONFIGS[0], 1e-6
    fd = np.column_stack([(np.asarray(grad(x + h * e)) - np.asarray(grad(x - h * e))).ravel()
                          / (2 * h) for e in np.eye(3)])  # fmt: skip
    np.testing.assert_allclose(np.asarray(hess(x)), fd, atol=1e-4)


def test_fitted_capsule_contains_every_point():
    rng = np.random.default_rng(0)
    P = rng.normal(size=(500, 3)) * [0.1, 0.03, 0.02] + [0.1, 0.2, 0.3]
    a, b, r = bounding_capsule(P)
    t = np.clip((P - a) @ (b - a) / np.dot(b - a, b - a), 0, 1)
    d = np.linalg.norm(P - (a + t[:, None] * (b - a)), axis=1)
    assert d.max() <= r + 1e-12


def test_a_negative_radius_is_an_ikopt_error():
    with pytest.raises(IkoptError, match=r"radius = -0\.1: must be positive"):
        Sphere([0, 0, 0], -0.1)


def test_a_primitive_on_an_unknown_frame_is_a_scene_error():
    scene = Scene([Sphere([1, 0, 0], 0.1)], [LinkPrimitive("elbow", [0, 0, 0], 0.02)])
    with pytest.raises(SceneError, match="frame = 'elbow': no such frame"):
        scene.distances(load_builtin("planar3r"), np.zeros(3))


def bad_scene(tmp_path: Path, edit) -> subprocess.CompletedProcess:
    data = yaml.safe_load(PLANAR.read_text())
    edit(data["scene"])
    path = tmp_path / "p.yaml"
    path.write_text(yaml.safe_dump(data))
    out = subprocess.run([sys.executable, "-m", "ikopt.cli", "validate", str(path)],
                         capture_output=True, text=True, cwd=ROOT, timeout=120)  # fmt: skip
    return out, path


def one_line(out) -> str:
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in out.stderr, out.stderr
    return lines[0]


def test_cli_refuses_a_negative_obstacle_radius(tmp_path):
    out, path = bad_scene(tmp_path, lambda s: s["obstacles"][0].update(radius=-0.03))
    assert out.returncode == 2
    assert one_line(out) == (
        f"ikopt: error: {path}: scene.obstacles[0].radius = -0.03: must be positive"
    )


def test_cli_refuses_an_obstacle_on_the_start_point(tmp_path):
    out, path = bad_scene(tmp_path, lambda s: s["obstacles"][0].update(centre=[0.46, 0.0, 0.0]))
    assert out.returncode == 2
    assert one_line(out).startswith(
        f"ikopt: error: {path}: scene.obstacles[0] = 'post': contains the path's start point"
    )


def test_cli_refuses_an_unknown_link(tmp_path):
    out, path = bad_scene(tmp_path, lambda s: s["robot"][1].update(frame="forearm"))
    assert out.returncode == 2
    assert one_line(out) == (
        f"ikopt: error: {path}: scene.robot[1].frame = 'forearm': no frame named 'forearm' in "
        "planar3r"
    )


def test_a_start_configuration_inside_an_obstacle_is_refused(tmp_path):
    p, _, _, _ = planar()
    q = p.seed_configuration
    elbow = p.robot.frame_placement(q, "link2").translation
    data = yaml.safe_load(PLANAR.read_text())
    data["initial"] = {"kind": "fixed", "configuration": q.tolist()}
    data["scene"]["obstacles"][0].update(centre=elbow.tolist(), radius=0.02)
    path = tmp_path / "p.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(IkoptError, match="overlaps robot primitive"):
        ikopt.load_problem(path)


@functools.cache
def planar():
    p = ikopt.load_problem(PLANAR)
    free = Problem(p.name, p.robot, p.task, p.costs, (), p.initial, source=p.source,
                   seed_configuration=p.seed_configuration, check_reach=False)  # fmt: skip
    scene = p.constraint("clearance").scene
    return p, free, scene, ExactChecker(p.robot, scene)


@functools.cache
def planar_result(constrained: bool):
    p, free, _, _ = planar()
    return IbgkpPlanner(IbgkpSettings(**SHORT)).plan(p if constrained else free)


def test_candidate_penalty_ranks_colliding_candidates_behind():
    p, _, _, _ = planar()
    Q = np.stack([planar_result(False).trajectory.q, planar_result(True).trajectory.q])
    pen = collision_penalty(p, Q, 1.0)
    assert pen[0] > 1.0 and pen[1] == 0.0


def test_planar_obstacle_free_optimum_collides():
    _, _, _, checker = planar()
    r = planar_result(False)
    assert checker.clearance(r.trajectory.t, r.trajectory.q, 10).minimum < 0


def test_planar_constrained_optimum_keeps_the_margin_at_every_node():
    _, _, scene, checker = planar()
    r = planar_result(True)
    assert r.status.name == "SUCCESS"
    nodes = np.array([checker.distances(q).min() for q in r.trajectory.q])
    assert nodes.min() >= scene.margin - 1e-7


def test_planar_constrained_optimum_is_clear_at_10x_resampling():
    _, _, _, checker = planar()
    r = planar_result(True)
    assert checker.clearance(r.trajectory.t, r.trajectory.q, 10).minimum >= 0


def test_planar_constrained_optimum_tracks_the_nodes():
    r = planar_result(True)
    assert r.evaluation.tracking_error.max() <= 1e-8


def test_planar_avoidance_costs_energy():
    """The constrained optimum's KE integral is not below the obstacle-free one (1e-9 J s)."""
    free = planar_result(False).evaluation.kinetic_energy_integral
    held = planar_result(True).evaluation.kinetic_energy_integral
    assert held >= free - 1e-9


PANDA = ROOT / "problems" / "spatial" / "panda_box.yaml"
PANDA_SHORT = {"levels": (7, 13), "initial_configurations": 8, "n_runs": 4, "processes": 1}


@functools.cache
def panda():
    p = ikopt.load_problem(PANDA)
    kept = tuple(c for c in p.constraints if c.name != "clearance")
    free = Problem(p.name, p.robot, p.task, p.costs, kept, p.initial, source=p.source,
                   seed_configuration=p.seed_configuration, check_reach=False)  # fmt: skip
    scene = p.constraint("clearance").scene
    return p, free, scene, ExactChecker(p.robot, scene, "meshes")


@functools.cache
def panda_result(constrained: bool):
    p, free, _, _ = panda()
    return IbgkpPlanner(IbgkpSettings(**PANDA_SHORT)).plan(p if constrained else free)


def test_panda_fitted_capsules_contain_their_meshes():
    """Every vertex of every URDF collision mesh lies in its fitted capsule (1e-9 m)."""
    import pinocchio as pin

    from ikopt.scene.exact import _package_dirs, urdf_path

    p, _, scene, _ = panda()
    path = urdf_path(p.robot)
    model = pin.buildModelFromUrdf(str(path))
    gmodel = pin.buildGeomFromUrdf(model, str(path), pin.COLLISION,
                                   package_dirs=_package_dirs(path))  # fmt: skip
    prims = {prim.name: prim for prim in scene.primitives}
    worst = -np.inf
    for obj in gmodel.geometryObjects:
        if not hasattr(obj.geometry, "vertices"):
            continue
        M = model.frames[obj.parentFrame].placement.inverse() * obj.placement
        V = np.asarray(obj.geometry.vertices()) @ M.rotation.T + M.translation
        c = prims[obj.name]
        ab = c.b - c.a
        t = np.clip((V - c.a) @ ab / max(ab @ ab, 1e-24), 0, 1)
        d = np.linalg.norm(V - (c.a + t[:, None] * ab), axis=1) - c.radius
        worst = max(worst, d.max())
    assert worst <= 1e-9


@pytest.mark.slow
def test_panda_obstacle_free_optimum_hits_the_box():
    _, _, _, checker = panda()
    r = panda_result(False)
    assert checker.clearance(r.trajectory.t, r.trajectory.q, 10).minimum < 0


@pytest.mark.slow
def test_panda_constrained_optimum_keeps_the_margin_at_every_node():
    """The fitted capsules keep the margin (CasADi rows, conservative) at every node."""
    p, _, scene, _ = panda()
    r = panda_result(True)
    assert r.status.name == "SUCCESS"
    assert scene.distances(p.robot, r.trajectory.q).min() >= scene.margin - 1e-7


@pytest.mark.slow
def test_panda_constrained_optimum_is_clear_on_the_meshes_at_10x_resampling():
    _, _, _, checker = panda()
    r = panda_result(True)
    assert checker.clearance(r.trajectory.t, r.trajectory.q, 10).minimum >= 0


@pytest.mark.slow
def test_panda_constrained_optimum_tracks_the_nodes():
    r = panda_result(True)
    assert r.evaluation.tracking_error.max() <= 1e-8


def test_evaluation_reports_the_exact_worst_clearance():
    """The evaluation's exact clearance is coal's minimum at 10x resampling (same number)."""
    _, _, _, checker = planar()
    r = planar_result(True)
    expected = checker.clearance(r.trajectory.t, r.trajectory.q, 10).minimum
    got = r.evaluation.summary()["clearance"]["exact"]["min_clearance_m"]
    assert abs(got - expected) <= 1e-12


def test_a_scene_pickles_without_its_caches():
    """A scene that has built its functions and coal checker crosses a process boundary and
    gives the same rows (multi-start workers, studies)."""
    import pickle

    p, _, scene, _ = planar()
    scene.distances(p.robot, CONFIGS[:1])
    back = pickle.loads(pickle.dumps(scene))
    np.testing.assert_array_equal(
        back.distances(p.robot, CONFIGS), scene.distances(p.robot, CONFIGS)
    )


# -- self-collision --------------------------------------------------------------------------------
def _self_scene():
    """A far-away post and the planar arm's three capsules, self-collision on."""
    return Scene([Sphere([5.0, 5.0, 0.0], 0.01, name="far")], planar_primitives(),
                 margin=0.0, tolerance=0.005, self_collision=True)  # fmt: skip


def _segment_distance(a, b, c, d, samples: int = 4001) -> float:
    """Segment-segment distance [m] by dense sampling of the first segment (numpy alone)."""
    s = np.linspace(0.0, 1.0, samples)[:, None]
    p = a + s * (b - a)
    t = np.clip(((p - c) @ (d - c)) / ((d - c) @ (d - c)), 0.0, 1.0)[:, None]
    return float(np.min(np.linalg.norm(p - (c + t * (d - c)), axis=1)))


def test_self_collision_pairs_skip_adjacent_links():
    """On the 3R arm only links 1 and 3 are non-adjacent: one pair, its chain's rows appended."""
    robot = load_builtin("planar3r")
    scene = _self_scene()
    assert scene.self_pairs(robot) == [(0, 2)]
    scene.function(robot)
    self_rows = [p for p in scene.pairs() if p[1] != "far"]
    assert set(self_rows) == {("link1", "link3")}
    assert len(self_rows) == planar_primitives()[0].chain(0.005)[0]
    assert len(scene.pairs()) == scene.distances(robot, np.zeros(3)).shape[1]


@pytest.mark.parametrize("q", [[0.0, 2.6, 2.6], [0.3, 2.9, 2.2], [0.0, 2.2, 2.9], [0.5, 1.0, 0.5]])
def test_self_collision_rows_bound_the_true_capsule_distance(q):
    """min of the link1-link3 rows is within [true - tolerance, true] of the capsule distance
    (segments by Pinocchio frame placements, distance by dense sampling), folded or not."""
    robot = load_builtin("planar3r")
    scene = _self_scene()
    d = scene.distances(robot, np.array(q))[0]
    rows = [v for v, p in zip(d, scene.pairs()) if p == ("link1", "link3")]
    ends = []
    for prim in (scene.primitives[0], scene.primitives[2]):
        M = robot.frame_placement(np.array(q), prim.frame)
        ends.append([M.translation + M.rotation @ prim.a, M.translation + M.rotation @ prim.b])
    true = _segment_distance(*ends[0], *ends[1]) - 2 * 0.02
    assert true - 0.005 - 1e-9 <= min(rows) <= true + 1e-6, (min(rows), true)


def test_self_collision_is_checked_by_coal():
    """The exact checker adds the non-adjacent pair; its distance at a folded pose is negative
    like the rows'."""
    robot = load_builtin("planar3r")
    scene = _self_scene()
    checker = ExactChecker(robot, scene, geometry="primitives")
    assert ("link1", "link3") in checker.pairs and ("link1", "link2") not in checker.pairs
    q = np.array([0.0, 2.6, 2.6])
    k = checker.pairs.index(("link1", "link3"))
    d = scene.distances(robot, q)[0]
    rows = [v for v, p in zip(d, scene.pairs()) if p == ("link1", "link3")]
    assert checker.distances(q)[k] < 0 and min(rows) < 0


def test_self_collision_key_reaches_the_scene(tmp_path):
    doc = yaml.safe_load(PLANAR.read_text())
    doc["scene"]["self_collision"] = True
    path = tmp_path / "p.yaml"
    path.write_text(yaml.safe_dump(doc))
    problem = ikopt.load_problem(path)
    scene = problem.constraint("clearance").scene
    assert scene.self_collision and scene.describe()["self_collision"] is True


# -- a post on the obstacle-free optimum's path: the clearance bound binds ---------------------
VALIDATION = ROOT / "problems" / "validation_line.yaml"
POST_CENTRE = [0.25, -0.15, 0.0]  # [m] beside link 2's sweep of the free optimum
POST_SHORT = 0.005  # [m] the free optimum's clearance to the post: between 0 and the margin
POST_MARGIN = 0.01  # [m]


def _post_scene(radius: float, margin: float) -> Scene:
    prims = [LinkPrimitive(f"link{i}", [0, 0, 0], 0.015, b=[b, 0, 0])
             for i, b in ((1, 0.176), (2, 0.176), (3, 0.1375))]  # fmt: skip
    return Scene([Sphere(POST_CENTRE, radius, name="post")], prims, margin=margin,
                 tolerance=0.005)  # fmt: skip


@functools.cache
def post():
    """The validation line (KE integral) and its IBGKP optimum, then a post whose radius leaves
    that optimum exactly POST_SHORT from it (coal's node distance to a point post, minus
    POST_SHORT), and the problem with the post and POST_MARGIN: the free optimum is infeasible
    by POST_MARGIN - POST_SHORT, so the constrained optimum must hold the bound."""
    from ikopt.constraints.clearance import ObstacleClearance

    free = ikopt.load_problem(VALIDATION)
    free_result = IbgkpPlanner(IbgkpSettings(**SHORT)).plan(free)
    probe = ExactChecker(free.robot, _post_scene(1e-9, 0.0))
    reach = min(probe.distances(q).min() for q in free_result.trajectory.q)
    scene = _post_scene(reach - POST_SHORT, POST_MARGIN)
    held = Problem("validation_line_post", free.robot, free.task, free.costs,
                   (ObstacleClearance(scene),), free.initial, source=free.source)  # fmt: skip
    return free, free_result, held, scene, ExactChecker(free.robot, scene)


@functools.cache
def post_result():
    return IbgkpPlanner(IbgkpSettings(**SHORT)).plan(post()[2])


def test_post_leaves_the_free_optimum_short_of_the_margin():
    """Coal's node clearance of the free optimum to the post is POST_SHORT (1e-9 m)."""
    _, free_result, _, _, checker = post()
    nodes = min(checker.distances(q).min() for q in free_result.trajectory.q)
    assert abs(nodes - POST_SHORT) <= 1e-9


def test_post_constrained_optimum_holds_the_clearance_at_the_margin():
    """The clearance constraint is active at the optimum: coal's smallest node clearance equals
    the margin (1e-6 m), and the optimum costs more than the free one."""
    _, free_result, _, _, checker = post()
    r = post_result()
    assert r.status.name == "SUCCESS"
    nodes = min(checker.distances(q).min() for q in r.trajectory.q)
    assert abs(nodes - POST_MARGIN) <= 1e-6
    assert r.evaluation.objective > free_result.evaluation.objective


def test_evaluation_reports_a_clearance_between_0_and_the_margin_as_a_violation():
    """The free optimum on the post problem: its clearance violation is the margin minus coal's
    node clearance (1e-9 m), and the clearance report gives that clearance."""
    from ikopt.evaluation import evaluate

    _, free_result, held, _, checker = post()
    ev = evaluate(held, free_result.trajectory)
    nodes = min(checker.distances(q).min() for q in free_result.trajectory.q)
    assert abs(ev.violations["clearance"] - (POST_MARGIN - nodes)) <= 1e-9
    summary = ev.summary()
    assert summary["max_limit_violation"] >= POST_MARGIN - POST_SHORT - 1e-9
    assert abs(summary["clearance"]["nodes"]["min_clearance_m"] - nodes) <= 1e-9


def test_export_reports_a_clearance_between_0_and_the_margin_as_violated(tmp_path):
    """The free optimum written as a result folder and exported against the post problem at
    100 Hz: its clearance check is violated, its value coal's smallest clearance over the
    resampled points (1e-9 m), between 0 and the margin."""
    from ikopt.report.writer import write_result
    from ikopt.results import export

    free, free_result, held, _, checker = post()
    folder = write_result(tmp_path / "free", free_result, free, {}, with_figures=False,
                          with_view=False)  # fmt: skip
    exported = export.export_result(folder, 100.0, problem=held)
    check = next(c for c in exported.checks if c.quantity == "clearance")
    sampled = min(checker.distances(q).min() for q in exported.q)
    assert abs(check.value - sampled) <= 1e-9
    assert 0.0 < check.value < POST_MARGIN
    assert check.limit == POST_MARGIN and check.violated and not exported.ok
    assert any("clearance" in line and "VIOLATED" in line
               for line in export.summary_lines(exported))  # fmt: skip
