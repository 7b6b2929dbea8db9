"""Content-hashed, atomic on-disk cache for precomputed regions.

A cache entry is one ``.npz`` file named after the SHA-256 of its key (a
JSON-able description of everything the result depends on: object, hand
geometry, parameters, grid, and the source of the mechanics that computed
it). The file stores the full key and a checksum of its arrays. On load, an
unreadable file (truncated, not an npz), a checksum mismatch (corrupt) or a
different key (stale: e.g. the mechanics changed) is reported and rebuilt; so is anything else
at the entry's path that is not such a file (a plain ``.npy``, a ``__meta__`` that is not a JSON
object, arrays missing or of the wrong number of dimensions, a directory). A cache root that
cannot be used (a file, or a folder that cannot be written) gives one :class:`CacheWarning` before
the work, which is then built in memory and not stored.
Writes go to a temporary file in the same folder and are renamed into place,
so readers never see half a file and concurrent builders do not clash.

Location: ``$DRAKE_PUSH_CACHE`` if set, else ``~/.cache/drake-push``.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import stat
import tempfile
import warnings
import zipfile
from collections.abc import Callable, Mapping
from pathlib import Path

import numpy as np

from drake_push.core.errors import CacheWarning, InputError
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


@dataclasses.dataclass(frozen=True)
class Array:
    """What an array of an entry must be: its shape, each axis a length or a name that stands for
    the same length in every array of the entry (``("ny", "nt", 3)``), and its dtype kinds
    (numpy's ``dtype.kind``: numbers by default, ``"U"`` for strings)."""

    shape: tuple[int | str, ...]
    kinds: str = "biuf"


#: Each expected array: an :class:`Array`, a shape (numbers), or just its number of dimensions.
Expect = Mapping[str, "int | tuple[int | str, ...] | Array"]


def read(kind: str, key: dict, expect: Expect | None = None,
         ) -> tuple[dict[str, np.ndarray] | None, CacheStatus]:
    """The arrays stored for ``key``, or None and why (miss, corrupt, stale).

    ``expect`` maps array names that must be present to their number of dimensions or shape
    (:data:`Expect`); an entry without them, or with another shape, is corrupt.
    """
    path = path_for(kind, key)
    try:
        info = os.stat(path)
    except (FileNotFoundError, NotADirectoryError):
        return None, CacheStatus("miss", path)
    except OSError as exc:
        return None, CacheStatus("corrupt", path, f"unreadable ({type(exc).__name__})")
    if not stat.S_ISREG(info.st_mode):
        return None, CacheStatus("corrupt", path, "not a regular file")
    try:
        loaded = np.load(path, allow_pickle=False)
        if not isinstance(loaded, np.lib.npyio.NpzFile):
            return None, CacheStatus("corrupt", path, "not an npz archive")
        with loaded as data:
            arrays = {k: data[k] for k in data.files}
        raw = arrays.pop("__meta__")
        if raw.ndim != 0 or raw.dtype.kind != "U":
            return None, CacheStatus("corrupt", path, "__meta__ is not a string")
        meta = json.loads(str(raw))
    except (OSError, ValueError, KeyError, zipfile.BadZipFile, EOFError, json.JSONDecodeError,
            RecursionError) as exc:
        return None, CacheStatus("corrupt", path, f"unreadable ({type(exc).__name__})")
    if not isinstance(meta, dict):
        return None, CacheStatus("corrupt", path, "__meta__ is not a JSON object")
    if meta.get("checksum") != _checksum(arrays):
        return None, CacheStatus("corrupt", path, "checksum mismatch")
    if meta.get("key_hash") != key_hash(key):
        return None, CacheStatus("stale", path, "key changed")
    problem = shape_problem(arrays, expect or {})
    if problem is not None:
        return None, CacheStatus("corrupt", path, problem)
    return arrays, CacheStatus("hit", path)


def shape_problem(arrays: Mapping[str, np.ndarray], expect: Expect) -> str | None:
    """Why ``arrays`` do not match ``expect`` (:data:`Expect`), or None when they do."""
    sizes: dict[str, int] = {}
    for name, want in expect.items():
        if name not in arrays:
            return f"no array {name!r}"
        spec = want if isinstance(want, Array) else Array(want if isinstance(want, tuple) else ())
        shape, kind = arrays[name].shape, arrays[name].dtype.kind
        if kind not in spec.kinds:
            return f"array {name!r} has dtype {arrays[name].dtype}"
        ndim = want if isinstance(want, int) else len(spec.shape)
        if len(shape) != ndim:
            return f"array {name!r} has {len(shape)} dimensions, not {ndim}"
        if isinstance(want, int):
            continue
        for axis, (n, w) in enumerate(zip(shape, spec.shape, strict=True)):
            expected = sizes.setdefault(w, n) if isinstance(w, str) else w
            if n != expected:
                return f"array {name!r} has shape {shape}: axis {axis} is not {expected}"
    return None


def unusable_reason(kind: str) -> str | None:
    """Why the cache folder of ``kind`` cannot hold new entries (None: it can)."""
    folder = cache_dir() / kind
    probe = folder
    while True:
        try:
            info = os.stat(probe)
        except (FileNotFoundError, NotADirectoryError):
            if probe.parent == probe:
                return f"{folder}: no existing ancestor"
            probe = probe.parent
            continue
        except OSError as exc:
            return f"{probe}: {exc.strerror or type(exc).__name__}"
        break
    if not stat.S_ISDIR(info.st_mode):
        return f"{probe} is not a directory"
    if not os.access(probe, os.W_OK | os.X_OK):
        return f"{probe} cannot be written"
    return None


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
                  use_cache: bool = True, expect: Expect | None = None,
                  ) -> tuple[dict[str, np.ndarray], CacheStatus]:
    """The cached arrays for ``key``, building (and storing) them on a miss, corrupt or stale file.

    ``expect``: see :func:`read`. A cache that cannot be used gives a :class:`CacheWarning`
    before the build, whose result is then returned without being stored (status "unusable").
    """
    if not use_cache:
        return build(), CacheStatus("disabled", path_for(kind, key))
    arrays, status = read(kind, key, expect)
    if arrays is not None:
        return arrays, status
    reason = unusable_reason(kind)
    if reason is not None:
        warnings.warn(f"cache not used ({reason}); building in memory", CacheWarning, stacklevel=2)
        return build(), CacheStatus("unusable", status.path, reason)
    arrays = build()
    path = status.path
    try:
        if status.state == "corrupt" and path.is_dir() and not path.is_symlink():
            path.rmdir()  # an empty directory where the entry belongs; a full one is left alone
        write(kind, key, arrays)
    except (OSError, InputError) as exc:
        warnings.warn(f"cache entry {path} not stored ({exc}); built in memory", CacheWarning,
                      stacklevel=2)
    return arrays, status
