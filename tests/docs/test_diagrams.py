"""The diagram page's code runs (issue 17, item 3): extracted from docs/diagrams.md and executed."""

from __future__ import annotations

import re
from pathlib import Path

import drake_push.systems as systems

ROOT = Path(__file__).resolve().parents[2]
PAGE = ROOT / "docs" / "diagrams.md"


def _code() -> str:
    blocks = re.findall(r"```python\n(.*?)```", PAGE.read_text(), re.S)
    assert len(blocks) == 1, "docs/diagrams.md: one python block expected"
    return blocks[0]


def test_diagram_page_uses_the_public_api_only():
    code = _code()
    assert "import _" not in code and not re.search(r"\._[a-z]", code)
    imported = set(re.findall(r"^\s+(\w+),$", code, re.M))
    assert imported <= set(systems.__all__), imported - set(systems.__all__)


def test_diagram_page_code_runs(capsys):
    namespace: dict = {"__name__": "diagram_page"}
    exec(compile(_code(), str(PAGE), "exec"), namespace)  # the page's own example
    out = capsys.readouterr().out
    assert "sensor readings with contact" in out
    assert namespace["touched"] > 0                       # the hand touched the box
    assert 1e3 * abs(namespace["true_end"][0] - namespace["box"].pose[0]) > 10  # the box moved
    assert namespace["error_mm"] < 50                     # the filter tracked it
