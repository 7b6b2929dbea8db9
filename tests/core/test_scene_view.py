"""scene_view: the replays' default camera frames the scene's objects."""

import numpy as np

from drake_push import DIAGRAMS_DIR
from drake_push.core.world import VIEW_DIRECTION, scene_view
from drake_push.scenario.resolve import load_world


def test_camera_looks_at_the_objects_from_a_distance_that_grows_with_them():
    one = load_world(DIAGRAMS_DIR / "mpf_push.yaml")  # one box
    many = load_world(DIAGRAMS_DIR / "push_grasp_clutter.yaml")  # a table of clutter
    for world in (one, many):
        p_WC, p_WT = scene_view(world)
        xy = np.array([o.pose[:2] for o in world.objects.values()])
        assert np.all(p_WT[:2] >= xy.min(axis=0) - 0.2) and np.all(p_WT[:2] <= xy.max(axis=0) + 0.2)
        direction = (p_WC - p_WT) / np.linalg.norm(p_WC - p_WT)
        np.testing.assert_allclose(direction, VIEW_DIRECTION, atol=1e-12)
    d_one = np.linalg.norm(np.subtract(*scene_view(one)))
    d_many = np.linalg.norm(np.subtract(*scene_view(many)))
    assert d_one < d_many
    box = one.objects["box"]
    np.testing.assert_allclose(scene_view(one)[1][:2], box.footprint_W().centroid.coords[0], atol=0.02)
