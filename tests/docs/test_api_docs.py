"""The API reference builds from the docstrings without a warning, and the systems are exported."""

import importlib
import inspect
import pkgutil
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.slow
def test_api_reference_builds_without_warnings(tmp_path):
    pytest.importorskip("pdoc")
    sys.path.insert(0, str(ROOT / "tools"))
    try:
        from build_api_docs import build
    finally:
        sys.path.remove(str(ROOT / "tools"))
    problems = build(tmp_path)
    assert problems == []
    page = (tmp_path / "drake_push" / "systems.html").read_text()
    for name in ("QuasiStaticPusher", "ContactSensors", "FramePlanarPose", "ContactPoseEstimator"):
        assert f'id="{name}"' in page, name


def test_systems_exports_every_system():
    """Every LeafSystem of drake_push.systems is in its ``__all__`` (and nothing else is)."""
    from pydrake.systems.framework import LeafSystem

    import drake_push.systems as systems

    defined = set()
    for info in pkgutil.iter_modules(systems.__path__):
        module = importlib.import_module(f"drake_push.systems.{info.name}")
        defined |= {n for n, obj in vars(module).items()
                    if inspect.isclass(obj) and issubclass(obj, LeafSystem)
                    and obj.__module__ == module.__name__ and not n.startswith("_")}
    exported = {n for n in systems.__all__ if inspect.isclass(getattr(systems, n)) and
                issubclass(getattr(systems, n), LeafSystem)}
    assert defined == exported
    assert all(hasattr(systems, n) for n in systems.__all__)
