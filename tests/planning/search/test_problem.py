"""Search problems: expected time (eq. 5.1), batching, merging, and problem-file validation."""

import itertools

import numpy as np
import pytest

from drake_push.core.errors import InputError
from drake_push.planning.search.problem import SearchProblem, expected_time, expected_times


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
    ({"objects": {"A": {"time": -1}}, "volumes": [{"occluders": ["A"], "volume": 1}]},
     r"time must be in \(0, 86400\] s"),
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
