"""``drake-push search solve`` and ``search scene``: JSON, tables, limits, bad input."""

import json

import pytest

from drake_push import DIAGRAMS_DIR
from drake_push.cli import main
from tests.planning.search.test_problem import BAD

FIG5_4 = DIAGRAMS_DIR / "search" / "fig5_4_accessibility.json"


def run_cli(capsys, *argv):
    code = main(["search", "solve", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_json_shape(capsys):
    code, out, _ = run_cli(capsys, str(FIG5_4), "--json", "--seed", "3")
    assert code == 0
    result = json.loads(out)
    assert set(result) == {"algorithms"}
    assert set(result["algorithms"]) == {"random", "greedy", "astar", "cc"}
    for plan in result["algorithms"].values():
        assert set(plan) == {"order", "expected_time", "planning_time_s"}
        assert sorted(plan["order"]) == ["A", "B", "C"]
    assert result["algorithms"]["astar"]["expected_time"] == pytest.approx(2.3)
    code, out, _ = run_cli(capsys, str(FIG5_4), "--algorithm", "greedy", "--json")
    assert list(json.loads(out)["algorithms"]) == ["greedy"]


def test_cli_table(capsys):
    code, out, _ = run_cli(capsys, str(FIG5_4))
    assert code == 0 and "astar" in out and "B C A" in out


def test_cli_astar_limit_reports_failure(capsys):
    code, out, _ = run_cli(capsys, str(FIG5_4), "--algorithm", "astar", "--max-objects", "2",
                           "--json")
    plan = json.loads(out)["algorithms"]["astar"]
    assert code == 0 and plan["order"] is None and "max_objects=2" in plan["failure"]


@pytest.mark.parametrize(("content", "message"), [
    (None, "no such file"),
    ("{not json", "invalid JSON at line 1"),
    (json.dumps(BAD[2][0]), "cycle"),
])
def test_cli_bad_input_one_line_exit_2(capsys, tmp_path, content, message):
    path = tmp_path / "p.json"
    if content is not None:
        path.write_text(content)
    code, out, err = run_cli(capsys, str(path))
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("drake-push: error:") and message in err


def test_cli_unknown_algorithm(capsys):
    code, _, err = run_cli(capsys, str(FIG5_4), "--algorithm", "dijkstra")
    assert code == 2 and err.count("\n") == 1 and "unknown algorithm 'dijkstra'" in err


def test_cli_scene_problem_and_run(capsys, tmp_path):
    scenario = DIAGRAMS_DIR / "search" / "table_search.yaml"
    out_problem = tmp_path / "p.json"
    code = main(["search", "scene", str(scenario), "--resolution", "0.04", "--run", "--json",
                 "--problem-out", str(out_problem)])
    out, _ = capsys.readouterr()
    assert code == 0
    result = json.loads(out)
    assert result["target"] == "shaker" and "shaker" not in result["problem"]["objects"]
    assert result["algorithms"]["cc"]["expected_time"] == pytest.approx(
        result["algorithms"]["astar"]["expected_time"])
    assert result["run"]["found"] and result["run"]["steps"]
    # the written problem is the input of 'search solve'
    assert main(["search", "solve", str(out_problem), "--algorithm", "astar", "--json"]) == 0
    solved = json.loads(capsys.readouterr()[0])["algorithms"]["astar"]
    assert solved["expected_time"] == pytest.approx(result["algorithms"]["astar"]["expected_time"])


def test_cli_scene_needs_a_camera(capsys, tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("name: s\nfurniture:\n  - {name: table, type: table, pose: {x: 0, y: 0}}\n"
                    "objects:\n  - {name: a, type: juice_bottle, pose: {x: 0, y: 0}}\n"
                    "task: {search_target: a}\n")
    assert main(["search", "scene", str(path)]) == 2
    assert "no camera" in capsys.readouterr().err


def test_cli_scene_html_runs_the_table_example(capsys, tmp_path):
    """The documented example executes in the diagram: the removed objects go to the side table,
    the hand reaching in over the table where the lane in front of its edge is out of reach."""
    scenario = DIAGRAMS_DIR / "search" / "table_search.yaml"
    html = tmp_path / "table_search.html"
    assert main(["search", "scene", str(scenario), "--algorithm", "cc", "--html", str(html), "--json"]) == 0
    demo = json.loads(capsys.readouterr().out)["demo"]
    assert demo["failure"] is None and demo["found"], demo
    assert {s["placement"] for s in demo["steps"]} == {"surface"}
    assert html.is_file() and html.stat().st_size > 0
