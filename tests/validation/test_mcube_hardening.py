"""Malformed MCube directories (issue 16): each gives one InputError line naming the file and the
problem (exit 2 through the CLI) before any simulation. The directories are built here; none of
the shared data is copied."""

import json
from pathlib import Path

import numpy as np
import pytest

from drake_push.cli import main
from drake_push.core.errors import InputError
from drake_push.validation.mcube import load

N = 4


def _arrays(n: int = N) -> dict:
    rng = np.random.default_rng(0)
    return {"init_pose": rng.normal(size=(n, 3)), "final_pose": rng.normal(size=(n, 3)),
            "tip_start": rng.normal(size=(n, 2)), "tip_end": rng.normal(size=(n, 2)),
            "zhou_quadratic_final": rng.normal(size=(n, 3)), "zhou_poly4_final": rng.normal(size=(n, 3)),
            "mu_quadratic": np.float64(0.25), "mu_poly4": np.float64(0.25), "surface": np.str_("abs"),
            "shape": np.str_("el"), "speed_mm_s": np.int64(10)}


SHAPES = {"shapes": [{"id": "el", "kind": "ellipse", "semi_axes": [0.05, 0.035]},
                     {"id": "tri", "kind": "polygon", "vertices": [[0, 0], [0.05, 0], [0, 0.05]]}],
          "pusher": {"radius_m": 0.00475}}


def _dir(tmp_path: Path, arrays: dict | None = None, shapes=SHAPES) -> tuple[Path, Path]:
    (tmp_path / "records").mkdir()
    if isinstance(shapes, bytes):
        (tmp_path / "shapes.json").write_bytes(shapes)
    else:
        (tmp_path / "shapes.json").write_text(json.dumps(shapes) if not isinstance(shapes, str) else shapes)
    record = tmp_path / "records" / "abs_el_v10.npz"
    np.savez(record, **(_arrays() if arrays is None else arrays))
    return tmp_path, record


def _refused(directory: Path, *words: str) -> str:
    with pytest.raises(InputError) as info:
        load(directory)
    message = str(info.value)
    assert "\n" not in message and len(message) < 300, message
    for w in words:
        assert w in message, message
    return message


def test_the_well_formed_directory_loads(tmp_path):
    shapes, groups = load(_dir(tmp_path)[0])
    assert set(shapes) == {"el", "tri"} and len(groups) == 1 and len(groups[0].init_pose) == N


def test_random_bytes(tmp_path):
    d, record = _dir(tmp_path)
    record.write_bytes(bytes(range(256)) * 4)
    _refused(d, str(record), "not a readable npz archive")


@pytest.mark.parametrize("keep", [0.1, 0.5, 0.9, 0.99])
def test_truncated_archive(tmp_path, keep):
    d, record = _dir(tmp_path)
    data = record.read_bytes()
    record.write_bytes(data[: int(len(data) * keep)])
    _refused(d, str(record), "not a readable npz archive")


def test_corrupt_member_bytes(tmp_path):
    d, record = _dir(tmp_path)
    data = bytearray(record.read_bytes())
    start = data.index(b"\x93NUMPY") + 200  # inside the first array's data, not the zip directory
    data[start: start + 50] = b"\xff" * 50
    record.write_bytes(bytes(data))
    message = _refused(d, str(record))
    assert "npz" in message or "dtype" in message or "shape" in message


@pytest.mark.parametrize("name", ["init_pose", "tip_end", "zhou_poly4_final", "mu_quadratic",
                                  "surface", "shape", "speed_mm_s"])
def test_missing_array(tmp_path, name):
    arrays = _arrays()
    del arrays[name]
    d, record = _dir(tmp_path, arrays)
    _refused(d, str(record), f"no array {name!r}")


@pytest.mark.parametrize("name, value, word", [
    ("init_pose", np.zeros((N, 2)), "shape"),
    ("init_pose", np.zeros(N), "shape"),
    ("init_pose", np.zeros((N, 3, 1)), "shape"),
    ("tip_start", np.zeros((N, 3)), "shape"),
    ("final_pose", np.zeros((N + 1, 3)), "shape"),  # record counts disagree
    ("mu_quadratic", np.array([0.2, 0.3]), "shape"),
    ("speed_mm_s", np.array([10, 20]), "shape"),
    ("surface", np.float64(1.0), "dtype"),
    ("shape", np.array(["el", "el"]), "shape"),
    ("init_pose", np.full((N, 3), "x"), "dtype"),
    ("speed_mm_s", np.float64(10.0), "dtype"),
    ("tip_end", np.zeros((N, 2), dtype=complex), "dtype"),
])
def test_wrong_shape_or_dtype(tmp_path, name, value, word):
    arrays = _arrays()
    arrays[name] = value
    d, record = _dir(tmp_path, arrays)
    _refused(d, str(record), repr(name), word)


def test_pickled_object_array(tmp_path):
    arrays = _arrays()
    arrays["init_pose"] = np.array([[1, 2, 3], [4, 5]], dtype=object)
    d, record = _dir(tmp_path, arrays)
    _refused(d, str(record), "not a readable npz archive")


def test_no_records_in_a_group(tmp_path):
    d, record = _dir(tmp_path, _arrays(0))
    _refused(d, str(record), "number of records")


@pytest.mark.parametrize("name, value", [("speed_mm_s", np.int64(-5)), ("mu_quadratic", np.float64(np.nan)),
                                         ("mu_quadratic", np.float64(-1.0))])
def test_out_of_range_scalars(tmp_path, name, value):
    arrays = _arrays()
    arrays[name] = value
    d, record = _dir(tmp_path, arrays)
    _refused(d, str(record), name)


def test_a_plain_npy_named_npz(tmp_path):
    d, record = _dir(tmp_path)
    record.unlink()
    with open(record, "wb") as f:
        np.save(f, np.zeros((N, 3)))
    _refused(d, str(record), "not an npz archive")


def test_a_directory_named_npz(tmp_path):
    d, _ = _dir(tmp_path)
    (d / "records" / "aaa.npz").mkdir()
    _refused(d, "aaa.npz", "not a regular file")


def test_an_empty_directory(tmp_path):
    _refused(tmp_path, "not an MCube push directory")


def test_no_record_files(tmp_path):
    d, record = _dir(tmp_path)
    record.unlink()
    _refused(d, "no *.npz record files")


def test_unknown_shape(tmp_path):
    arrays = _arrays()
    arrays["shape"] = np.str_("nonesuch")
    d, _ = _dir(tmp_path, arrays)
    _refused(d, "nonesuch", "is not in shapes.json")


def _shapes_with(**entry):
    return {"shapes": [{"id": "el", "kind": "ellipse", "semi_axes": [0.05, 0.035]}, entry]}


@pytest.mark.parametrize("shapes, words", [
    (b'{"shapes": [{"id": "el\xff"}]}', ("not UTF-8", "0xff")),
    ("{", ("invalid JSON",)),
    ("[1, 2]", ("expected a JSON object",)),
    ("{}", ("'shapes' must be a non-empty list",)),
    ('{"shapes": []}', ("'shapes' must be a non-empty list",)),
    ('{"shapes": [1]}', ("shapes[0]", "expected an object")),
    ('{"shapes": [{"id": "el", "kind": "ellipse", "semi_axes": [NaN, 1]}]}', ("NaN",)),
    ('{"shapes": [{"id": "el", "id": "x", "kind": "ellipse", "semi_axes": [1, 1]}]}', ("duplicate key",)),
    ("[" * 100 + "]" * 100, ("nested",)),
    (_shapes_with(id="tri", kind="polygon", vertices=[[0, 0], [0.05], [0, 0.05]]),
     ("shapes[1].vertices[1]", "expected [x, y]")),
    (_shapes_with(id="tri", kind="polygon", vertices=[[0, 0], [0.05, 0, 1], [0, 0.05]]),
     ("shapes[1].vertices[1]",)),
    (_shapes_with(id="tri", kind="polygon", vertices=[[0, 0], ["a", 0], [0, 0.05]]), ("vertices[1]",)),
    (_shapes_with(id="tri", kind="polygon", vertices=[[0, 0], [1e300, 0], [0, 0.05]]), ("vertices[1]",)),
    (_shapes_with(id="tri", kind="polygon", vertices=[[0, 0], [1, 0]]), ("3 to",)),
    (_shapes_with(id="tri", kind="polygon", vertices="abc"), ("vertices",)),
    (_shapes_with(id="e2", kind="ellipse", semi_axes=[0.1, 0.2, 0.3]), ("semi_axes", "two numbers")),
    (_shapes_with(id="e2", kind="ellipse", semi_axes=[0.1, -0.2]), ("semi_axes[1]",)),
    (_shapes_with(id="e2", kind="blob"), ("unknown kind",)),
    (_shapes_with(id="el", kind="ellipse", semi_axes=[0.1, 0.1]), ("duplicate id",)),
    (_shapes_with(id=7, kind="ellipse", semi_axes=[0.1, 0.1]), ("shapes[1].id",)),
    ({**SHAPES, "pusher": {"radius_m": -1}}, ("pusher.radius_m",)),
    ({**SHAPES, "pusher": "wide"}, ("'pusher' must be an object",)),
])
def test_malformed_shapes_json(tmp_path, shapes, words):
    d, _ = _dir(tmp_path, shapes=shapes)
    _refused(d, "shapes.json", *words)


def test_shapes_json_contents_are_not_echoed(tmp_path):
    secret = "x" * 5000
    d, _ = _dir(tmp_path, shapes={"shapes": [{"id": secret, "kind": "nope"}]})
    assert secret not in _refused(d, "unknown kind")


@pytest.mark.parametrize("make", ["truncated", "npy", "dir", "ragged", "utf8"])
def test_cli_one_line_exit_2(tmp_path, capsys, make):
    shapes = SHAPES
    if make == "ragged":
        shapes = _shapes_with(id="tri", kind="polygon", vertices=[[0, 0], [0.05], [0, 0.05]])
    if make == "utf8":
        shapes = b"\xfe\xff{}"
    d, record = _dir(tmp_path, shapes=shapes)
    if make == "truncated":
        record.write_bytes(record.read_bytes()[:300])
    elif make == "npy":
        record.unlink()
        with open(record, "wb") as f:
            np.save(f, np.zeros(3))
    elif make == "dir":
        (d / "records" / "b.npz").mkdir()
    assert main(["validate", "mcube", str(d), "--json"]) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("drake-push: error: "), captured.err
    assert ("shapes.json" if make in ("ragged", "utf8") else ".npz") in lines[0]
    assert captured.out == ""
