"""Property-based fuzzing of the MCube loader (issue 16 item 7): mutations of a well-formed push
directory, made in a temporary folder (array types, lengths, shapes, values, missing and extra
arrays, truncated and flipped bytes, the file replaced by something else; ``shapes.json`` values,
encodings, truncation, duplicates) either load or raise one short InputError line, in-process."""

import json
import tempfile
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from drake_push.core.errors import InputError
from drake_push.validation.mcube import load
from tests.scenario.test_fuzz_loaders import WEIRD, _paths, _set
from tests.validation.test_mcube_hardening import SHAPES, _arrays, _dir

FUZZ = settings(max_examples=60, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
NAMES = sorted(_arrays())

#: Replacement arrays: other dtypes, shapes and values, including what no loader should accept.
ARRAYS = st.one_of(
    st.sampled_from([np.zeros((4, 3)), np.zeros((4, 2)), np.zeros(4), np.zeros((0, 3)), np.zeros((4, 3, 1)),
                     np.zeros((5, 3)), np.full((4, 3), np.nan), np.full((4, 3), np.inf),
                     np.full((4, 3), 1e308),
                     np.zeros((4, 3), complex), np.zeros((4, 3), bool), np.full((4, 3), "x"),
                     np.float64(0.25), np.float64(-1.0), np.float64(np.nan), np.int64(-5), np.int64(2**62),
                     np.str_("el"), np.str_("é" * 300), np.array(["a", "b"]), np.zeros((2**10, 3)),
                     np.zeros((4, 3), np.float16), np.zeros((4, 3), np.int8)]),
    st.integers(-(2**63), 2**63 - 1).map(np.int64),
    st.floats().map(np.float64),
)


def mutate_bytes(data, blob: bytes, kind: str) -> bytes:
    """``blob`` truncated, with 1 to 8 bytes flipped, or replaced by other bytes (``kind``)."""
    if kind == "truncate":
        return blob[: data.draw(st.integers(0, len(blob) - 1))]
    if kind == "flip":
        out = bytearray(blob)
        for _ in range(data.draw(st.integers(1, 8))):
            out[data.draw(st.integers(0, len(out) - 1))] ^= data.draw(st.integers(1, 255))
        return bytes(out)
    return data.draw(st.binary(max_size=2048))


def _loads_or_one_line(directory: Path) -> None:
    try:
        load(directory)
    except InputError as exc:
        message = str(exc)
        assert "\n" not in message and len(message) < 400, message


@FUZZ
@given(data=st.data())
def test_record_array_mutations(data):
    arrays = _arrays()
    for _ in range(data.draw(st.integers(1, 3))):
        name = data.draw(st.sampled_from(NAMES))
        kind = data.draw(st.sampled_from(["replace", "delete", "extra"]))
        if kind == "replace":
            arrays[name] = data.draw(ARRAYS)
        elif kind == "delete":
            arrays.pop(name, None)
        else:
            arrays[f"{name}_extra"] = data.draw(ARRAYS)
    with tempfile.TemporaryDirectory() as tmp:
        _loads_or_one_line(_dir(Path(tmp), arrays)[0])


@FUZZ
@given(data=st.data())
def test_record_file_mutations(data):
    with tempfile.TemporaryDirectory() as tmp:
        directory, record = _dir(Path(tmp))
        blob = record.read_bytes()
        kind = data.draw(st.sampled_from(["truncate", "flip", "random", "empty", "directory", "npy",
                                          "second"]))
        if kind in ("truncate", "flip", "random"):
            record.write_bytes(mutate_bytes(data, blob, kind))
        elif kind == "empty":
            record.write_bytes(b"")
        elif kind == "directory":
            record.unlink()
            record.mkdir()
            (record / "x.npz").write_bytes(blob)
        elif kind == "npy":
            with open(record, "wb") as f:
                np.save(f, data.draw(ARRAYS))
        else:  # a second, mutated group beside the good one
            arrays = _arrays()
            arrays[data.draw(st.sampled_from(NAMES))] = data.draw(ARRAYS)
            np.savez(record.with_name("lab_tri_v20.npz"), **arrays)
        _loads_or_one_line(directory)


@FUZZ
@given(data=st.data())
def test_shapes_json_mutations(data):
    kind = data.draw(st.sampled_from(["value", "truncate", "encoding", "duplicate", "nest"]))
    text = json.dumps(SHAPES)
    if kind == "value":
        raw = json.loads(text)
        raw = _set(raw, data.draw(st.sampled_from(list(_paths(raw)))), data.draw(WEIRD))
        blob = json.dumps(raw, allow_nan=True).encode()
    elif kind == "truncate":
        blob = text.encode()[: data.draw(st.integers(0, len(text) - 1))]
    elif kind == "encoding":
        blob = text.encode(data.draw(st.sampled_from(["utf-16", "utf-32", "utf-8-sig"])))
    elif kind == "duplicate":
        blob = text.replace('"pusher":', '"shapes": [], "pusher":', 1).encode()
    else:
        depth = data.draw(st.integers(1, 5000))
        blob = text.replace('"pusher":', '"deep": ' + "[" * depth + "]" * depth + ', "pusher":', 1).encode()
    with tempfile.TemporaryDirectory() as tmp:
        _loads_or_one_line(_dir(Path(tmp), shapes=blob)[0])
