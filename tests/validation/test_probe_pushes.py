"""Drake probe pushes (calibration data from Drake's contact simulation): the object moves
along the push, about as our quasi-static model says."""

import numpy as np

from drake_push.core.objects import object_type
from drake_push.mechanics.calibration import check_pushes, pose_errors, predict_pushes
from drake_push.validation.probe_pushes import drake_probe_pushes


def test_drake_probe_pushes_move_the_object_along_the_probe():
    pushes = drake_probe_pushes("poptart_box", 3, 0.45, seed=1)
    footprint = object_type("poptart_box").footprint()
    check_pushes(footprint, pushes, min_pushes=3)  # touching the outline, SI units
    d = pushes.tip_end - pushes.tip_start
    u = d / np.hypot(*d.T)[:, None]
    forward = np.einsum("ij,ij->i", pushes.final_pose[:, :2] - pushes.init_pose[:, :2], u)
    assert (forward > 0.005).all() and (forward < 0.05).all()  # pushed, never ahead of the probe
    pos, _ = pose_errors(predict_pushes(footprint, pushes, mu_c=0.45), pushes.final_pose)
    assert (pos < 15).all(), pos  # mm: the two models differ in pressure and compliance only
