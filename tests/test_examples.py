"""Every script in examples/ runs and gives a sane answer (each one behaviour of the API), from
a folder that is not the clone (an installed package's user copies one out and runs it there)."""

from __future__ import annotations

import json
import runpy
from pathlib import Path

import numpy as np
import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.fixture(autouse=True)
def elsewhere(tmp_path, monkeypatch):
    """Every example runs from an empty folder outside the clone."""
    work = tmp_path / "elsewhere"
    work.mkdir()
    monkeypatch.chdir(work)


def run(name: str, *args):
    module = runpy.run_path(str(EXAMPLES / f"{name}.py"), run_name="example")
    return module["main"](*args)


def test_every_example_has_a_test():
    tested = {
        "planar_ibgkp", "planar_local", "planar_pmke", "planar_variational", "planar_replay",
        "planar_pareto", "planar_campaign", "planar_workspace", "panda_ibgkp", "panda_local",
        "custom_cost", "ur5_torch", "planar_electrical", "planar_free_timing",
        "panda_free_timing",
        "planar_minimum_time",
    }  # fmt: skip
    assert {p.stem for p in EXAMPLES.glob("*.py")} == tested


def test_no_example_reads_files_beside_the_clone():
    """The examples name the shipped problems and configs (built-in names), never a path of
    the clone: a copy run in any folder finds them."""
    for path in EXAMPLES.glob("*.py"):
        text = path.read_text(encoding="utf-8")
        assert "__file__" not in text and "../" not in text and "parents[" not in text, path.name


def test_planar_ibgkp_finds_and_saves_the_validation_optima(tmp_path):
    result = run("planar_ibgkp", str(tmp_path / "out"))
    assert result.success
    objectives = [s.objective for s in result.solutions]
    assert objectives == sorted(objectives) and len(objectives) >= 3
    # the validation line's best optimum at dt = 0.02 s (REPRODUCTION.md: 0.03841 at 0.01 s)
    assert objectives[0] == pytest.approx(0.0385, rel=0.01)
    assert {p.name for p in (tmp_path / "out").iterdir()} >= {"result.json", "optima.npz"}


def test_planar_local_methods_all_run():
    energies = run("planar_local")
    assert set(energies) == {"lsv", "lmke", "lse"}
    assert all(np.isfinite(e) and e > 0 for e in energies.values())


def test_planar_pmke_runs_beside_lsv():
    energies = run("planar_pmke")
    assert set(energies) == {"lsv", "pmke"}
    assert all(np.isfinite(e) and e > 0 for e in energies.values())


def test_planar_variational_finds_the_five_minima():
    result = run("planar_variational")
    minima = [o["objective"] for o in result.details["optima"] if o["minimum"]]
    # REPRODUCTION.md: 0.038334, 0.039832, 0.042347, 0.049516, 0.053618 J s
    assert np.allclose(minima, [0.038334, 0.039832, 0.042347, 0.049516, 0.053618], atol=2e-6)


def test_planar_replay_reproduces_the_saved_trajectory(tmp_path):
    result = run("planar_replay", str(tmp_path))
    assert result.success
    assert result.evaluation.tracking_error.max() < 1e-3


def test_planar_pareto_front_is_nondominated():
    front = run("planar_pareto")
    F = np.array([p.f for p in front.front])
    assert len(F) >= 2
    order = np.argsort(F[:, 0])
    assert np.all(np.diff(F[order, 1]) <= 1e-9)  # more KE buys less torque along the front


def test_planar_campaign_records_every_method_and_line():
    result = run("planar_campaign")
    assert {r.method for r in result.records} == {"lsv", "pmke"}
    assert len(result.records) == 6
    assert all(r.kinetic_energy_integral > 0 for r in result.records)


def test_planar_workspace_runs_both_methods():
    result = run("planar_workspace")
    assert [w.method for w in result.workspaces] == ["lsv", "lmke"]
    assert all(len(w.lines) == 8 for w in result.workspaces)


def test_panda_ibgkp_tracks_the_line():
    result = run("panda_ibgkp")
    assert result.success
    assert result.evaluation.tracking_error.max() < 1e-8


def test_panda_local_tracks_the_line_and_reports_its_limits():
    results = run("panda_local")
    assert results["lsv"].success
    for r in results.values():
        assert r.evaluation.tracking_error.max() < 1e-3
        # success exactly when every declared limit holds (1e-6), else the limit is named
        worst = max(r.evaluation.violations.values(), default=0.0)
        assert r.success == (worst <= 1e-6)
        if not r.success:
            assert max(r.evaluation.violations, key=r.evaluation.violations.get) in r.message


def test_custom_cost_and_constraint_reach_the_planner():
    result = run("custom_cost")
    assert result.success
    ev = result.evaluation
    assert set(ev.cost_integrals) == {"kinetic_energy", "squared_acceleration"}
    assert ev.violations["joint_speed_norm"] <= 1e-6
    peak = np.sqrt(np.max(np.sum(result.trajectory.qd**2, axis=1)))
    assert peak == pytest.approx(4.2, abs=1e-6)  # the bound is active


def test_ur5_torch_tracks_position_and_axis():
    result = run("ur5_torch")
    s = result.evaluation.summary()
    assert result.success
    assert s["max_tracking_error_m"] < 1e-3 and s["max_tracking_error_orientation_rad"] < 1e-3


def test_planar_electrical_plan_draws_fewer_joules_within_the_current_limit(tmp_path):
    """The min-E plan draws less electrical energy than the min-KE plan (the exact evaluation),
    both keep the 0.35 A current limit to 1e-6, and each result is saved."""
    plans = run("planar_electrical", str(tmp_path))
    energy = {k: r.evaluation.summary()["electrical"]["electrical_energy_J"]
              for k, r in plans.items()}  # fmt: skip
    assert energy["electrical_energy"] < 0.9 * energy["kinetic_energy"]
    for name, result in plans.items():
        assert result.success
        assert result.evaluation.violations["motor_current"] <= 1e-6
        assert (tmp_path / name / "result.json").is_file()


def test_planar_free_timing_lowers_the_energy_and_saves_the_timing(tmp_path):
    """Free timing (duration fixed) at most the smooth profile's optimum, by more than 10 % on
    the validation line; the saved folder carries s."""
    result = run("planar_free_timing", str(tmp_path / "out"))
    assert result.success
    timing = result.details["timing"]
    assert result.evaluation.objective < 0.9 * timing["fixed_law_objective"]
    assert max(abs(a) for a in timing["acceleration"][1:]) <= 5.0 + 1e-8  # [m/s^2] the bound
    saved = np.load(tmp_path / "out" / "trajectory.npz")
    np.testing.assert_allclose(saved["s"], timing["s"], atol=0)


@pytest.mark.slow  # cold, it compiles the Panda's node functions at 0.6 s (20-100 s here)
def test_panda_free_timing_at_a_cycle_time_keeps_the_limits(tmp_path):
    """The Panda pose line in 0.6 s with free timing: at most the smooth profile's optimum at
    the same T, every node on the line to 1e-8, s monotone from 0 to 0.3 m, the limits kept to
    1e-6; the saved folder's result.json carries the timing."""
    result = run("panda_free_timing", str(tmp_path / "out"))
    assert result.success
    timing = result.evaluation.summary()["timing"]
    assert timing["duration_s"] == pytest.approx(0.6, abs=1e-12)
    assert result.evaluation.objective <= result.details["timing"]["fixed_law_objective"] + 1e-9
    assert result.evaluation.tracking_error.max() <= 1e-8
    s = np.array(timing["s"])
    assert np.min(np.diff(s)) >= -1e-12 and s[-1] == pytest.approx(0.3, abs=1e-12)
    assert result.evaluation.summary()["max_limit_violation"] <= 1e-6
    saved = json.loads((tmp_path / "out" / "result.json").read_text())["metrics"]["timing"]
    assert saved["s"] == timing["s"] and saved["units"]["s"] == "m"


def test_planar_minimum_time_frees_the_redundancy_for_a_shorter_time():
    """The free-redundancy minimum time below the frozen one (by more than 10 % on the
    validation line's optimum), both within the velocity and torque limits to 1e-6."""
    out = run("planar_minimum_time")
    assert out["frozen"].converged and out["free"].converged
    assert out["free"].duration < 0.9 * out["frozen"].duration
    for res in out.values():
        assert max(res.evaluation.violations.values()) <= 1e-6
