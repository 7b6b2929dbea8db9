import json
from pathlib import Path

import numpy as np
import pytest

from drake_push.cli import main
from drake_push.core.errors import InputError
from drake_push.core.footprint import Ellipse
from drake_push.core.paths import mcube_dir
from drake_push.mechanics import kernels
from drake_push.mechanics.pusher import Pusher
from drake_push.mechanics.simulate import line_path, simulate_push
from drake_push.validation.mcube import STEP, validate

MCUBE = mcube_dir()


def _synthetic_dir(tmp_path: Path) -> Path:
    """Records whose 'measured' final poses are our own world-frame simulations."""
    a, b, radius = 0.05, 0.035, 0.00475
    (tmp_path / "records").mkdir()
    shapes = {"shapes": [{"id": "el", "kind": "ellipse", "semi_axes": [a, b]}],
              "pusher": {"radius_m": radius}}
    (tmp_path / "shapes.json").write_text(json.dumps(shapes))
    rng = np.random.default_rng(0)
    n = 6
    init = np.column_stack([rng.uniform(-1, 1, n), rng.uniform(-1, 1, n), rng.uniform(-3, 3, n)])
    ang = rng.uniform(0, 2 * np.pi, n)
    rows = []
    for i in range(n):
        # Start just outside the outline, push roughly towards the centre.
        p_O = np.array([(a + 0.006) * np.cos(ang[i]), (b + 0.006) * np.sin(ang[i])])
        c, s = np.cos(init[i, 2]), np.sin(init[i, 2])
        start = init[i, :2] + np.array([c * p_O[0] - s * p_O[1], s * p_O[0] + c * p_O[1]])
        d = init[i, :2] - start + rng.normal(0, 0.01, 2)
        end = start + 0.05 * d / np.linalg.norm(d)
        res = simulate_push(Ellipse(a, b), Pusher.probe(radius), line_path(start, end, STEP),
                            init[i], mu_c=0.25, max_step=STEP)
        rows.append((start, end, res.final_poses[0]))
    start, end, final = (np.array(x) for x in zip(*rows, strict=True))
    np.savez(tmp_path / "records" / "lab_el_v10.npz", init_pose=init, final_pose=final,
             tip_start=start, tip_end=end, zhou_quadratic_final=final + 0.001,
             zhou_poly4_final=final, mu_quadratic=0.25, mu_poly4=0.25, surface="lab",
             shape="el", speed_mm_s=10)
    return tmp_path


def test_validate_reproduces_its_own_world_frame_simulations(tmp_path):
    r = validate(_synthetic_dir(tmp_path))
    assert r["overall"]["n"] == 6
    # Same path steps; only round-off differs between the world and the push frame.
    assert r["overall"]["pos_err_mm"] < 0.05 and r["overall"]["ori_err_deg"] < 0.05
    assert r["overall"]["zhou_quadratic_pos_err_mm"] == pytest.approx(1000 * np.sqrt(2) * 0.001)
    assert set(r["groups"][0]) == {"surface", "shape", "speed_mm_s", "n", "pos_err_mm",
                                   "ori_err_deg", "zhou_quadratic_pos_err_mm",
                                   "zhou_quadratic_ori_err_deg", "zhou_poly4_pos_err_mm",
                                   "zhou_poly4_ori_err_deg"}


def test_cli_rejects_a_directory_that_is_not_mcube(tmp_path, capsys):
    assert main(["validate", "mcube", str(tmp_path)]) == 2
    assert "not an MCube push directory" in capsys.readouterr().err


@pytest.mark.skipif(not MCUBE.is_dir(), reason=f"MCube data not found at {MCUBE}")
def test_real_subset_is_close_to_zhou(capsys):
    assert main(["validate", "mcube", str(MCUBE), "--limit", "12", "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    o = r["overall"]
    assert o["n"] == 12 * len(r["groups"])
    # A loose check on a small subset; the full-set numbers are in docs/mechanics.md.
    assert o["pos_err_mm"] < 1.5 * o["zhou_quadratic_pos_err_mm"]
    assert o["ori_err_deg"] < 1.5 * o["zhou_quadratic_ori_err_deg"]


@pytest.mark.skipif(not kernels.HAVE_NUMBA, reason="numba not installed: no exact limit surface")
def test_validate_cli_takes_the_exact_limit_surface(tmp_path, capsys):
    assert main(["validate", "mcube", str(_synthetic_dir(tmp_path)), "--limit-surface",
                 "exact", "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert r["limit_surface"] == "exact" and r["overall"]["n"] == 6
    # The records are ellipsoid simulations, which the exact surface does not repeat.
    assert 0.05 < r["overall"]["ori_err_deg"] < 20


def test_validate_rejects_an_unknown_limit_surface(tmp_path):
    with pytest.raises(InputError):
        validate(_synthetic_dir(tmp_path), limit_surface="quadratic")


@pytest.mark.skipif(not (MCUBE.is_dir() and kernels.HAVE_NUMBA),
                    reason=f"MCube data not found at {MCUBE} (or no numba)")
def test_exact_limit_surface_predicts_real_pushes_better_than_the_ellipsoid():
    # The same uniform pressure without the ellipsoidal approximation
    # (docs/mechanics.md: full set 3.25 mm / 5.13 deg against 3.52 / 5.85).
    ell = validate(MCUBE, limit=8)["overall"]
    ex = validate(MCUBE, limit=8, limit_surface="exact")["overall"]
    assert ex["pos_err_mm"] < ell["pos_err_mm"] and ex["ori_err_deg"] < ell["ori_err_deg"]


def test_cross_validation_on_own_simulations(tmp_path, capsys):
    assert main(["validate", "mcube", str(_synthetic_dir(tmp_path)), "--calibrate", "0.5",
                 "--bootstrap", "2", "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    cal = r["calibration"]
    assert cal["train_records"] == 5 and cal["test_records"] == 1 == r["overall"]["n"]
    p = cal["params"][0]
    assert {"surface", "shape", "speed_mm_s", "train_records", "centre_x_mm", "centre_y_mm",
            "c_mm", "c_ratio", "mu_c"} <= set(p)
    assert set(p["mu_c"]) == {"value", "low", "high"}
    # The records are uniform-pressure simulations: the calibration keeps close to them.
    assert r["overall"]["pos_err_mm"] < 1.0


def test_cross_validation_rejects_bad_fractions(tmp_path, capsys):
    d = str(_synthetic_dir(tmp_path))
    for f in ("0", "1.5"):
        assert main(["validate", "mcube", d, "--calibrate", f]) == 2
        assert "FRACTION" in capsys.readouterr().err
    assert main(["validate", "mcube", d, "--plot", "x.png"]) == 2


@pytest.mark.skipif(not MCUBE.is_dir(), reason=f"MCube data not found at {MCUBE}")
def test_calibrated_model_beats_zhou_on_held_out_real_pushes(capsys, tmp_path):
    # 5 % of each group trains (18-20 pushes); docs/calibration.md has the full command's
    # numbers (10 %: 2.69 mm / 4.13 deg against Zhou's quadratic 3.37 / 5.12).
    assert main(["validate", "mcube", str(MCUBE), "--calibrate", "0.05", "--bootstrap", "2",
                 "--seed", "1", "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    o, cal = r["overall"], r["calibration"]
    assert o["n"] == cal["test_records"] == 4536 - cal["train_records"]
    assert o["pos_err_mm"] < o["zhou_quadratic_pos_err_mm"]
    assert o["ori_err_deg"] < o["zhou_quadratic_ori_err_deg"]


def test_mcube_dir_env_then_shared_then_beside_the_repository(tmp_path):
    assert mcube_dir({"DRAKE_PUSH_MCUBE": str(tmp_path)}) == tmp_path
    assert mcube_dir({"DRAKE_PUSH_SHARED": str(tmp_path)}) == tmp_path / "data" / "mcube_push"
    repo = Path(__file__).resolve().parents[2]
    assert mcube_dir({}) == repo.parent / "shared" / "data" / "mcube_push"


def test_validate_mcube_without_dir_uses_the_environment(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("DRAKE_PUSH_MCUBE", str(_synthetic_dir(tmp_path)))
    assert main(["validate", "mcube", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["overall"]["n"] > 0
