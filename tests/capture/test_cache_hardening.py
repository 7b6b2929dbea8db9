"""Cache entries that are not what they should be are rebuilt, and a cache that cannot be used
gives one warning before the work, which is then done in memory (issue 16)."""

import json
import os
import warnings

import numpy as np
import pytest

from drake_push.capture import cache
from drake_push.core.errors import CacheWarning

KEY = {"a": 1}
EXPECT = {"x": 1}


@pytest.fixture
def tmp_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("DRAKE_PUSH_CACHE", str(tmp_path / "root"))
    return tmp_path / "root"


def _build():
    return {"x": np.arange(4.0)}


def _entry(tmp_cache):
    path = cache.path_for("unit", KEY)
    path.parent.mkdir(parents=True, exist_ok=True)
    return path


def _rebuilt(detail: str) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # rebuilding a bad entry is silent
        arrays, status = cache.load_or_build("unit", KEY, _build, expect=EXPECT)
    assert status.state == "corrupt", status
    assert detail in status.detail, status
    np.testing.assert_array_equal(arrays["x"], np.arange(4.0))
    _again, status = cache.load_or_build("unit", KEY, lambda: pytest.fail("not rebuilt"), expect=EXPECT)
    assert status.state == "hit"


def _meta(arrays):
    return json.dumps({"key_hash": cache.key_hash(KEY), "checksum": cache._checksum(arrays), "key": KEY})


def test_a_plain_npy_is_corrupt(tmp_cache):
    path = _entry(tmp_cache)
    with open(path, "wb") as f:
        np.save(f, np.arange(3.0))
    _rebuilt("not an npz")


@pytest.mark.parametrize("meta, detail", [
    (np.array("[1, 2]"), "not a JSON object"),
    (np.array('"text"'), "not a JSON object"),
    (np.array("null"), "not a JSON object"),
    (np.array("{"), "JSONDecodeError"),
    (np.arange(3), "not a string"),
    (np.array(["{}", "{}"]), "not a string"),
    (np.array("[" * 100_000 + "]" * 100_000), "unreadable"),
])
def test_a_meta_that_is_not_a_json_object_is_corrupt(tmp_cache, meta, detail):
    np.savez(_entry(tmp_cache), __meta__=meta, x=np.arange(4.0))
    _rebuilt(detail)


def test_a_missing_meta_is_corrupt(tmp_cache):
    np.savez(_entry(tmp_cache), x=np.arange(4.0))
    _rebuilt("KeyError")


@pytest.mark.parametrize("arrays, detail", [
    ({"y": np.arange(4.0)}, "no array 'x'"),
    ({"x": np.zeros((2, 2))}, "2 dimensions, not 1"),
    ({"x": np.array(1.0)}, "0 dimensions, not 1"),
])
def test_wrong_names_or_shapes_with_a_valid_checksum_are_corrupt(tmp_cache, arrays, detail):
    np.savez(_entry(tmp_cache), __meta__=np.array(_meta(arrays)), **arrays)
    _rebuilt(detail)


def test_an_empty_directory_at_the_entry_is_replaced(tmp_cache):
    _entry(tmp_cache).mkdir()
    _rebuilt("not a regular file")


def test_a_full_directory_at_the_entry_is_left_alone(tmp_cache):
    path = _entry(tmp_cache)
    path.mkdir()
    (path / "keep").write_text("mine")
    with pytest.warns(CacheWarning, match="not stored"):
        arrays, status = cache.load_or_build("unit", KEY, _build)
    assert status.state == "corrupt"
    np.testing.assert_array_equal(arrays["x"], np.arange(4.0))
    assert (path / "keep").read_text() == "mine"


def test_a_root_that_is_a_file_warns_before_the_build(tmp_cache):
    tmp_cache.write_text("not a folder")
    order = []

    def build():
        order.append("build")
        return _build()

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        warnings.showwarning = lambda *a, **k: order.append("warning")
        arrays, status = cache.load_or_build("unit", KEY, build)
    assert order == ["warning", "build"], caught
    assert status.state == "unusable" and "is not a directory" in status.detail
    np.testing.assert_array_equal(arrays["x"], np.arange(4.0))
    assert tmp_cache.read_text() == "not a folder"


def test_a_root_that_cannot_be_written_warns_and_builds_in_memory(tmp_cache, monkeypatch):
    tmp_cache.mkdir()
    # (as root a read-only mode does not stop writes, so the access check is what is simulated)
    monkeypatch.setattr(cache.os, "access", lambda path, mode: False)
    with pytest.warns(CacheWarning, match="cannot be written"):
        _arrays, status = cache.load_or_build("unit", KEY, _build)
    assert status.state == "unusable"
    assert list(tmp_cache.iterdir()) == []


def test_a_failing_write_warns_and_keeps_the_result(tmp_cache, monkeypatch):
    def refuse(*a, **k):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(cache.tempfile, "mkstemp", refuse)
    with pytest.warns(CacheWarning, match="not stored"):
        arrays, status = cache.load_or_build("unit", KEY, _build)
    assert status.state == "miss"
    np.testing.assert_array_equal(arrays["x"], np.arange(4.0))


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes anywhere")
def test_a_read_only_root_warns(tmp_cache):
    tmp_cache.mkdir()
    tmp_cache.chmod(0o500)
    try:
        with pytest.warns(CacheWarning, match="cannot be written"):
            cache.load_or_build("unit", KEY, _build)
    finally:
        tmp_cache.chmod(0o700)


def test_the_cli_prints_a_cache_warning_as_one_line(tmp_cache, monkeypatch, capsys):
    import drake_push.cli as cli  # the CLI's main, with its command replaced by a cache build

    tmp_cache.write_text("not a folder")

    def command(argv):
        _arrays, status = cache.load_or_build("unit", KEY, _build)
        return 0 if status.state == "unusable" else 1

    monkeypatch.setattr(cli, "_main", command)
    with warnings.catch_warnings():
        warnings.simplefilter("always")
        assert cli.main([]) == 0
    err = capsys.readouterr().err
    assert err.startswith("drake-push: warning: cache not used (") and err.count("\n") == 1, err


# ----------------------------------------------------------------------------- shapes of entries
@pytest.mark.parametrize("arrays, detail", [
    ({"a": np.zeros(3), "b": np.zeros((3, 2))}, None),
    ({"a": np.zeros(3), "b": np.zeros((4, 2))}, "array 'b' has shape (4, 2): axis 0 is not 3"),
    ({"a": np.zeros(3), "b": np.zeros((3, 5))}, "array 'b' has shape (3, 5): axis 1 is not 2"),
    ({"a": np.zeros((3, 1)), "b": np.zeros((3, 2))}, "array 'a' has 2 dimensions, not 1"),
    ({"b": np.zeros((3, 2))}, "no array 'a'"),
])
def test_shapes_bind_named_axes_across_arrays(arrays, detail):
    assert cache.shape_problem(arrays, {"a": ("n",), "b": ("n", 2)}) == detail


def test_a_capture_region_entry_of_the_wrong_shape_is_rebuilt(tmp_cache):
    from drake_push.capture.region import ARRAY_SHAPES, RegionSpec, capture_region

    spec = RegionSpec("soda_can", 0.0, 0.5, (-0.06, 0.06), d_max=0.1, dy=0.02, params="appendix_a",
                      chunk=0.1)
    first = capture_region(spec)
    path = next((tmp_cache / "capture").glob("*.npz"))
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    meta = json.loads(str(arrays.pop("__meta__")))
    assert cache.shape_problem(arrays, ARRAY_SHAPES) is None
    arrays["s_star"] = arrays["s_star"][:-1]  # one row short, the checksum recomputed to match
    meta["checksum"] = cache._checksum(arrays)
    np.savez(path, __meta__=np.array(json.dumps(meta)), **arrays)
    again = capture_region(spec)
    assert again.cache_state == "corrupt"
    np.testing.assert_array_equal(again.s_star, first.s_star)
    assert capture_region(spec).cache_state == "hit"
