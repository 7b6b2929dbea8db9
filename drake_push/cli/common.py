"""What every subcommand shares: the Command record, the common options, one way to print results."""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from drake_push.core.errors import InputError


@dataclass(frozen=True)
class Command:
    """One subcommand: ``drake-push GROUP NAME`` (or ``drake-push NAME`` if group is None)."""

    name: str
    help: str
    add_arguments: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], int | None]
    group: str | None = None


def add_json_flag(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print one JSON object on stdout")


#: Largest seed: numpy's SeedSequence and Python's random take any, but 32 bits is what is documented.
MAX_SEED = 2**32 - 1

#: Most local worker processes.
MAX_WORKERS = 256


def int_in(lo: int | None, hi: int | None) -> Callable[[str], int]:
    """An argparse type: an integer in ``[lo, hi]`` (None: unbounded), else a one-line usage error."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer, got {_clip(text)}") from None
        if (lo is not None and value < lo) or (hi is not None and value > hi):
            raise argparse.ArgumentTypeError(f"must be {_range(lo, hi)}, got {_clip(text)}")
        return value
    return parse


def float_in(lo: float | None, hi: float | None, unit: str = "",
             lo_open: bool = False) -> Callable[[str], float]:
    """An argparse type: a finite float in ``[lo, hi]`` (``(lo, hi]`` with ``lo_open``)."""
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a number, got {_clip(text)}") from None
        ok = math.isfinite(value) and (lo is None or (value > lo if lo_open else value >= lo)) \
            and (hi is None or value <= hi)
        if not ok:
            rng = _range(lo, hi, lo_open) + (f" {unit}" if unit else "")
            raise argparse.ArgumentTypeError(f"must be {rng}, got {_clip(text)}")
        return value
    return parse


def _range(lo: float | None, hi: float | None, lo_open: bool = False) -> str:
    if lo is not None and hi is not None:
        return f"in {'(' if lo_open else '['}{_num(lo)}, {_num(hi)}]"
    if lo is not None:
        return f"{'>' if lo_open else '>='} {_num(lo)}"
    return f"<= {_num(hi)}" if hi is not None else "a number"


def _num(x: float) -> str:
    return str(x) if isinstance(x, int) else f"{x:g}"


def _clip(text: str, limit: int = 40) -> str:
    text = repr(text)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def add_seed(parser: argparse.ArgumentParser, default: int = 0) -> None:
    parser.add_argument("--seed", type=int_in(0, MAX_SEED), default=default,
                        help=f"random seed, 0 to {MAX_SEED} (default %(default)s)")


def add_runner_options(parser: argparse.ArgumentParser) -> None:
    """Options of :func:`drake_push.runner.run_cases`: local workers or a Dask cluster."""
    parser.add_argument(
        "--workers", type=int_in(1, MAX_WORKERS), default=1,
        help=f"local worker processes, 1 to {MAX_WORKERS} (default %(default)s)"
    )
    parser.add_argument(
        "--dask", metavar="ADDRESS", default=None, type=dask_address,
        help="run the cases on an existing Dask distributed scheduler instead (tcp://HOST:PORT)",
    )


def dask_address(text: str) -> str:
    """An argparse type: a ``tcp://HOST:PORT`` address, checked before any work."""
    from drake_push.runner import parse_dask_address  # loaded on use: keeps the CLI start-up fast
    try:
        parse_dask_address(text)
    except InputError as exc:
        raise argparse.ArgumentTypeError(str(exc).removeprefix("--dask: ")) from None
    return text


def emit(result: dict[str, Any], as_json: bool, table: Callable[[dict], str] | None = None) -> None:
    """Print ``result`` as one JSON object (``--json``) or as a readable table.

    The JSON is strict (RFC 8259): a NaN or infinite float anywhere in ``result`` is written as
    ``null``, and the object then gains a top-level ``"nonfinite"`` field listing where, as
    ``{"path": "algorithms.astar.expected_time", "value": "inf"}`` records (paths join keys with
    ``.`` and list indices with ``[i]``). Inputs that would produce such values are refused
    before the run where the loaders can tell (an InputError, exit 2); this is the rule for the
    rest.
    """
    replaced: list[dict[str, str]] = []
    clean = _finite_json(result, "", replaced)
    if replaced and isinstance(clean, dict):
        clean["nonfinite"] = replaced
    if as_json:
        sys.stdout.write(json.dumps(clean, allow_nan=False) + "\n")
    else:
        print(table(result) if table else json.dumps(clean, indent=2, allow_nan=False))


def _finite_json(value: Any, path: str, replaced: list[dict[str, str]]) -> Any:
    """``value`` as plain JSON data (numpy converted), non-finite floats None (noted in ``replaced``)."""
    if isinstance(value, dict):
        out = {}
        for k, v in value.items():
            key = k if isinstance(k, str) else json.dumps(k)
            out[key] = _finite_json(v, f"{path}.{key}" if path else key, replaced)
        return out
    if isinstance(value, list | tuple):
        return [_finite_json(v, f"{path}[{i}]", replaced) for i, v in enumerate(value)]
    if hasattr(value, "tolist") and not isinstance(value, bool | int | float | str):  # numpy scalars, arrays
        return _finite_json(value.tolist(), path, replaced)
    if isinstance(value, float) and not math.isfinite(value):
        kind = "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf")
        replaced.append({"path": path, "value": kind})
        return None
    if value is None or isinstance(value, bool | int | float | str):
        return value
    raise TypeError(f"not JSON serialisable: {type(value).__name__} at {path or 'top level'}")
