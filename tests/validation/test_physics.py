"""Pushes in Drake's contact simulation against our model."""

import numpy as np
import pytest

from drake_push.core.footprint import Circle
from drake_push.mechanics.pusher import Pusher
from drake_push.validation.physics import Case, _start_poses, cases, run_case


def test_start_pose_is_three_millimetres_clear():
    for case in cases(quick=True):
        X_WH0, X_WO = _start_poses(case)
        from shapely import affinity

        obj = affinity.rotate(case.footprint.polygon, X_WO[2], origin=(0, 0), use_radians=True)
        tool = affinity.translate(case.pusher.geometry, X_WH0[0], X_WH0[1])
        assert tool.distance(obj) == pytest.approx(0.003, abs=1e-5)


@pytest.mark.slow
def test_a_probe_push_agrees_with_drake():
    r = run_case(Case("cylinder-probe-20mm", Circle(0.04), Pusher.probe(0.005), 0.02))
    # Drake's compliant, hydroelastic push and ours agree to a few mm / degrees.
    assert r["drake_disp_mm"] > 30
    assert r["pos_diff_mm"] < 8 and r["ori_diff_deg"] < 10
    assert r["drake_over_ours"] > 1
    assert np.isfinite(r["drake_final"]).all()
