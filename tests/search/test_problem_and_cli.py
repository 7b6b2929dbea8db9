"""Validation of the abstract problem, eq. 5.1, and ``drake-push search solve``."""

import itertools
import json

import numpy as np
import pytest

from drake_push import DIAGRAMS_DIR
from drake_push.cli import main
from drake_push.core.errors import InputError
from drake_push.planning.search.problem import SearchProblem, expected_time, expected_times

FIG5_4 = DIAGRAMS_DIR / "search" / "fig5_4_accessibility.json"


def test_eq_5_1_by_hand():
    # A (T=2) hides 0.25, B (T=1) and A jointly hide 0.75
    p = SearchProblem.build({"A": (2.0, []), "B": (1.0, [])},
                            [(["A"], 0.25), (["A", "B"], 0.75)])
    # A then B: 0.25 found at t=2, 0.75 at t=3
    assert expected_time(p, ["A", "B"]) == pytest.approx(0.25 * 2 + 0.75 * 3)
    # B then A: everything at t=3
    assert expected_time(p, ["B", "A"]) == pytest.approx(3.0)


def test_batch_equals_single():
    rng = np.random.default_rng(0)
    names = list("ABCDE")
    p = SearchProblem.build({n: (float(rng.uniform(1, 3)), []) for n in names},
                            [(list(rng.choice(names, 2, replace=False)), float(rng.uniform()))
                             for _ in range(6)])
    orders = np.array(list(itertools.permutations(range(5))))
    batch = expected_times(p, orders, chunk=17)
    assert batch == pytest.approx([expected_time(p, o) for o in orders])


def test_identical_occluder_sets_merge():
    p = SearchProblem.build({"A": (1.0, []), "B": (1.0, [])},
                            [(["A", "B"], 0.5), (["B", "A"], 0.25), (["A"], 0.0)])
    assert p.volumes.tolist() == [0.75]
    assert SearchProblem.from_dict(p.to_dict()).volumes.tolist() == [0.75]


BAD = [
    ({"objects": {"A": {"time": 1, "blocked_by": ["Z"]}}, "volumes": [{"occluders": ["A"], "volume": 1}]},
     "unknown object 'Z'"),
    ({"objects": {"A": {"time": 1}}, "volumes": [{"occluders": ["Q"], "volume": 1}]},
     "unknown object 'Q'"),
    ({"objects": {"A": {"time": 1, "blocked_by": ["B"]}, "B": {"time": 1, "blocked_by": ["A"]}},
      "volumes": [{"occluders": ["A"], "volume": 1}]}, "cycle: A -> B -> A"),
    ({"objects": {"A": {"time": -1}}, "volumes": [{"occluders": ["A"], "volume": 1}]}, "time must be > 0"),
    ({"objects": {"A": {"time": 1}}, "volumes": [{"occluders": ["A"], "volume": -0.5}]},
     "volume must be >= 0"),
    ({"objects": {"A": {"time": 1}}, "volumes": []}, "no occluded volume"),
    ({"objects": {"A": {"time": 1}}, "volumes": [{"occluders": ["A"], "volume": 0}]}, "no occluded volume"),
    ({"objects": {"A": {"time": 1}}, "volumes": [{"occluders": [], "volume": 1}]}, "no occluders"),
    ({"objects": {"A": {"time": "x"}}, "volumes": [{"occluders": ["A"], "volume": 1}]}, "must be a number"),
    ({"objects": {"A": {"tme": 1}}, "volumes": [{"occluders": ["A"], "volume": 1}]}, "unknown key 'tme'"),
    ({"objects": {}, "volumes": []}, "non-empty"),
    ([1, 2], "top level"),
]


@pytest.mark.parametrize(("data", "message"), BAD)
def test_bad_problems_are_input_errors(data, message):
    with pytest.raises(InputError, match=message):
        SearchProblem.from_dict(data)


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
