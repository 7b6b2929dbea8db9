"""Lazily compiled numba kernels: the one set-up that the simulator's and the filters' kernels share.

numba is imported, and a module's kernels compiled (or loaded from numba's
on-disk cache, ``cache=True``), on the first call that asks for one:
importing numba costs ~0.5 s, which CLI start-up and every command importing
the simulator or the filters would otherwise pay. A :class:`LazyKernels`
names its functions by reference, callees first (a jitted function resolves
its callees from its module's globals when it is compiled, so each compiled
function replaces its module global), and hands back the compiled version of
a function with :meth:`LazyKernels.compiled`. Without numba, ``compiled``
returns None and the callers run their numpy code.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib.util
from collections.abc import Callable, Collection, Sequence
from pathlib import Path
from typing import Any, TypeVar

#: numba is installed (found, not imported).
HAVE_NUMBA = importlib.util.find_spec("numba") is not None

F = TypeVar("F", bound=Callable[..., Any])
_njit: Callable | None = None
_numba_failed = False


def _load_njit() -> Callable | None:
    """numba's njit, imported on first use; None where numba is missing or broken."""
    global _njit, _numba_failed
    if _njit is None and not _numba_failed and HAVE_NUMBA:
        try:
            from numba import njit  # imported on first use: ~0.5 s that the numpy fallback needs not pay
        except ImportError:  # pragma: no cover - find_spec found a broken install
            _numba_failed = True
        else:
            _njit = njit
    return _njit


class LazyKernels:
    """Functions of one module compiled by numba on first use, each once.

    ``functions``: the module's functions to compile, callees first.
    ``inline``: those inlined into their callers (a call that passes arrays
    costs a reference count per array, which for small per-step functions was
    most of their time). ``after``: kernel sets whose functions these call,
    compiled first. ``guard``: files whose code these kernels compile in but
    numba's cache does not know of: numba keys each cached function on its own
    file's contents only, so a module compiled against another module's helpers
    would keep running the old helper code after that file changed;
    :meth:`flush_if_guard_changed` empties this module's cache then.
    """

    def __init__(self, namespace: dict, functions: Sequence[Callable], *,
                 inline: Collection[Callable] = (), after: Sequence[LazyKernels] = (),
                 guard: Sequence[Path] = ()) -> None:
        self._namespace = namespace
        self._functions = tuple(functions)
        self._inline = frozenset(inline)
        self._after = tuple(after)
        self._guard = tuple(guard)
        self._compiled: dict[Callable, Callable] = {}
        self._loaded: bool | None = None

    def load(self) -> bool:
        """Compile (declare, once) every function; False where numba cannot be used."""
        if self._loaded is None:
            njit = _load_njit()
            if njit is None or not all(k.load() for k in self._after):
                return False
            for fn in self._functions:
                how = "always" if fn in self._inline else "never"
                self._compiled[fn] = self._namespace[fn.__name__] = njit(
                    cache=True, error_model="numpy", inline=how)(fn)
            if self._guard:
                self.flush_if_guard_changed()
            self._loaded = True
        return self._loaded

    def compiled(self, fn: F) -> F | None:
        """The compiled ``fn`` (a function of this set, or its compiled self), or None where
        numba cannot be used."""
        if not self.load():
            return None
        return self._compiled[getattr(fn, "py_func", fn)]

    def flush_if_guard_changed(self) -> None:
        """Empty the on-disk cache of these kernels when a ``guard`` file differs from the one
        they were cached with (a marker beside the cache keeps the files' hash)."""
        caches = [c for c in (getattr(self._compiled.get(fn), "_cache", None) for fn in self._functions)
                  if hasattr(c, "flush") and hasattr(c, "cache_path")]
        if not caches:
            return
        module = self._namespace["__name__"].rsplit(".", 1)[-1]
        marker = Path(caches[0].cache_path) / f"{module}.helpers.sha256"
        digest = hashlib.sha256(b"".join(p.read_bytes() for p in self._guard)).hexdigest()
        try:
            if marker.read_text() == digest:
                return
        except OSError:
            pass
        for c in caches:
            c.flush()
        with contextlib.suppress(OSError):  # a read-only cache: numba does not cache either
            marker.write_text(digest)
