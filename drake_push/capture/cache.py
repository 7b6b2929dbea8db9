"""Content-hashed, atomic on-disk cache for precomputed regions.

A cache entry is one ``.npz`` file named after the SHA-256 of its key (a
JSON-able description of everything the result depends on: object, hand
geometry, parameters, grid, and the source of the mechanics that computed
it). The file stores the full key and a checksum of its arrays. On load, an
unreadable file (truncated, not an npz), a checksum mismatch (corrupt) or a
different key (stale: e.g. the mechanics changed) is reported and rebuilt.
Writes go to a temporary file in the same folder and are renamed into place,
so readers never see half a file and concurrent builders do not clash.

Location: ``$DRAKE_PUSH_CACHE`` if set, else ``~/.cache/drake-push``.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
import zipfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

from drake_push.core.paths import replace_atomically

#: Bump when the stored layout changes: every older file becomes stale.
FORMAT_VERSION = 1


def cache_dir() -> Path:
    root = os.environ.get("DRAKE_PUSH_CACHE")
    return Path(root).expanduser() if root else Path.home() / ".cache" / "drake-push"


def key_hash(key: dict) -> str:
    text = json.dumps({"format": FORMAT_VERSION, **key}, sort_keys=True, default=_json_default)
    return hashlib.sha256(text.encode()).hexdigest()


def _json_default(v):
    if isinstance(v, np.ndarray):
        return np.round(v.astype(float), 12).tolist()
    if isinstance(v, np.generic):
        return v.item()
    raise TypeError(f"cache key: cannot hash {type(v).__name__}")


def source_digest(*modules) -> str:
    """SHA-256 of the source files of ``modules``: results computed by changed code are stale."""
    h = hashlib.sha256()
    for m in modules:
        h.update(Path(m.__file__).read_bytes())
    return h.hexdigest()[:16]


def _checksum(arrays: dict[str, np.ndarray]) -> str:
    h = hashlib.sha256()
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(name.encode())
        h.update(str(a.dtype).encode())
        h.update(str(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()


class CacheStatus:
    """What :func:`load_or_build` found: "hit", "miss", "corrupt" or "stale"."""

    def __init__(self, state: str, path: Path, detail: str = "") -> None:
        self.state, self.path, self.detail = state, path, detail

    def __repr__(self) -> str:
        return f"CacheStatus({self.state!r}, {str(self.path)!r}{', ' + self.detail if self.detail else ''})"


def path_for(kind: str, key: dict) -> Path:
    return cache_dir() / kind / f"{key_hash(key)[:32]}.npz"


def read(kind: str, key: dict) -> tuple[dict[str, np.ndarray] | None, CacheStatus]:
    path = path_for(kind, key)
    if not path.exists():
        return None, CacheStatus("miss", path)
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
        meta = json.loads(str(arrays.pop("__meta__")))
    except (OSError, ValueError, KeyError, zipfile.BadZipFile, EOFError, json.JSONDecodeError) as exc:
        return None, CacheStatus("corrupt", path, f"unreadable ({type(exc).__name__})")
    if meta.get("checksum") != _checksum(arrays):
        return None, CacheStatus("corrupt", path, "checksum mismatch")
    if meta.get("key_hash") != key_hash(key):
        return None, CacheStatus("stale", path, "key changed")
    return arrays, CacheStatus("hit", path)


def write(kind: str, key: dict, arrays: dict[str, np.ndarray]) -> Path:
    path = path_for(kind, key)
    path.parent.mkdir(parents=True, exist_ok=True)
    meta = {"key_hash": key_hash(key), "checksum": _checksum(arrays), "key": key}
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=".tmp.npz")
    try:
        with os.fdopen(fd, "wb") as f:
            np.savez(f, __meta__=np.array(json.dumps(meta, default=_json_default)), **arrays)
        replace_atomically(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def load_or_build(kind: str, key: dict, build: Callable[[], dict[str, np.ndarray]],
                  use_cache: bool = True) -> tuple[dict[str, np.ndarray], CacheStatus]:
    """The cached arrays for ``key``, building (and storing) them on a miss, corrupt or stale file."""
    if not use_cache:
        return build(), CacheStatus("disabled", path_for(kind, key))
    arrays, status = read(kind, key)
    if arrays is not None:
        return arrays, status
    arrays = build()
    write(kind, key, arrays)
    return arrays, status
