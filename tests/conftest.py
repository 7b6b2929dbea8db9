"""Shared fixtures: the default demo's replay is made once per session."""

from pathlib import Path

import pytest

SHARED = Path(__file__).resolve().parents[2] / "shared"


@pytest.fixture(scope="session")
def demo_replay(tmp_path_factory) -> tuple[Path, object]:
    """Runs the foundation's straight-push demo once; returns (html path, DemoResult)."""
    from drake_push import DIAGRAMS_DIR
    from drake_push.demos.straight_push import run_demo

    html = tmp_path_factory.mktemp("replay") / "demo.html"
    result = run_demo(DIAGRAMS_DIR / "table_push.yaml", html)
    return html, result
