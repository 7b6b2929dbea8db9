"""Search-problem files (JSON) as an attacker or a careless user writes them (issue 16)."""

import json

import pytest

import drake_push.planning.search.problem as problem_module
from drake_push.core.errors import InputError
from drake_push.core.inputs import MAX_FILE_BYTES
from drake_push.planning.search.astar import MAX_OBJECTS, AStarLimits, astar
from drake_push.planning.search.problem import MAX_TIME, SearchProblem
from drake_push.planning.search.problem_file import load_problem

GOOD = {"objects": {"A": {"time": 2.0, "blocked_by": ["B"]}, "B": {"time": 1.0}},
        "volumes": [{"occluders": ["A", "B"], "volume": 0.5}, {"occluders": ["B"], "volume": 0.2}]}


def error_of(tmp_path, text: str | bytes) -> str:
    path = tmp_path / "p.json"
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    with pytest.raises(InputError) as info:
        load_problem(path)
    message = str(info.value)
    assert message.startswith(str(path))
    assert "\n" not in message and len(message) < 300, message
    return message


@pytest.mark.parametrize(("text", "expected"), [
    ("", "invalid JSON at line 1 column 1"),
    ("null", "top level must be a JSON object"),
    ("[1, 2]", "top level must be a JSON object"),
    ('"root:x:0:0:root:/root:/bin/bash"', "top level must be a JSON object"),
    ('{"objects": {"A": {"time": 1}}, "objects": {}, "volumes": []}', "duplicate key 'objects'"),
    ('{"objects": {"A": {"time": 1, "time": 2}}, "volumes": []}', "duplicate key 'time'"),
    ('{"objects": {"A": {"time": NaN}}, "volumes": []}', "NaN is not a JSON number"),
    ('{"objects": {"A": {"time": Infinity}}, "volumes": []}', "Infinity is not a JSON number"),
    ('{"objects": {"A": {"time": 1e400}}, "volumes": []}', "objects.A.time must be finite, got inf"),
    ('{"objects": {"A": {"time": ' + "9" * 400 + '}}, "volumes": []}', "integer of 400 digits is too large"),
    ('{"a": ' + "[" * 10_000 + "]" * 10_000 + "}", "nested 10001 levels deep (at most 32)"),
    ('{"objects": {"A": {"time": 1e7}}, "volumes": [{"occluders": ["A"], "volume": 1}]}',
     "objects.A.time must be in (0, 86400] s, got 10000000.0"),
    (json.dumps({"objects": {"A": {"time": 1}, "B": {"time": 1}},
                 "volumes": [{"occluders": ["A"], "volume": 1e308}, {"occluders": ["B"], "volume": 1e308}]}),
     "the volumes sum to more than a float holds"),
    (json.dumps({"objects": {"A": {"time": 1}},
                 "volumes": [{"occluders": ["A"], "volume": 1e308}, {"occluders": ["A"], "volume": 1e308}]}),
     "volumes[1].volume: the volumes sum to more than a float holds"),
    (json.dumps({"objects": {"x" * 5000: {"time": "slow"}}, "volumes": []}), "objects.'xxxx"),
    (json.dumps({"objects": {"A": {"time": "x" * 5000}}, "volumes": []}), "must be a number, got 'xxx"),
    (json.dumps({"objects": {"A": {"time": 1, "blocked_by": ["y" * 5000]}}, "volumes": []}),
     "names unknown object 'yyy"),
])
def test_malformed_problem_files_are_one_short_line(tmp_path, text, expected):
    assert expected in error_of(tmp_path, text)


def test_files_are_read_as_bounded_utf8(tmp_path):
    assert "not UTF-8 text (byte 0xff at offset 0)" in error_of(tmp_path, b"\xff{}")
    assert "problem file too large" in error_of(tmp_path, b" " * (MAX_FILE_BYTES + 1))
    with pytest.raises(InputError, match=r"cannot read problem \(a directory\)"):
        load_problem(tmp_path)
    path = tmp_path / "ok.json"
    path.write_text(json.dumps(GOOD))
    assert load_problem(path).names == ("A", "B")


def test_the_occluder_table_is_bounded(monkeypatch):
    monkeypatch.setattr(problem_module, "MAX_OCCLUDER_CELLS", 100)
    objects = {f"o{i}": (1.0, []) for i in range(20)}
    with pytest.raises(InputError, match="10 distinct occluder sets x 20 objects is more than 100 cells"):
        SearchProblem.build(objects, [([f"o{i}"], 1.0) for i in range(10)])
    assert SearchProblem.build(objects, [([f"o{i}"], 1.0) for i in range(5)]).n == 20


def test_description_must_be_a_string(tmp_path):
    assert "'description' must be a string" in error_of(tmp_path, json.dumps({**GOOD, "description": [1]}))


def test_times_at_the_bound_are_accepted():
    p = SearchProblem.build({"A": (MAX_TIME, [])}, [(["A"], 1.0)])
    assert p.times[0] == MAX_TIME


def test_astar_never_builds_states_past_int64():
    n = MAX_OBJECTS + 2
    problem = SearchProblem.build({f"o{i}": (1.0, []) for i in range(n)},
                                  [([f"o{i}"], 1.0) for i in range(n)])
    result = astar(problem, AStarLimits(max_objects=1000))
    assert result.order is None and f"max_objects={MAX_OBJECTS}" in result.failure
