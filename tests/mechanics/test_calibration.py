from pathlib import Path

import numpy as np
import pytest

from drake_push.core.errors import InputError
from drake_push.core.footprint import Ellipse, Polygon, Rectangle
from drake_push.core.objects import object_type
from drake_push.mechanics import calibration as cal_mod
from drake_push.mechanics.calibration import (
    Pushes,
    _Space,
    calibrate,
    calibration_document,
    check_pushes,
    load_calibration,
    load_pushes,
    predict_pushes,
    save_calibration,
    save_pushes_csv,
    synthetic_pushes,
)
from drake_push.mechanics.limit_surface import limit_surface
from drake_push.mechanics.pusher import Pusher
from drake_push.mechanics.simulate import line_path, simulate_push

BOX = Rectangle(0.08, 0.05)
TRUTH = {"centre_x_mm": 4.0, "centre_y_mm": -3.0, "c_ratio": 0.7, "mu_c": 0.35}


def _noisy(n=30, seed=3):
    return synthetic_pushes(BOX, n, offset=(0.004, -0.003), c_ratio=0.7, mu_c=0.35,
                            noise_mm=0.3, noise_deg=0.3, seed=seed)


def test_recovers_known_parameters_from_noisy_pushes():
    cal = calibrate(BOX, _noisy(), bootstrap=10, seed=0)
    v = cal.values()
    assert v["centre_x_mm"] == pytest.approx(4.0, abs=0.25)
    assert v["centre_y_mm"] == pytest.approx(-3.0, abs=0.25)
    assert v["c_ratio"] == pytest.approx(0.7, rel=0.03)
    assert v["mu_c"] == pytest.approx(0.35, rel=0.05)
    for name, truth in TRUTH.items():
        lo, hi = cal.intervals[name]
        assert lo < hi < lo + 0.2 * max(abs(truth), 1.0)  # informative, not everything
    # The fit explains the pushes down to their noise, far better than the default model.
    e = cal.train_errors
    assert e["pos_err_mm"] < 0.6 and e["pos_err_mm_default"] > 3 * e["pos_err_mm"]


def test_bootstrap_intervals_cover_the_truth():
    # Percentile intervals (95 %) from 20 replicates over 30 pushes, on six data sets of
    # our own noisy simulations. Measured on 40 sets of 30 pushes (30 replicates, a box and
    # an ellipse): each parameter's interval held the truth in 34-36 of 40 (nominal 38).
    hits = dict.fromkeys(TRUTH, 0)
    for k in range(6):
        cal = calibrate(BOX, _noisy(30, seed=50 + k), bootstrap=20, seed=k)
        for name, truth in TRUTH.items():
            lo, hi = cal.intervals[name]
            hits[name] += lo <= truth <= hi
    assert min(hits.values()) >= 4, hits


def test_noise_free_pushes_give_the_parameters_back_exactly():
    P = synthetic_pushes(Ellipse(0.05, 0.035), 20, offset=(-0.003, 0.002), c_ratio=0.8,
                         mu_c=0.2, seed=1)
    v = calibrate(Ellipse(0.05, 0.035), P, bootstrap=0).values()
    assert v["centre_x_mm"] == pytest.approx(-3.0, abs=0.05)
    assert v["centre_y_mm"] == pytest.approx(2.0, abs=0.05)
    assert v["c_ratio"] == pytest.approx(0.8, rel=0.005)
    assert v["mu_c"] == pytest.approx(0.2, rel=0.01)


def test_bootstrap_is_seeded():
    P = _noisy(12)
    a = calibrate(BOX, P, bootstrap=4, seed=5).intervals
    b = calibrate(BOX, P, bootstrap=4, seed=5).intervals
    assert a == b


def test_fixed_mu_keeps_the_pushes_mu():
    P = _noisy(12)
    assert calibrate(BOX, P, bootstrap=0, fit_mu=False).mu_c == pytest.approx(0.35)


@pytest.mark.parametrize("fp", [BOX, Ellipse(0.05, 0.02),
                                Polygon(np.array([[0, 0], [0.1, 0], [0.02, 0.06]]))])
def test_the_centre_of_friction_stays_inside_the_outline(fp):
    space = _Space.of(fp)
    lo, hi = space.bounds()
    corners = [space.physical(np.array([sx, sy, 0.0, 0.0]))[0]
               for sx in (lo[0], hi[0]) for sy in (lo[1], hi[1])]
    assert np.asarray(fp.contains(np.array(corners))).all()
    # c's bounds are physical: positive, at most the farthest outline point's distance.
    assert 0 < space.c0 * np.exp(lo[2]) < space.c0 < space.c0 * np.exp(hi[2]) <= space.c_max


def test_simulate_push_centre_default_is_bit_identical_and_checked():
    path = line_path([-0.06, 0.01], [0.0, 0.01], 1e-3)
    X0 = np.array([[0.0, 0.0, 0.1], [0.001, -0.002, -0.2]])
    probe = Pusher.probe(0.005)
    a = simulate_push(BOX, probe, path, X0, mu_c=0.3).poses
    p_OC = limit_surface(BOX, "uniform").p_OC
    b = simulate_push(BOX, probe, path, X0, mu_c=0.3, centre=p_OC).poses
    assert np.array_equal(a, b)
    c = simulate_push(BOX, probe, path, X0, mu_c=0.3, centre=[0.01, 0.0]).poses
    assert not np.allclose(a[:, -1], c[:, -1])
    with pytest.raises(InputError, match="outside the footprint"):
        simulate_push(BOX, probe, path, X0, centre=[0.2, 0.0])


def test_predict_pushes_matches_world_frame_simulation():
    P = _noisy(3)
    pred = predict_pushes(BOX, P, mu_c=0.35, c=0.7 * limit_surface(BOX).c,
                          centre=np.array([0.004, -0.003]))
    for i in range(3):
        res = simulate_push(BOX, Pusher.probe(P.radius), line_path(P.tip_start[i], P.tip_end[i]),
                            P.init_pose[i], mu_c=0.35, c=0.7 * limit_surface(BOX).c,
                            centre=[0.004, -0.003])
        assert np.allclose(pred[i, :2], res.final_poses[0, :2], atol=2e-4)


def _bad(P, **kw):
    fields = {k: getattr(P, k).copy() for k in ("init_pose", "final_pose", "tip_start", "tip_end")}
    fields.update(kw)
    return Pushes(**fields, radius=P.radius, mu=P.mu)


def test_input_errors():
    P = _noisy(8)
    with pytest.raises(InputError, match="at least"):
        check_pushes(BOX, P.subset(np.arange(3)))
    f = P.final_pose.copy()
    f[2, 1] = np.nan
    with pytest.raises(InputError, match="final_pose of push 2 is NaN"):
        check_pushes(BOX, _bad(P, final_pose=f))
    far = P.tip_start.copy(), P.tip_end.copy()
    for a in far:
        a[4] += [0.0, 0.3]
    with pytest.raises(InputError, match=r"push 4: .*never touches"):
        check_pushes(BOX, _bad(P, tip_start=far[0], tip_end=far[1]))
    deg = P.init_pose.copy()
    deg[:, 2] = np.degrees(deg[:, 2]) + 400
    with pytest.raises(InputError, match="radians"):
        check_pushes(BOX, _bad(P, init_pose=deg))
    mm = {k: getattr(P, k) * 1000 for k in ("tip_start", "tip_end")}
    init_mm = P.init_pose.copy()
    init_mm[:, :2] *= 1000
    with pytest.raises(InputError, match="metres"):
        check_pushes(BOX, _bad(P, init_pose=init_mm, **mm))


def test_push_files_round_trip(tmp_path):
    P = _noisy(6)
    save_pushes_csv(tmp_path / "p.csv", P)
    Q = load_pushes(tmp_path / "p.csv")
    assert np.allclose(Q.final_pose, P.final_pose, atol=1e-8) and Q.radius == P.radius
    np.savez(tmp_path / "p.npz", init_pose=P.init_pose, final_pose=P.final_pose,
             tip_start=P.tip_start, tip_end=P.tip_end, radius=P.radius)
    R = load_pushes(tmp_path / "p.npz")
    assert np.array_equal(R.tip_end, P.tip_end) and R.mu is None
    text = (tmp_path / "p.csv").read_text().splitlines()
    text[2] = text[2].rsplit(",", 2)[0] + ",0.009,0.35"
    (tmp_path / "q.csv").write_text("\n".join(text))
    with pytest.raises(InputError, match="radius differs"):
        load_pushes(tmp_path / "q.csv")
    (tmp_path / "r.csv").write_text("init_x,init_y\n1,2\n")
    with pytest.raises(InputError, match="header lacks"):
        load_pushes(tmp_path / "r.csv")
    np.savez(tmp_path / "s.npz", init_pose=P.init_pose)
    with pytest.raises(InputError, match=r"missing arrays"):
        load_pushes(tmp_path / "s.npz")


def test_calibration_yaml_round_trip(tmp_path):
    cal = calibrate(BOX, _noisy(10), bootstrap=3)
    save_calibration(tmp_path / "c.yaml", calibration_document(cal, "box", "x.csv"))
    back = load_calibration(tmp_path / "c.yaml")
    assert np.allclose(back.centre, cal.centre) and back.c == pytest.approx(cal.c)
    assert back.mu_c == pytest.approx(cal.mu_c, abs=1e-6)
    assert set(back.intervals) == set(cal_mod.PARAM_NAMES)


def test_example_file_is_our_simulation_with_the_documented_parameters():
    # tests/data/poptart_box_pushes.csv, written by tools/make_example_pushes.py.
    P = load_pushes(Path(__file__).resolve().parents[1] / "data" / "poptart_box_pushes.csv")
    v = calibrate(object_type("poptart_box").footprint(), P, bootstrap=0).values()
    assert len(P) == 24 and P.mu == pytest.approx(0.35)
    assert v["centre_x_mm"] == pytest.approx(4.0, abs=0.2)
    assert v["centre_y_mm"] == pytest.approx(-3.0, abs=0.2)
    assert v["c_ratio"] == pytest.approx(0.7, rel=0.03)
    assert v["mu_c"] == pytest.approx(0.35, rel=0.05)
