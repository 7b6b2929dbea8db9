"""``bench components``: CC's time on n independent objects and its growth exponent (issue 16)."""

import json

import numpy as np
import pytest

from drake_push.bench.search import HIDING_EVERY, components_growth, independent_problem
from drake_push.cli import main
from drake_push.planning.search.components import components_plan
from drake_push.planning.search.problem import expected_time


def test_independent_objects_are_each_a_component_in_smiths_order():
    p = independent_problem(40, seed=3)
    result = components_plan(p)
    assert result.component_sizes == [1] * 40
    hides = np.zeros(40)
    hides[::HIDING_EVERY] = p.volumes
    smith = np.argsort(-hides / p.times, kind="stable")  # optimal for independent objects
    assert expected_time(p, result.order) == pytest.approx(expected_time(p, smith), rel=1e-12)


def test_growth_reports_each_size_and_the_exponent(capsys):
    assert main(["bench", "components", "--sizes", "400", "200", "--seed", "1", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert [r["n"] for r in out["sizes"]] == [200, 400]
    assert [r["components"] for r in out["sizes"]] == [200, 400]
    b = out["sizes"][1]
    assert b["exponent_from_previous"] == pytest.approx(out["exponent"])
    assert out == {**out, "seed": 1} and np.isfinite(out["exponent"])
    direct = components_growth((200,), seed=1)
    assert direct["exponent"] is None and direct["sizes"][0]["expected_time"] == pytest.approx(
        out["sizes"][0]["expected_time"])
