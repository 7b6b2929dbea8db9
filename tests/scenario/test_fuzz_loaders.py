"""Property-based fuzzing of the scenario and search-problem loaders (issue 16): mutations of
the shipped ``diagrams/*.yaml`` and ``diagrams/search/*.json`` (types, lengths, magnitudes,
encodings, nesting, duplicates) either load or raise InputError, never another exception, and
every error is one short line."""

import json
import math

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from drake_push import DIAGRAMS_DIR
from drake_push.core.errors import InputError
from drake_push.core.inputs import decode_utf8, loads_json_strict
from drake_push.planning.search.problem import SearchProblem
from drake_push.scenario.resolve import build_world
from drake_push.scenario.schema import _Tagged, _TaggedLoader, loads_scenario

SCENARIOS = sorted(DIAGRAMS_DIR.rglob("*.yaml"))
PROBLEMS = sorted((DIAGRAMS_DIR / "search").glob("*.json"))
FUZZ = settings(max_examples=50, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


class _Dumper(yaml.SafeDumper):
    """Writes the loader's :class:`_Tagged` values back as ``!Tag`` nodes."""


def _represent_tagged(dumper: yaml.SafeDumper, value: _Tagged) -> yaml.Node:
    tag = f"!{value.tag}"
    if isinstance(value.value, dict):
        return dumper.represent_mapping(tag, value.value)
    if isinstance(value.value, list):
        return dumper.represent_sequence(tag, value.value)
    return dumper.represent_scalar(tag, str(value.value))


_Dumper.add_representer(_Tagged, _represent_tagged)

#: Values that stress a loader: wrong types, magnitudes, lengths, nesting.
WEIRD = st.one_of(
    st.none(), st.booleans(),
    st.integers(min_value=-(10**30), max_value=10**30), st.sampled_from([10**400, -(10**400), 2**63, -1, 0]),
    st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([1e308, -1e308, 5e-324, 1e-12, 1e12]),
    st.text(max_size=30), st.sampled_from(["é" * 5, "\x00", "a" * 5000, "*a", "&a", "!Tag", "1.0e6"]),
    st.lists(st.floats(allow_nan=False, allow_infinity=False, width=32), max_size=9),
    st.recursive(st.integers(0, 3), lambda inner: st.lists(inner, max_size=2), max_leaves=60),
    st.dictionaries(st.text(max_size=8), st.integers(), max_size=3),
)


def _paths(value, prefix=()):
    """Every path (tuple of keys and indices) into nested dicts and lists, the root included."""
    yield prefix
    inner = value.value if isinstance(value, _Tagged) else value
    if isinstance(inner, dict):
        for k, v in inner.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(inner, list):
        for i, v in enumerate(inner):
            yield from _paths(v, (*prefix, i))


def _set(value, path, new):
    if not path:
        return new
    inner = value.value if isinstance(value, _Tagged) else value
    inner[path[0]] = _set(inner[path[0]], path[1:], new)
    return value


def _check_error(exc: InputError) -> None:
    message = str(exc)
    assert "\n" not in message, message
    assert len(message) < 400, message


def _load_scenario_text(text: str) -> None:
    try:
        build_world(loads_scenario(text, "fuzz.yaml"), "fuzz.yaml")
    except InputError as exc:
        _check_error(exc)


def _load_problem_text(text: str) -> None:
    try:
        SearchProblem.from_dict(loads_json_strict(text, "fuzz.json"), source="fuzz.json")
    except InputError as exc:
        _check_error(exc)


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.name)
@FUZZ
@given(data=st.data())
def test_scenario_value_mutations_load_or_raise_input_error(path, data):
    raw = yaml.load(path.read_text(), Loader=_TaggedLoader)
    where = data.draw(st.sampled_from(list(_paths(raw))))
    mutated = _set(raw, where, data.draw(WEIRD))
    _load_scenario_text(yaml.dump(mutated, Dumper=_Dumper, allow_unicode=True))


@pytest.mark.parametrize("path", SCENARIOS[:4], ids=lambda p: p.name)
@FUZZ
@given(data=st.data())
def test_scenario_text_mutations_load_or_raise_input_error(path, data):
    lines = path.read_bytes().splitlines(keepends=True)
    kind = data.draw(st.sampled_from(["duplicate", "delete", "bytes", "insert", "alias", "indent",
                                      "encoding"]))
    i = data.draw(st.integers(0, len(lines) - 1))
    if kind == "duplicate":  # duplicate keys, repeated list items
        lines.insert(i, lines[i])
    elif kind == "delete":
        del lines[i]
    elif kind == "bytes":
        j = data.draw(st.integers(0, max(0, len(lines[i]) - 1)))
        lines[i] = lines[i][:j] + data.draw(st.binary(min_size=1, max_size=4)) + lines[i][j + 1:]
    elif kind == "insert":
        lines.insert(i, data.draw(st.sampled_from([b"x: &a [1, 2]\n", b"y: *a\n", b"- [[[[[[\n", b"\t\n",
                                                   b"objects: null\n", b"? [a, b]\n: 1\n", b"%YAML 1.1\n"])))
    elif kind == "alias":
        lines[i] = lines[i].replace(b"0", b"*zero", 1)
    elif kind == "indent":
        lines[i] = b" " * data.draw(st.integers(1, 40)) + lines[i]
    blob = b"".join(lines)
    if kind == "encoding":
        blob = blob.decode().encode(data.draw(st.sampled_from(["utf-16", "utf-32", "latin-1", "utf-8-sig"])))
    try:
        text = decode_utf8(blob, "fuzz.yaml")
    except InputError as exc:
        _check_error(exc)
        return
    _load_scenario_text(text)


@pytest.mark.parametrize("path", PROBLEMS, ids=lambda p: p.name)
@FUZZ
@given(data=st.data())
def test_problem_value_mutations_load_or_raise_input_error(path, data):
    raw = json.loads(path.read_text())
    where = data.draw(st.sampled_from(list(_paths(raw))))
    new = data.draw(WEIRD)
    mutated = _set(raw, where, new)
    text = json.dumps(mutated, allow_nan=True)  # NaN / Infinity literals included
    _load_problem_text(text)


@pytest.mark.parametrize("path", PROBLEMS, ids=lambda p: p.name)
@FUZZ
@given(data=st.data())
def test_problem_text_mutations_load_or_raise_input_error(path, data):
    text = path.read_text()
    kind = data.draw(st.sampled_from(["cut", "bytes", "nest", "duplicate", "number"]))
    if kind == "cut":
        text = text[: data.draw(st.integers(0, len(text)))]
    elif kind == "bytes":
        blob = text.encode()
        j = data.draw(st.integers(0, len(blob) - 1))
        blob = blob[:j] + data.draw(st.binary(min_size=1, max_size=4)) + blob[j + 1:]
        try:
            text = decode_utf8(blob, "fuzz.json")
        except InputError as exc:
            _check_error(exc)
            return
    elif kind == "nest":
        depth = data.draw(st.integers(1, 3000))
        text = text.replace('"volumes":', '"volumes": ' + "[" * depth + "]" * depth + ', "v2":', 1)
    elif kind == "duplicate":
        text = text.replace('"objects": {', '"objects": {"A": {"time": 1}, "A": {"time": 2}, ', 1)
    else:
        number = data.draw(st.sampled_from(["1e400", "-0", "9" * 30, "NaN", "-Infinity", "1e-400", "0.0"]))
        text = text.replace('"time": ', f'"time": {number}, "x": ', 1)
    _load_problem_text(text)


def test_the_shipped_files_still_load():
    for path in SCENARIOS:
        assert build_world(loads_scenario(path.read_text(), path.name), path.name).objects
    for path in PROBLEMS:
        problem = SearchProblem.from_dict(loads_json_strict(path.read_text(), path.name), path.name)
        assert problem.n > 0 and math.isfinite(problem.total_volume)
