"""What every subcommand shares: the Command record, the common options, one way to print results."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any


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


def add_seed(parser: argparse.ArgumentParser, default: int = 0) -> None:
    parser.add_argument("--seed", type=int, default=default, help="random seed (default %(default)s)")


def add_runner_options(parser: argparse.ArgumentParser) -> None:
    """Options of :func:`drake_push.runner.run_cases`: local workers or a Dask cluster."""
    parser.add_argument(
        "--workers", type=int, default=1, help="local worker processes (default %(default)s)"
    )
    parser.add_argument(
        "--dask", metavar="ADDRESS", default=None,
        help="run the cases on an existing Dask distributed scheduler instead",
    )


def emit(result: dict[str, Any], as_json: bool, table: Callable[[dict], str] | None = None) -> None:
    """Print ``result`` as one JSON object (``--json``) or as a readable table."""
    if as_json:
        json.dump(result, sys.stdout, default=_json_default)
        sys.stdout.write("\n")
    else:
        print(table(result) if table else json.dumps(result, indent=2, default=_json_default))


def _json_default(value: Any) -> Any:
    if hasattr(value, "tolist"):  # numpy scalars and arrays
        return value.tolist()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")
