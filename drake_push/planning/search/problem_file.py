"""Search problem files (JSON): read and validate, every defect one InputError line.

The file is read as UTF-8, at most :data:`drake_push.core.inputs.MAX_FILE_BYTES` and
:data:`~drake_push.core.inputs.MAX_DEPTH` levels deep; duplicate keys, ``NaN`` /
``Infinity`` literals and integers of more than 18 digits are refused; the values' ranges
are :meth:`SearchProblem.build`'s (times in (0, 86400] s, volumes >= 0 with a finite sum).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from drake_push.core.inputs import loads_json_strict, read_text
from drake_push.planning.search.problem import SearchProblem


def load_problem(path: str | Path) -> SearchProblem:
    """Read and validate a problem file; every defect is one InputError line."""
    path = Path(path)
    text = read_text(path, "problem")
    data = loads_json_strict(text, str(path))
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
