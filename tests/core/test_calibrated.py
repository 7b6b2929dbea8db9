"""Calibration files as object types and scenarios refer to them: reading, checking, the
parameter cases the conservative planners run over."""

import math

import numpy as np
import pytest
import yaml

from drake_push.core.calibrated import ROUND_DIRECTIONS, load_calibrated
from drake_push.core.errors import InputError
from drake_push.core.objects import object_type, object_types


def calibration_doc(object_name="poptart_box", offset=(4.0, -3.0), c_mm=13.6, mu=0.35, spread=0.5,
                    c_spread=0.5, mu_spread=0.02) -> dict:
    """A calibration document as ``drake-push calibrate pushes`` writes it (mm for lengths)."""
    return {"object": object_name,
            "parameters": {"centre_x_mm": offset[0], "centre_y_mm": offset[1], "c_mm": c_mm,
                           "c_ratio": 0.7, "mu_c": mu},
            "intervals": {"centre_x_mm": [offset[0] - spread, offset[0] + spread],
                          "centre_y_mm": [offset[1] - spread, offset[1] + spread],
                          "c_mm": [c_mm - c_spread, c_mm + c_spread],
                          "mu_c": [mu - mu_spread, mu + mu_spread]}}


def write(tmp_path, doc, name="cal.yaml"):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(doc) if isinstance(doc, dict) else doc)
    return path


def test_values_and_intervals_in_si_units_in_the_object_frame(tmp_path):
    box = object_type("poptart_box")
    doc = calibration_doc()
    doc["intervals"]["mu_c"] = [0.36, 0.4]  # a bootstrap interval that misses the estimate
    cal = load_calibrated(write(tmp_path, doc), "poptart_box", box.footprint())
    assert cal.centre == pytest.approx((0.004, -0.003))
    assert cal.centre_x == pytest.approx((0.0035, 0.0045)) and cal.c_range == pytest.approx((0.0131, 0.0141))
    assert cal.mu_range == pytest.approx((0.35, 0.4))  # widened to hold the estimate
    assert cal.c == pytest.approx(0.0136) and cal.mu_c == 0.35
    hash(cal)  # frozen: usable in specs and cache keys


def test_no_intervals_give_the_point_values(tmp_path):
    doc = calibration_doc()
    del doc["intervals"]
    cal = load_calibrated(write(tmp_path, doc), "poptart_box", object_type("poptart_box").footprint())
    assert cal.mu_range == (0.35, 0.35) and len(cal.cases(math.pi)) == 4  # +-offset corners only


@pytest.mark.parametrize("change, message", [
    (lambda d: d.update(object="soda_can"), "calibrates object 'soda_can', not 'poptart_box'"),
    (lambda d: d["parameters"].pop("c_mm"), "parameters.c_mm is missing"),
    (lambda d: d["parameters"].update(mu_c=".nan"), "expected a number"),
    (lambda d: d["parameters"].update(mu_c=float("inf")), "not finite"),
    (lambda d: d["intervals"].update(mu_c=[0.01, 0.4]), "mu_c must be in [0.02, 1.5]"),
    (lambda d: d["intervals"].update(c_mm=[-1.0, 14.0]), "c_mm must be in (0, 36.06] mm"),
    (lambda d: d["intervals"].update(c_mm=[14.0, 13.0]), "low 14 > high 13"),
    (lambda d: d["intervals"].update(centre_x_mm=[0.0, 25.0]), "centre of friction's interval leaves"),
    (lambda d: d["intervals"].update(centre_y_mm=[1.0]), "intervals.centre_y_mm must be [low, high]"),
])
def test_bad_calibrations_are_one_line_errors(tmp_path, change, message):
    doc = calibration_doc()
    change(doc)
    with pytest.raises(InputError) as err:
        load_calibrated(write(tmp_path, doc), "poptart_box", object_type("poptart_box").footprint(), "here")
    text = str(err.value)
    assert message in text and text.startswith("here: cal.yaml: ") and "\n" not in text


@pytest.mark.parametrize("content, message", [
    ("object: [poptart_box\n", "not valid YAML at line"),
    ("- 1\n- 2\n", "not a calibration"),
    (b"\xff\xfe", "not UTF-8"),
])
def test_malformed_files(tmp_path, content, message):
    path = tmp_path / "cal.yaml"
    path.write_bytes(content if isinstance(content, bytes) else content.encode())
    with pytest.raises(InputError, match=message):
        load_calibrated(path, "poptart_box", object_type("poptart_box").footprint())
    with pytest.raises(InputError, match="no such file"):
        load_calibrated(tmp_path / "missing.yaml", "poptart_box", object_type("poptart_box").footprint())


def test_cases_keep_the_tabulation_symmetry(tmp_path):
    box = object_type("poptart_box")
    cal = load_calibrated(write(tmp_path, calibration_doc()), "poptart_box", box.footprint())
    cases = cal.cases(math.pi)
    assert len(cases) == 16  # 4 centres x 2 c x 2 mu_c
    centres = {(round(x, 9), round(y, 9)) for (x, y), _, _ in cases}
    assert centres == {(-x, -y) for x, y in centres}  # a half turn maps the cases onto themselves
    assert max(abs(x) for x, _ in centres) == pytest.approx(0.0045)
    general = cal.cases(2 * math.pi)  # no symmetry: the plain corners
    assert {(round(x, 9), round(y, 9)) for (x, y), _, _ in general} == {
        (x, y) for x in (0.0035, 0.0045) for y in (-0.0035, -0.0025)}
    can = object_type("soda_can")
    doc = calibration_doc("soda_can", offset=(1.0, 0.0), c_mm=20.0, spread=0.5)
    round_cases = load_calibrated(write(tmp_path, doc), "soda_can", can.footprint()).cases(0.0)
    offsets = np.array([c for c, _, _ in round_cases])
    assert len(round_cases) == 4 * ROUND_DIRECTIONS
    np.testing.assert_allclose(np.hypot(*offsets.T), math.hypot(0.0015, 0.0005))  # farthest corner


def test_object_type_calibration_field(tmp_path):
    (tmp_path / "cals").mkdir()
    write(tmp_path / "cals", calibration_doc(), "poptart.yaml")
    text = """object_types:
  my_box:
    parts: [{kind: box, size: [0.04, 0.06], z: [0.0, 0.15]}]
    mass: 0.25
    calibration: cals/poptart.yaml
"""
    path = write(tmp_path, text, "objects.yaml")
    with pytest.raises(InputError, match=r"objects.yaml: object_types.my_box.calibration: poptart.yaml: "
                                         "calibrates object 'poptart_box', not 'my_box'"):
        object_types.__wrapped__(path)
    write(tmp_path / "cals", calibration_doc("my_box"), "poptart.yaml")
    t = object_types.__wrapped__(path)["my_box"]
    assert t.calibrated().mu_c == 0.35 and t.calibration == str((tmp_path / "cals/poptart.yaml").resolve())
    assert object_type("poptart_box").calibrated() is None
