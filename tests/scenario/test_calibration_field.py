"""``calibration:`` on a scenario object: resolved against the scenario's folder, checked on
load (one-line errors, exit 2 from the CLI), and what the planners' specs are built from."""

import math

import pytest
import yaml

from drake_push.capture.region import grasp_region_spec
from drake_push.cli import main
from drake_push.core.errors import InputError
from drake_push.core.robot_facts import Preshape
from drake_push.scenario.resolve import load_world
from tests.core.test_calibrated import calibration_doc

SCENE = """
robot: {base: {xyz: [0.0, 0.0, 0.6]}}
furniture: [{name: table, type: table, pose: {x: 0.85, y: 0.0}}]
objects:
  - {name: target, type: poptart_box, pose: {x: 0.70, y: -0.05}, calibration: %s}
  - {name: other, type: poptart_box, pose: {x: 0.70, y: 0.15}}
task: {grasp_target: target}
"""


def _scene(tmp_path, calibration: str, doc: dict | None = None):
    (tmp_path / "cal").mkdir(exist_ok=True)
    if doc is not None:
        (tmp_path / "cal" / "box.yaml").write_text(yaml.safe_dump(doc))
    path = tmp_path / "scene.yaml"
    path.write_text(SCENE % calibration)
    return path


def test_scenario_object_takes_its_calibration(tmp_path, monkeypatch):
    path = _scene(tmp_path, "cal/box.yaml", calibration_doc())
    monkeypatch.chdir(tmp_path / "cal")  # relative to the scenario's folder, not the working one
    world = load_world(path)
    target, other = world.objects["target"].type, world.objects["other"].type
    assert target.calibrated().mu_c == 0.35 and other.calibrated() is None
    spec = grasp_region_spec(target, Preshape(0.0, 0.5))
    assert spec.calibration == target.calibrated()
    assert len(spec.calibration.cases(math.pi)) == 16


@pytest.mark.parametrize("doc, message", [
    (None, "cannot read calibration (no such file)"),
    (calibration_doc("soda_can"), "calibrates object 'soda_can', not 'poptart_box'"),
    (calibration_doc(mu=3.0), "mu_c must be in [0.02, 1.5]"),
])
def test_bad_scenario_calibrations(tmp_path, capsys, doc, message):
    path = _scene(tmp_path, "cal/box.yaml", doc)
    with pytest.raises(InputError) as err:
        load_world(path)
    assert str(err.value).startswith("scene.yaml: objects[0].calibration: ") and message in str(err.value)
    assert main(["scenario", "check", str(path)]) == 2
    out = capsys.readouterr().err.strip()
    assert out.startswith("drake-push: error:") and message in out and "\n" not in out


def test_validate_capture_rejects_a_bad_calibration_before_simulating(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(calibration_doc("poptart_box")))
    assert main(["validate", "capture", "--object", "juice_bottle", "--calibration", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert "--calibration: bad.yaml: calibrates object 'poptart_box', not 'juice_bottle'" in err
    assert "\n" not in err


def test_validate_capture_refuses_a_friction_drake_cannot_make(tmp_path, capsys):
    high = tmp_path / "high.yaml"
    high.write_text(yaml.safe_dump(calibration_doc(mu=0.9)))  # the box's mu_support is 0.4
    assert main(["validate", "capture", "--object", "poptart_box", "--calibration", str(high)]) == 2
    err = capsys.readouterr().err.strip()
    assert "cannot be simulated" in err and "\n" not in err
