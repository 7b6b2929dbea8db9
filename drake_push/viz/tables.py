"""Plain-text tables for command output.

Human tables round numbers to meaningful digits (floats to 4 significant digits, ``--json``
keeps full precision); :func:`format_fields` lays out a summary dict one field a line, nested
dicts indented; :func:`format_goals` prints goal checks as ``yes``, ``NO`` or
``n/a (needs ...)`` where the run is too small for the goal to apply.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

#: Significant digits of a float in a human table.
DIGITS = 4


def format_value(v: Any, digits: int = DIGITS) -> str:
    """One value for a human table: floats to ``digits`` significant digits, also inside lists
    and dicts; booleans as yes / no; None as ``-``."""
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.{digits}g}"
    if hasattr(v, "item") and not isinstance(v, str | bytes):  # a numpy scalar
        try:
            return format_value(v.item(), digits)
        except (TypeError, ValueError):
            pass
    if v is None:
        return "-"
    if isinstance(v, Mapping):
        return ", ".join(f"{k} {format_value(x, digits)}" for k, x in v.items())
    if isinstance(v, list | tuple):
        return "[" + ", ".join(format_value(x, digits) for x in v) + "]"
    return str(v)


def format_table(rows: Sequence[dict[str, Any]], columns: Sequence[str] | None = None) -> str:
    """A plain fixed-width table of dict rows (floats to 4 significant digits)."""
    if not rows:
        return "(no rows)"
    columns = list(columns or rows[0].keys())

    def fmt(v: Any) -> str:
        return "" if v is None else format_value(v)

    cells = [[fmt(r.get(c)) for c in columns] for r in rows]
    widths = [max(len(c), *(len(row[i]) for row in cells)) for i, c in enumerate(columns)]
    lines = ["  ".join(c.ljust(w) for c, w in zip(columns, widths, strict=True))]
    lines.append("  ".join("-" * w for w in widths))
    lines += ["  ".join(v.ljust(w) for v, w in zip(row, widths, strict=True)) for row in cells]
    return "\n".join(lines)


def format_fields(fields: Mapping[str, Any], indent: int = 0) -> str:
    """``key  value`` lines, keys aligned; a nested dict is indented under its key, a list of
    dicts becomes an indented table."""
    if not fields:
        return " " * indent + "(none)"
    width = max(len(str(k)) for k in fields)
    pad = " " * indent
    lines = []
    for key, value in fields.items():
        if isinstance(value, Mapping) and value:
            lines.append(f"{pad}{key}:")
            lines.append(format_fields(value, indent + 2))
        elif isinstance(value, list) and value and all(isinstance(v, Mapping) for v in value):
            lines.append(f"{pad}{key}:")
            lines += [pad + "  " + line for line in format_table(value).splitlines()]
        else:
            lines.append(f"{pad}{str(key).ljust(width)}  {format_value(value)}")
    return "\n".join(lines)


def format_goals(goals: Mapping[str, Any], not_applicable: Mapping[str, str] | None = None) -> str:
    """Goal checks on one line: ``name=yes``, ``name=NO``, or ``name=n/a (needs ...)`` for the
    goals in ``not_applicable`` (name to what the goal needs, e.g. ``">= 500 particles"``)."""
    na = not_applicable or {}
    return "  ".join(f"{k}=n/a (needs {na[k]})" if k in na else f"{k}={'yes' if v else 'NO'}"
                     for k, v in goals.items())
