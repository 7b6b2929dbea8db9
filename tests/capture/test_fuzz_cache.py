"""Property-based fuzzing of the on-disk cache (issue 16 item 7): an entry made by the cache and then
mutated (truncated or flipped bytes, other bytes, arrays of other types and shapes under a valid
checksum, a ``__meta__`` of another type or content, a ``.npy`` or a directory at its path) is either
still a valid entry or rebuilt, never an exception, and the rebuilt entry is stored."""

import json
import os
import tempfile
import warnings

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from drake_push.capture import cache
from drake_push.core.errors import CacheWarning
from tests.scenario.test_fuzz_loaders import WEIRD
from tests.validation.test_fuzz_mcube import ARRAYS, mutate_bytes

FUZZ = settings(max_examples=60, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
KEY = {"object": "fuzz", "grid": [1, 2, 3]}
EXPECT = {"y": ("ny",), "table": ("ny", "nt"), "envelope": ("ny", "nt", 3), "period": (),
          "names": cache.Array(("nc",), "U")}


def _build() -> dict[str, np.ndarray]:
    return {"y": np.linspace(0, 1, 5), "table": np.arange(15.0).reshape(5, 3),
            "envelope": np.ones((5, 3, 3)), "period": np.array(np.pi), "names": np.array(["rim", "uniform"])}


def _rewrite(path, arrays: dict, meta) -> None:
    np.savez(path, __meta__=meta, **arrays)


@FUZZ
@given(data=st.data())
def test_a_mutated_entry_is_a_valid_entry_or_rebuilt(data):
    with tempfile.TemporaryDirectory() as tmp:
        os.environ["DRAKE_PUSH_CACHE"] = tmp
        try:
            path = cache.write("fuzz", KEY, _build())
            arrays = _build()
            kind = data.draw(st.sampled_from(["truncate", "flip", "bytes", "array", "delete", "meta",
                                              "meta_text", "npy", "directory"]))
            if kind in ("truncate", "flip", "bytes"):
                path.write_bytes(mutate_bytes(data, path.read_bytes(), kind))
            elif kind in ("array", "delete"):  # another array under a checksum that matches it
                name = data.draw(st.sampled_from(sorted(arrays)))
                if kind == "array":
                    arrays[name] = data.draw(ARRAYS)
                else:
                    del arrays[name]
                meta = {"key_hash": cache.key_hash(KEY), "checksum": cache._checksum(arrays), "key": KEY}
                _rewrite(path, arrays, np.array(json.dumps(meta)))
            elif kind == "meta":  # a __meta__ of another type
                _rewrite(path, arrays, data.draw(ARRAYS))
            elif kind == "meta_text":  # JSON that is not the meta object
                _rewrite(path, arrays, np.array(json.dumps(data.draw(WEIRD), allow_nan=True)))
            elif kind == "npy":
                path.unlink()
                with open(path, "wb") as f:
                    np.save(f, data.draw(ARRAYS))
            else:
                path.unlink()
                path.mkdir()
            with warnings.catch_warnings():
                warnings.simplefilter("error", CacheWarning)  # a rebuild is silent: the entry is replaced
                got, status = cache.load_or_build("fuzz", KEY, _build, expect=EXPECT)
            assert status.state in ("hit", "corrupt", "stale"), status
            assert cache.shape_problem(got, EXPECT) is None  # a hit is still of the expected shapes
            if status.state != "hit":
                for name, value in _build().items():
                    np.testing.assert_array_equal(got[name], value)
            _, status = cache.load_or_build("fuzz", KEY, lambda: 1 / 0, expect=EXPECT)
            assert status.state == "hit", status  # the rebuilt entry was stored
        finally:
            del os.environ["DRAKE_PUSH_CACHE"]
