from pathlib import Path

import numpy as np
import pytest
import yaml

from drake_push.cli import main
from drake_push.mechanics.calibration import load_calibration

EXAMPLE = Path(__file__).resolve().parents[1] / "data" / "poptart_box_pushes.csv"


def test_calibrate_pushes_writes_yaml(tmp_path, capsys):
    out = tmp_path / "cal" / "poptart.yaml"
    assert main(["calibrate", "pushes", str(EXAMPLE), "--object", "poptart_box", "-o", str(out),
                 "--bootstrap", "4"]) == 0
    text = capsys.readouterr().out
    assert "centre_x_mm" in text and "interval" in text
    doc = yaml.safe_load(out.read_text())
    assert doc["object"] == "poptart_box" and doc["n_pushes"] == 24 and doc["bootstrap"] == 4
    # tools/make_example_pushes.py: offset (4, -3) mm, c = 0.7 x uniform, mu_c = 0.35.
    assert doc["parameters"]["centre_x_mm"] == pytest.approx(4.0, abs=0.2)
    assert doc["parameters"]["c_ratio"] == pytest.approx(0.7, rel=0.03)
    assert load_calibration(out).mu_c == pytest.approx(0.35, rel=0.05)


def _one_line_error(capsys, argv) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("drake-push: error:") and "\n" not in err
    return err


def test_calibrate_pushes_input_errors(tmp_path, capsys):
    lines = EXAMPLE.read_text().splitlines()
    few = tmp_path / "few.csv"
    few.write_text("\n".join(lines[:4]))
    args = ["--object", "poptart_box", "--bootstrap", "0"]
    assert "at least" in _one_line_error(capsys, ["calibrate", "pushes", str(few), *args])
    nan = tmp_path / "nan.csv"
    row = lines[3].split(",")
    row[4] = "nan"
    nan.write_text("\n".join([*lines[:3], ",".join(row), *lines[4:]]))
    assert "NaN" in _one_line_error(capsys, ["calibrate", "pushes", str(nan), *args])
    # Every length in millimetres (the object type's outline is in metres).
    table = np.loadtxt(EXAMPLE, delimiter=",", skiprows=1)
    mm = table.copy()
    mm[:, [0, 1, 3, 4, 6, 7, 8, 9]] *= 1000
    f = tmp_path / "mm.csv"
    np.savetxt(f, mm, delimiter=",", header=lines[0], comments="")
    assert "metres" in _one_line_error(capsys, ["calibrate", "pushes", str(f), *args])
    # The tips pass beside the object.
    off = table.copy()
    off[:, [7, 9]] += 0.2
    f = tmp_path / "off.csv"
    np.savetxt(f, off, delimiter=",", header=lines[0], comments="")
    assert "never touches" in _one_line_error(capsys, ["calibrate", "pushes", str(f), *args])
    assert "unknown object type" in _one_line_error(
        capsys, ["calibrate", "pushes", str(EXAMPLE), "--object", "nothing"])
