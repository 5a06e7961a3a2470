"""The 3-D view: every result folder gets a self-contained ``view.html``; in a real headless
Chromium (software WebGL) it loads without console errors, draws the arm (pixels that change
when the robot is hidden), puts the joints where Pinocchio does at the requested time, and
switches optima; ``ikopt view`` prints or opens it and rejects folders that are not results."""

from __future__ import annotations

import base64
import json
import re
import shutil
import time

import numpy as np
import pinocchio as pin
import pytest

from ikopt.cli import main
from ikopt.model import load_builtin
from ikopt.report import view
from ikopt.results.folder import load_result_folder
from tests.browser import Chromium, file_url, find_chromium

CHROMIUM = find_chromium()
needs_chromium = pytest.mark.skipif(
    CHROMIUM is None,
    reason="chromium is not installed (apt-get install -y chromium; .ci/run installs it)",
)
WIDTH, HEIGHT = 800, 600
T_SHOT = 0.5  # [s] a node time of the 16-interval grids of the fixtures


@pytest.fixture(scope="module")
def browser():
    if CHROMIUM is None:
        pytest.skip("chromium is not installed")
    with Chromium(CHROMIUM, WIDTH, HEIGHT) as b:
        yield b


#: The page's script has run to its end (it defines the selector's handle last but one).
READY = "typeof viewer !== 'undefined' && typeof ikoptChoice !== 'undefined'"


def load(browser, page, fragment: str = "", screenshot: bool = True):
    return browser.load(file_url(page, fragment, tag=str(time.monotonic_ns())), READY,
                        screenshot=screenshot)  # fmt: skip


def pixels(png: bytes) -> np.ndarray:
    import io

    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=float)


def evaluate(browser, expression: str):
    answer = browser.send("Runtime.evaluate", {"expression": expression, "returnByValue": True})
    assert "exceptionDetails" not in answer, answer
    return answer["result"].get("value")


# -- the file ----------------------------------------------------------------------------------


@pytest.mark.parametrize("which", ["panda_result", "planar_result"])
def test_run_writes_a_self_contained_view(request, which):
    """`ikopt run` writes view.html: one page with meshcat inlined, no external resource; the
    geometry once (a set_object per part), then one animation per optimum, each only moving
    the joint nodes and the reference marker."""
    import umsgpack

    folder = request.getfixturevalue(which)
    text = (folder / view.VIEW_FILE).read_text(encoding="utf-8")
    assert text.startswith("<!DOCTYPE html>")
    assert "MeshCat" in text
    assert not re.search(r"<script[^>]+src=|<link[^>]+href=|\bhttps?://[^\s\"']+\.(js|css)", text)
    loaded = load_result_folder(folder)
    optima = len(loaded.trajectories)
    assert optima >= 2
    assert text.count("<option") == optima

    def commands(name):
        blobs = json.loads(re.search(rf"var {name} = (\[.*?\]);", text).group(1))
        return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]

    scene, animations = commands("ikoptScene"), commands("ikoptAnimations")
    robot_objects = [c for c in scene if c["type"] == "set_object" and "/robot/" in c["path"]]
    assert len(robot_objects) == len(view.robot_parts(loaded.problem.robot))
    assert [a["type"] for a in animations] == ["set_animation"] * optima
    for a in animations:
        paths = {clip["path"] for clip in a["animations"]}
        assert "/meshcat/reference/marker" in paths
        assert all(p.startswith("/meshcat/robot/") for p in paths - {"/meshcat/reference/marker"})


def test_panda_view_is_small_and_uses_meshes(panda_result):
    """The Panda's page holds its URDF meshes, simplified to the budget: under 2.5 MB."""
    size = (panda_result / view.VIEW_FILE).stat().st_size
    assert size < 2.5e6, size
    parts = view.robot_parts(load_builtin("panda"))
    faces = sum(len(p.obj.geometry.faces) for p in parts if hasattr(p.obj.geometry, "faces"))
    assert len(parts) >= 10 and 0 < faces <= view.MAX_TRIANGLES


def test_planar_arm_is_drawn_as_links_and_joints():
    """A built-in chain has no meshes: a box per link (3), a cylinder per revolute joint (3)."""
    parts = view.skeleton_parts(load_builtin("planar3r"))
    kinds = sorted(type(p.obj.geometry).__name__ for p in parts)
    assert kinds == ["Box"] * 3 + ["Cylinder"] * 3
    lengths = sorted(p.obj.geometry.lengths[0] for p in parts if hasattr(p.obj.geometry, "lengths"))
    assert lengths == pytest.approx([0.1375, 0.176, 0.176])


def test_simplify_keeps_the_shape_under_the_budget():
    """Vertex clustering: at most the budget of triangles, the bounding box nearly kept."""
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 120), np.linspace(0, np.pi, 60))
    points = np.column_stack([(np.cos(u) * np.sin(v)).ravel(), (np.sin(u) * np.sin(v)).ravel(),
                              np.cos(v).ravel()])  # fmt: skip
    faces = []
    for i in range(59):
        for j in range(119):
            a = i * 120 + j
            faces += [(a, a + 1, a + 120), (a + 1, a + 121, a + 120)]
    vertices, kept = view.simplify(points, np.array(faces), 2000)
    assert 200 < len(kept) <= 2000
    assert np.ptp(vertices, axis=0) == pytest.approx(np.ptp(points, axis=0), abs=0.1)


# -- in the browser ----------------------------------------------------------------------------


@needs_chromium
@pytest.mark.parametrize("which", ["panda_result", "planar_result"])
def test_page_loads_without_console_errors(browser, request, which):
    """Playing from the start: no console error, no uncaught exception, the animation runs."""
    page = request.getfixturevalue(which) / view.VIEW_FILE
    run = load(browser, page, screenshot=False)
    assert run.errors == []
    assert evaluate(browser, "viewer.animator.actions.length") > 0
    assert evaluate(browser, "viewer.animator.playing") is True


@needs_chromium
@pytest.mark.parametrize(("which", "share"), [("panda_result", 0.01), ("planar_result", 0.001)])
def test_screenshot_shows_the_arm(browser, request, tmp_path, which, share):
    """Paused at t = 0.5 s without the control panels, then again with the robot hidden: the
    arm's pixels differ from the empty scene over a region of the picture, not uniformly."""
    page = request.getfixturevalue(which) / view.VIEW_FILE
    shown = load(browser, page, f"t={T_SHOT}&controls=0")
    hidden = load(browser, page, f"t={T_SHOT}&controls=0&hide=robot")
    assert shown.errors == [] and hidden.errors == []
    (tmp_path / "shown.png").write_bytes(shown.png)
    a, b = pixels(shown.png), pixels(hidden.png)
    assert a.shape == (HEIGHT, WIDTH, 3)
    arm = np.abs(a - b).max(axis=2) > 40
    assert arm.mean() > share, f"only {arm.mean():.4%} of the pixels show the arm"
    rows, cols = np.nonzero(arm)
    box = a[rows.min() : rows.max() + 1, cols.min() : cols.max() + 1]
    assert box.std() > 10  # shading, not a flat fill
    assert a.std() > 5 and b.std() > 1  # neither picture is blank


@needs_chromium
def test_reference_path_is_drawn(browser, planar_result):
    """Hiding the reference path changes pixels too."""
    page = planar_result / view.VIEW_FILE
    shown = pixels(load(browser, page, f"t={T_SHOT}&controls=0&hide=robot").png)
    hidden = pixels(load(browser, page, f"t={T_SHOT}&controls=0&hide=robot,reference").png)
    assert (np.abs(shown - hidden).max(axis=2) > 40).sum() > 50


def _joint_poses(browser, names) -> np.ndarray:
    """The 4 x 4 poses of the page's joint nodes (relative to the robot node)."""
    nodes = ",".join(f"'{n}'" for n in names)
    expr = (
        f"JSON.stringify([{nodes}].map(function (n) {{"
        " var o = viewer.scene_tree.find(['meshcat', 'robot', n]).object;"
        " o.updateMatrix(); return Array.from(o.matrix.elements); }))"
    )
    return np.array(json.loads(evaluate(browser, expr))).reshape(-1, 4, 4).transpose(0, 2, 1)


@needs_chromium
def test_joints_follow_each_optimum(browser, panda_result):
    """At t = 0.5 s the page's joint frames have the poses Pinocchio gives for optimum 1 (chosen
    in the URL) and, after the selector switches, for the optimum most different from it
    (float32 precision)."""
    loaded = load_result_folder(panda_result)
    robot = loaded.problem.robot
    names = robot.joint_names
    node = int(np.argmin(np.abs(loaded.trajectories[0].t - T_SHOT)))

    def expected(k):
        pin.forwardKinematics(robot.model, robot.data, loaded.trajectories[k].q[node])
        return np.array([robot.data.oMi[j].homogeneous for j in range(1, robot.model.njoints)])

    other = max(range(1, len(loaded.trajectories)),
                key=lambda k: np.abs(expected(k) - expected(0)).max())  # fmt: skip
    assert np.abs(expected(other) - expected(0)).max() > 1e-2  # the optima really differ there
    run = load(browser, panda_result / view.VIEW_FILE, f"optimum=1&t={T_SHOT}", screenshot=False)
    assert run.errors == []
    np.testing.assert_allclose(_joint_poses(browser, names), expected(0), atol=1e-5)
    evaluate(browser, f"ikoptChoice.value = '{other}';"
                      "ikoptChoice.dispatchEvent(new Event('change'));"
                      f"viewer.animator.pause(); viewer.animator.seek({T_SHOT}); 0")  # fmt: skip
    np.testing.assert_allclose(_joint_poses(browser, names), expected(other), atol=1e-5)


# -- ikopt view --------------------------------------------------------------------------------


def test_view_no_open_prints_the_page(panda_result, capsys, monkeypatch):
    """`ikopt view DIR --no-open` prints the page's absolute path and opens nothing."""
    opened = []
    monkeypatch.setattr("webbrowser.open", lambda url, *a, **k: opened.append(url))
    assert main(["view", str(panda_result), "--no-open"]) == 0
    assert capsys.readouterr().out.strip() == str((panda_result / view.VIEW_FILE).resolve())
    assert opened == []


def test_view_opens_the_browser(planar_result, capsys, monkeypatch):
    """Without --no-open the page's file URL goes to the webbrowser module."""
    opened = []
    monkeypatch.setattr("webbrowser.open", lambda url, *a, **k: opened.append(url))
    assert main(["view", str(planar_result)]) == 0
    assert opened == [(planar_result / view.VIEW_FILE).resolve().as_uri()]


def test_view_rebuilds_a_missing_page(planar_result, tmp_path, capsys):
    """A result folder without view.html (written with --no-view) gets one built on demand."""
    copy = tmp_path / "copy"
    shutil.copytree(planar_result, copy)
    (copy / view.VIEW_FILE).unlink()
    assert main(["view", str(copy), "--no-open"]) == 0
    assert (copy / view.VIEW_FILE).stat().st_size > 500_000


@pytest.mark.parametrize("case", ["empty", "missing", "no_trajectory"])
def test_view_bad_folder_exits_2_with_one_line(tmp_path, planar_result, capsys, case):
    """Not a result folder, no such folder, or a result.json without trajectories: exit 2 and
    one line naming the folder or file."""
    folder = tmp_path / "x"
    if case == "empty":
        folder.mkdir()
    elif case == "no_trajectory":
        folder.mkdir()
        shutil.copy(planar_result / "result.json", folder)
    assert main(["view", str(folder), "--no-open"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("ikopt: error: ") and str(folder) in err[0]
    assert not (folder / view.VIEW_FILE).exists()


def test_run_no_view_skips_the_page(tmp_path):
    """`ikopt run --no-view` writes no view.html (the rest as usual)."""
    from tests.test_cli import replay_config

    out = tmp_path / "res"
    assert main(["run", str(replay_config(tmp_path)), "--out", str(out), "--no-view"]) == 0
    assert (out / "result.json").is_file() and not (out / view.VIEW_FILE).exists()


# -- obstacles ----------------------------------------------------------------------------------
def _scene_problem(obstacle):
    """A stand-in problem whose one constraint carries a scene holding ``obstacle``."""
    from types import SimpleNamespace

    scene = SimpleNamespace(obstacles=(obstacle,))
    return SimpleNamespace(constraints=(SimpleNamespace(scene=scene),))


@pytest.mark.parametrize("normal", [(0, 0, 1), (1, 1, 0), (0, 0, -1)])
def test_half_space_slab_has_its_top_face_on_the_plane(normal):
    """The slab's z axis is the plane's normal and its top face centre satisfies n . x = offset."""
    from ikopt.scene import HalfSpace

    ob = HalfSpace(normal, 0.3)
    (part,) = view.obstacle_parts(_scene_problem(ob))
    top = part.placement @ np.array([0, 0, view.HALF_SPACE_THICKNESS / 2, 1])
    np.testing.assert_allclose(part.placement[:3, 2], ob.normal, atol=1e-12)
    assert ob.normal @ top[:3] == pytest.approx(0.3, abs=1e-12)
    R = part.placement[:3, :3]
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)


def test_capsule_is_a_cylinder_between_its_end_spheres():
    """The cylinder (meshcat: along y) runs from a to b; the two spheres sit at a and b."""
    from ikopt.scene import Capsule

    ob = Capsule([0.1, 0.2, 0.3], [0.4, -0.2, 0.5], 0.05)
    cyl, end_a, end_b = view.obstacle_parts(_scene_problem(ob))
    half = np.linalg.norm(ob.b - ob.a) / 2
    np.testing.assert_allclose((cyl.placement @ [0, -half, 0, 1])[:3], ob.a, atol=1e-12)
    np.testing.assert_allclose((cyl.placement @ [0, half, 0, 1])[:3], ob.b, atol=1e-12)
    np.testing.assert_allclose(end_a.placement[:3, 3], ob.a, atol=1e-12)
    np.testing.assert_allclose(end_b.placement[:3, 3], ob.b, atol=1e-12)


def test_box_is_placed_at_its_centre_and_rotation():
    from ikopt.scene import Box

    R = pin.rpy.rpyToMatrix(0.1, -0.2, 0.3)
    ob = Box([0.5, 0.0, 0.2], [0.1, 0.2, 0.3], rotation=R)
    (part,) = view.obstacle_parts(_scene_problem(ob))
    np.testing.assert_allclose(part.placement[:3, :3], R, atol=1e-12)
    np.testing.assert_allclose(part.placement[:3, 3], ob.centre, atol=1e-12)
