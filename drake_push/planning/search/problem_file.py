"""Search problem files (JSON): read and validate, every defect one InputError line."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from drake_push.core.errors import InputError
from drake_push.planning.search.problem import SearchProblem


def load_problem(path: str | Path) -> SearchProblem:
    """Read and validate a problem file; every defect is one InputError line."""
    path = Path(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except OSError as exc:
        raise InputError(f"{path}: cannot read: {exc.strerror or exc}") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"{path}: invalid JSON at line {exc.lineno} column {exc.colno}: {exc.msg}") \
            from None
    return SearchProblem.from_dict(data, source=str(path))


def _positive(kind: type, what: str):
    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{what} must be a number, got {text!r}") from None
        if not value > 0:
            raise argparse.ArgumentTypeError(f"{what} must be > 0, got {text}")
        return value
    return parse
