"""The README stands alone: no file outside the repository, its scenario example loads, and every
field of that example is documented (issue 17, item 4)."""

from __future__ import annotations

import re
from pathlib import Path

from drake_push.scenario import load_world

ROOT = Path(__file__).resolve().parents[2]
README = (ROOT / "README.md").read_text()


def _scenario_example() -> str:
    section = README.split("## Scenarios", 1)[1]
    return re.search(r"```yaml\n(.*?)```", section, re.S).group(1)


def test_no_path_outside_the_repository():
    outside = [m.group(0) for m in re.finditer(r"\.\./[\w./-]+", README)]
    # the one exception: the documented last fallback of the MCube data directory
    assert set(outside) <= {"../shared/data/mcube_push"}, outside
    assert "DESIGN.md" not in README and "reference/wam_bh280" not in README
    assert "DRAKE_PUSH_MCUBE" in README and "DRAKE_PUSH_SHARED" in README


def test_scenario_example_loads(tmp_path):
    path = tmp_path / "example.yaml"
    path.write_text("name: example\n" + _scenario_example())
    world = load_world(path)
    target = world.objects["target"]
    assert target.support.name == "table/top" and target.movable
    assert world.scenario.task.demo == "straight_push"


def test_every_example_field_is_documented_with_its_unit():
    example = _scenario_example()
    keys = set(re.findall(r"([a-z_]+):", re.sub(r"#.*", "", example)))
    keys |= {"grasp_target", "search_target"}  # commented in the example
    table = README.split("The fields, with their units", 1)[1].split("Where Drake has", 1)[0]
    undocumented = sorted(k for k in keys - {"config", "X_PB", "translation", "focal", "width", "height",
                                             "y", "x", "name", "type", "pose", "base"}
                          if not re.search(rf"[`.]{k}[`.\[ ]", table))
    assert not undocumented, undocumented
    assert "sigma_theta` (**radians**" in table and "theta_deg` (degrees)" in table
    for demo in ("straight_push", "push_grasp", "clutter_grasp", "search", "mpf"):
        assert f"`{demo}`" in table
