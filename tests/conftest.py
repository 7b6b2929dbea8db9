"""Shared fixtures: the default demo's replay is made once per session."""

from pathlib import Path

import pytest

SHARED = Path(__file__).resolve().parents[2] / "shared"


@pytest.fixture(scope="session")
def demo_replay(tmp_path_factory) -> tuple[Path, object]:
    """Runs the foundation's straight-push demo once; returns (html path, DemoResult)."""
    from drake_push import DIAGRAMS_DIR
    from drake_push.demos.straight_push import run_demo
    from drake_push.scenario.resolve import load_world

    html = tmp_path_factory.mktemp("replay") / "demo.html"
    path = DIAGRAMS_DIR / "table_push.yaml"
    result = run_demo(load_world(path), html, source=path)
    return html, result
