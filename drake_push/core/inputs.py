"""Bounded reading of input files and one-line range errors (every loader's first step).

Rules shared by the scenario (YAML) and search-problem (JSON) loaders:

* a file is read only if it is a regular file of at most :data:`MAX_FILE_BYTES`, and is
  decoded as UTF-8 (an error names the byte offset of the first bad byte);
* nesting deeper than :data:`MAX_DEPTH` is refused before the data is built;
* error messages quote at most :data:`EXCERPT_CHARS` characters of any input value
  (:func:`excerpt`), so that a wrong file (``/etc/passwd``) is never printed back;
* numbers with a documented range are checked by :func:`check_range`, whose message names
  the field, the value (truncated) and the range: ``task.push.distance: must be in (0, 2] m,
  got 1000000.0``.
"""

from __future__ import annotations

import json
import math
import stat
from pathlib import Path
from typing import Any

from drake_push.core.errors import InputError

#: Largest scenario or search-problem file read (bytes).
MAX_FILE_BYTES = 4 * 1024 * 1024

#: Deepest nesting of mappings and lists accepted in an input file.
MAX_DEPTH = 32

#: Characters of an input value quoted in an error message.
EXCERPT_CHARS = 40


def excerpt(value: Any, limit: int = EXCERPT_CHARS) -> str:
    """A short, one-line repr of ``value`` for an error message (``...`` where cut).

    Containers are named by type and size rather than printed; huge integers by their digit count.
    """
    if isinstance(value, dict):
        return f"a mapping of {len(value)} entries"
    if isinstance(value, list | tuple):
        return f"a list of {len(value)} items"
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) >= 10**15:
        return f"an integer of {len(str(abs(value)))} digits"
    text = repr(value)
    text = " ".join(text.split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def read_text(path: str | Path, what: str, max_bytes: int = MAX_FILE_BYTES) -> str:
    """The UTF-8 text of a regular file of at most ``max_bytes``; InputError (one line) otherwise."""
    path = Path(path)
    try:
        info = path.stat()
    except FileNotFoundError:
        raise InputError(f"{path}: cannot read {what} (no such file)") from None
    except OSError as exc:
        raise InputError(f"{path}: cannot read {what} ({exc.strerror or exc})") from None
    if stat.S_ISDIR(info.st_mode):
        raise InputError(f"{path}: cannot read {what} (a directory)")
    if not stat.S_ISREG(info.st_mode):
        raise InputError(f"{path}: cannot read {what} (not a regular file)")
    if info.st_size > max_bytes:
        raise InputError(f"{path}: {what} file too large ({info.st_size} bytes, at most {max_bytes})")
    try:
        with path.open("rb") as f:
            data = f.read(max_bytes + 1)
    except OSError as exc:
        raise InputError(f"{path}: cannot read {what} ({exc.strerror or exc})") from None
    if len(data) > max_bytes:
        raise InputError(f"{path}: {what} file too large (more than {max_bytes} bytes)")
    return decode_utf8(data, f"{path}")


def decode_utf8(data: bytes, where: str) -> str:
    """``data`` as UTF-8 (a leading BOM dropped); InputError naming the first bad byte otherwise."""
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(f"{where}: not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start})") \
            from None
    return text.removeprefix("\ufeff")


def check_range(value: Any, field: str, lo: float | None = None, hi: float | None = None, *,
                unit: str = "", lo_open: bool = False, hi_open: bool = False) -> None:
    """InputError ``field: must be in [lo, hi] unit, got value`` unless ``lo <= value <= hi``
    (open ends with ``lo_open`` / ``hi_open``; None: unbounded). NaN is always out of range."""
    ok = isinstance(value, int | float) and not isinstance(value, bool)
    if ok:
        try:
            v = float(value)
        except OverflowError:
            ok = False
        else:
            ok = not math.isnan(v)
            if ok and lo is not None:
                ok = v > lo if lo_open else v >= lo
            if ok and hi is not None:
                ok = v < hi if hi_open else v <= hi
    if not ok:
        raise InputError(f"{field}: must be {describe_range(lo, hi, unit, lo_open, hi_open)},"
                         f" got {excerpt(value)}")


def describe_range(lo: float | None, hi: float | None, unit: str = "", lo_open: bool = False,
                   hi_open: bool = False) -> str:
    """``in [lo, hi] unit`` / ``>= lo unit`` / ``<= hi unit``: the range in words."""
    u = f" {unit}" if unit else ""
    if lo is not None and hi is not None:
        return f"in {'(' if lo_open else '['}{_num(lo)}, {_num(hi)}{')' if hi_open else ']'}{u}"
    if lo is not None:
        return f"{'>' if lo_open else '>='} {_num(lo)}{u}"
    if hi is not None:
        return f"{'<' if hi_open else '<='} {_num(hi)}{u}"
    return "a number"


def _num(x: float) -> str:
    """A range end as written: integers in full, floats in ``%g``."""
    return str(x) if isinstance(x, int) else f"{x:g}"


def as_finite_float(value: Any, field: str) -> float:
    """``value`` as a finite float (ints too large for a float included); InputError otherwise."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InputError(f"{field}: expected a number, got {excerpt(value)}")
    try:
        v = float(value)
    except OverflowError:
        raise InputError(f"{field}: number too large, got {excerpt(value)}") from None
    if not math.isfinite(v):
        raise InputError(f"{field}: not finite ({v})")
    return v


def json_nesting_depth(text: str) -> int:
    """The deepest nesting of ``[`` and ``{`` in JSON text (strings skipped), without parsing it."""
    depth = deepest = 0
    in_string = escaped = False
    for ch in text:
        if in_string:
            if escaped:
                escaped = False
            elif ch == "\\":
                escaped = True
            elif ch == '"':
                in_string = False
        elif ch == '"':
            in_string = True
        elif ch in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif ch in "]}":
            depth -= 1
    return deepest


def loads_json_strict(text: str, where: str, max_depth: int = MAX_DEPTH) -> Any:
    """Parse JSON refusing duplicate keys, ``NaN`` / ``Infinity`` literals and deep nesting."""
    depth = json_nesting_depth(text)
    if depth > max_depth:
        raise InputError(f"{where}: nested {depth} levels deep (at most {max_depth})")

    def pairs(items: list[tuple[str, Any]]) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for key, value in items:
            if key in out:
                raise InputError(f"{where}: duplicate key {excerpt(key)}")
            out[key] = value
        return out

    def constant(name: str) -> Any:
        raise InputError(f"{where}: {name} is not a JSON number (standard JSON has no NaN or Infinity)")

    def integer(digits: str) -> int:
        if len(digits.lstrip("-")) > 18:  # beyond int64 / exact floats: no count or time is this big
            raise InputError(f"{where}: integer of {len(digits.lstrip('-'))} digits is too large")
        return int(digits)

    try:
        return json.loads(text, object_pairs_hook=pairs, parse_constant=constant, parse_int=integer)
    except json.JSONDecodeError as exc:
        raise InputError(f"{where}: invalid JSON at line {exc.lineno} column {exc.colno}: {exc.msg}") \
            from None
    except RecursionError:
        raise InputError(f"{where}: nested too deeply") from None
