"""``ikopt campaign`` (ikopt.studies.campaign, ikopt.report.campaign) end to end on a reduced
chapter-6 campaign: the files and rows it writes, its percentages and gaps recomputed from its own
per-record CSV, its records against single planner runs, and refused configs (exit 2, one line
naming file, key and value, nothing written)."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from ikopt.cli import main
from ikopt.config.loader import load_problem
from ikopt.files import MARKER
from ikopt.planners import make_planner
from ikopt.planners.local import LocalSettings, MethodKind

from .helpers import PROBLEMS

CHAPTER6 = PROBLEMS / "chapter6"
FILES = ("c4_line_7_8pi_010.yaml", "c2_line_7_8pi_010.yaml", "c4_circle_010.yaml")
METHODS = ("lsv", "lmke", "pmke")
LINES = {"c4_line_7_8pi_010", "c2_line_7_8pi_010"}
NAMES = {f.removesuffix(".yaml") for f in FILES}


def config(**changes) -> dict:
    """The reduced campaign: two 0.10 m lines and one 0.10 m circle, LSV, LMKE and PMKE, a
    small IBGKP global comparison and the feasibility check under the 100 W power rule."""
    cfg = {
        "problems": [str(CHAPTER6 / f) for f in FILES],
        "baseline": "lsv",
        "methods": {m: {"method": m} for m in METHODS},
        "global_optimum": {
            "first_dt": 0.1,
            "final_dt": 0.05,
            "initial_configurations": 4,
            "candidates": 16,
            "n_runs": 2,
            "max_optima": 2,
        },
        "feasibility": {"power_limit": 100.0},
        "processes": 1,
    }
    cfg.update(changes)
    return cfg


def write(path: Path, cfg: dict) -> Path:
    path.write_text(yaml.safe_dump(cfg, sort_keys=False), encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    """The campaign run once through the CLI: its output folder."""
    base = tmp_path_factory.mktemp("campaign")
    out = base / "out"
    assert main(["campaign", str(write(base / "campaign.yaml", config())), "--out", str(out)]) == 0
    return out


def read_csv(path: Path) -> list[dict]:
    with path.open(encoding="utf-8", newline="") as stream:
        return list(csv.DictReader(stream))


def records(out: Path) -> list[dict]:
    """records.csv with numbers parsed (empty cells -> None)."""
    rows = []
    for row in read_csv(out / "records.csv"):
        parsed = dict(row)
        for key in ("size", "kinetic_energy_integral", "global_objective", "gap"):
            parsed[key] = float(row[key]) if row[key] != "" else None
        parsed["singular"] = row["singular"] == "True"
        rows.append(parsed)
    return rows


def test_campaign_writes_every_output(campaign):
    """The output folder holds records.csv, tables.md, one table CSV per shape, campaign.json, a
    PNG figure and the task records (one per method, one global and one feasibility solve per
    task, and the manifest), and nothing half-written."""
    names = {p.name for p in campaign.iterdir()} - {MARKER}
    assert names == {"records.csv", "tables.md", "table_rectilinear.csv", "table_circular.csv",
                     "campaign.json", "campaign.png", "tasks"}  # fmt: skip
    tasks = sorted(p.name for p in (campaign / "tasks").iterdir())
    assert len(tasks) == len(METHODS) + 2 * len(FILES) + 1 and "manifest.json" in tasks
    assert (campaign / "campaign.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not [p for p in campaign.parent.iterdir() if p.name.startswith(".")]


def test_records_have_one_row_per_problem_and_method(campaign):
    """records.csv has one row per (problem, method), with the problem's shape and size [m]."""
    rows = records(campaign)
    names = [f.removesuffix(".yaml") for f in FILES]
    assert sorted((r["problem"], r["method"]) for r in rows) == sorted(
        (p, m) for p in names for m in METHODS
    )
    for r in rows:
        shape = "rectilinear" if r["problem"] in LINES else "circular"
        assert r["shape"] == shape and r["size"] == pytest.approx(0.10, abs=1e-12)


def test_tables_have_one_row_per_size(campaign):
    """Each table CSV has one row per size of its shape (0.10 m here) with mean, change and
    %-singular columns for every method; tables.md has Tables 6-3, 6-4, 6-5 and the gaps."""
    for shape in ("rectilinear", "circular"):
        table = read_csv(campaign / f"table_{shape}.csv")
        assert [float(r["size_m"]) for r in table] == [0.1]
        assert list(table[0]) == ["size_m"] + [
            f"{m}_{k}" for m in METHODS for k in ("mean", "change_pct", "singular_pct")
        ]
    md = (campaign / "tables.md").read_text(encoding="utf-8")
    for title in ("Table 6-3", "Table 6-4", "Table 6-5", "Gap to the global optimum"):
        assert title in md
    assert md.count("| 0.1 | ") == 2 and "| rectilinear |" in md and "| circular |" in md


def test_change_against_lsv_equals_records(campaign):
    """Each table's mean [J s] and % change against LSV equal those recomputed from records.csv
    (means over non-singular records; 1e-9 relative), and tables.md shows them to 2 decimals."""
    rows = records(campaign)
    md = (campaign / "tables.md").read_text(encoding="utf-8")
    for shape in ("rectilinear", "circular"):
        table = read_csv(campaign / f"table_{shape}.csv")[0]

        def mean(method, shape=shape):
            vals = [r["kinetic_energy_integral"] for r in rows
                    if r["shape"] == shape and r["method"] == method and not r["singular"]]  # fmt: skip
            return float(np.mean(vals))

        base = mean("lsv")
        for m in METHODS:
            assert float(table[f"{m}_mean"]) == pytest.approx(mean(m), rel=1e-9)
            change = 100 * (mean(m) / base - 1)
            assert float(table[f"{m}_change_pct"]) == pytest.approx(change, rel=1e-9, abs=1e-9)
            if m != "lsv":
                assert f"{mean(m):.4f} ({change:+.2f}%)" in md


def test_gap_equals_local_over_global_minus_one(campaign):
    """Every task's gap (lines and circles) is KE_local / KE_global - 1 from its record (1e-12),
    its global objective is the lower of campaign.json's two IBGKP objectives (unconstrained,
    and power-limited when feasible), and each JSON gap table's "all" is 100 x the mean of the
    method's gaps on that shape (1e-9 relative)."""
    rows = records(campaign)
    doc = json.loads((campaign / "campaign.json").read_text(encoding="utf-8"))
    assert set(doc["global"]) == NAMES
    for r in rows:
        feasible = doc["feasibility"][r["problem"]]
        best = min(doc["global"][r["problem"]]["objective"],
                   feasible["objective"] if feasible["feasible"] else np.inf)  # fmt: skip
        assert r["global_objective"] == pytest.approx(best, rel=1e-12)
        expected = r["kinetic_energy_integral"] / r["global_objective"] - 1
        assert r["gap"] == pytest.approx(expected, rel=1e-12, abs=1e-12)
    for key, shape, count in (("gaps", "rectilinear", 2), ("gaps_circular", "circular", 1)):
        for row in doc[key]:
            gaps = [r["gap"] for r in rows
                    if r["method"] == row["method"] and r["shape"] == shape]  # fmt: skip
            assert row["non_singular"] == len(gaps) == count
            assert row["all"] == pytest.approx(100 * np.mean(gaps), rel=1e-9)


def test_feasibility_keeps_the_power_rule(campaign):
    """Each task's feasibility record is an IBGKP solution under the 100 W rule: feasible on
    these 0.10 m tasks, its largest joint power within 100 W (1e-6), and every record of
    records.csv carries its task's verdict."""
    doc = json.loads((campaign / "campaign.json").read_text(encoding="utf-8"))
    assert set(doc["feasibility"]) == NAMES
    for f in doc["feasibility"].values():
        assert f["feasible"] and f["max_power_W"] <= 100.0 + 1e-6
    for row in read_csv(campaign / "records.csv"):
        assert row["feasible"] == str(doc["feasibility"][row["problem"]]["feasible"])


def test_power_limited_problem_bounds_the_engine_quantity():
    """The feasibility check's constraint bounds the quantity of the engine's power rule: on an
    LSV run, its values are the signed joint powers tau_i qd_i from the engine's own torques
    (M qdd + n, its logs; 1e-9 relative), and the rule fires on |tau_i qd_i| of the same."""
    from ikopt.evaluation import JointTrajectory, evaluate
    from ikopt.local import LSV, EngineSettings, run_batch
    from ikopt.studies.campaign import power_limited

    problem = load_problem(CHAPTER6 / FILES[0])
    run = run_batch(problem.robot, LSV(), [problem.task], problem.initial.configuration[None],
                    EngineSettings(indices=False))  # fmt: skip
    traj = JointTrajectory(run.t, run.q[0], run.qd[0], run.qdd[0])
    limited = power_limited(problem, 100.0)
    rule = limited.constraints[-1]
    assert rule.name == "joint_power" and np.all(rule.bounds()[1] == 100.0)
    values = rule.values(evaluate(limited, traj).series)
    engine = run.tau[0] * run.qd[0]
    assert np.abs(engine).max() > 0.01  # a moving arm, not a trivially equal zero
    np.testing.assert_allclose(values, engine, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("method", ["lsv", "pmke"])
def test_records_equal_single_planner_runs(campaign, method):
    """A method's batched campaign records equal the local planner's kinetic-energy integral on
    each problem alone (1e-9 relative)."""
    rows = {r["problem"]: r for r in records(campaign) if r["method"] == method}
    for f in FILES:
        res = make_planner("local", LocalSettings(method=MethodKind(method))).solve(
            load_problem(CHAPTER6 / f)
        )
        ke = rows[f.removesuffix(".yaml")]["kinetic_energy_integral"]
        assert ke == pytest.approx(res.evaluation.kinetic_energy_integral, rel=1e-9)


# -- refused configs ------------------------------------------------------------------------------
def bad(key: str):
    """Config changes making one entry wrong, and the (key, value) the message must name."""
    methods = {m: {"method": m} for m in METHODS}
    if key == "unknown setting":
        methods["pmke"]["horizn"] = 2
        return {"methods": methods}, ("methods.pmke.horizn", "2")
    if key == "unknown method":
        methods["pmke"]["method"] = "pmkx"
        return {"methods": methods}, ("methods.pmke.method", "pmkx")
    if key == "unknown baseline":
        return {"baseline": "lsx"}, ("baseline", "lsx")
    if key == "empty problems":
        return {"problems": []}, ("problems", "[]")
    if key == "bad value":
        methods["pmke"]["update_interval"] = -0.05
        return {"methods": methods}, ("methods.pmke.update_interval", "-0.05")
    if key == "feasibility key":
        return {"feasibility": {"power_limt": 100.0}}, ("feasibility.power_limt", "100")
    if key == "feasibility value":
        return {"feasibility": {"power_limit": -1.0}}, ("feasibility.power_limit", "-1")
    if key == "global levels":
        glob = {**config()["global_optimum"], "first_dt": 0.01}
        return {"global_optimum": glob}, ("global_optimum.first_dt", "0.01")
    raise ValueError(key)


@pytest.mark.parametrize(
    "key",
    [
        "unknown setting",
        "unknown method",
        "unknown baseline",
        "empty problems",
        "bad value",
        "global levels",
        "feasibility key",
        "feasibility value",
    ],
)
def test_bad_config_exits_2_and_writes_nothing(tmp_path, capsys, key):
    """A bad campaign config exits with status 2, prints one line naming the file, the key and the
    value, and writes no output folder."""
    changes, (name, value) = bad(key)
    path = write(tmp_path / "bad.yaml", config(**changes))
    out = tmp_path / "out"
    assert main(["campaign", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err
    assert str(path) in err and f"{name} = " in err and value in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.yaml"]
