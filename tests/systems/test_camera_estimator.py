"""The camera pose estimator: on the station's rendered label and depth images of the Fig. 7.1
scene its estimates are within the stated noise model's belief spread of the truth (the
measurement's own error), and through its output port it adds the stated noise."""


import numpy as np
import pytest

from drake_push import DIAGRAMS_DIR
from drake_push.core.robot_facts import WAM_HOME
from drake_push.estimation.camera import BELIEF_SIGMA_XY, estimate_poses
from drake_push.plant.robot import set_hand
from drake_push.scenario.resolve import load_world
from drake_push.station import make_station
from drake_push.systems.camera_estimator import CameraPoseEstimator, depth_camera_of, render_labels

TRUTH = {"can": [1.08, -0.2, 0.0], "A": [0.83, -0.47, -0.17], "B": [0.8, 0.3, 0.4]}


@pytest.fixture(scope="module")
def rendered():
    world = load_world(DIAGRAMS_DIR / "feedback_fig7_1.yaml")
    diagram, station = make_station(world, mode="kinematic")
    context = diagram.CreateDefaultContext()
    pc = station.plant.CreateDefaultContext()
    set_hand(station.plant, pc, station.robot, 0.0, 0.0)
    q = np.concatenate([WAM_HOME, station.plant.GetPositions(pc, station.robot.hand)])
    diagram.GetInputPort("robot_positions").FixValue(context, q)
    poses = np.concatenate([TRUTH[n] for n in station.object_names])
    diagram.GetInputPort("object_poses").FixValue(context, poses)
    labels = diagram.GetOutputPort("camera_label_image").Eval(context)
    depth = diagram.GetOutputPort("camera_depth_image").Eval(context)
    return world, station, labels, depth


def test_rendered_estimates_are_within_the_stated_measurement_error(rendered):
    world, station, labels, depth = rendered
    cam = depth_camera_of(station.camera)
    ids = render_labels(station.plant, station.scene_graph, station.object_names)
    assert sorted(ids) == sorted(station.object_names) and len(set(ids.values())) == 3
    objs = {n: (ids[n], world.objects[n].type, world.objects[n].z, world.objects[n].pose) for n in ids}
    est = estimate_poses(np.asarray(labels.data).squeeze(-1), np.asarray(depth.data).squeeze(-1), cam, objs)
    assert set(est) == {"can", "A", "B"}
    for n, X in est.items():
        assert np.hypot(*(X[:2] - TRUTH[n][:2])) < BELIEF_SIGMA_XY, n
    assert abs(est["A"][2] - TRUTH["A"][2]) < 0.01  # the box's axis; round objects keep the prior
    # an object the camera does not see is left out
    hidden = dict(objs, ghost=(999, world.objects["B"].type, world.objects["B"].z, np.zeros(3)))
    lab, dep = np.asarray(labels.data).squeeze(-1), np.asarray(depth.data).squeeze(-1)
    assert "ghost" not in estimate_poses(lab, dep, cam, hidden)


def test_the_system_reports_noisy_beliefs_after_the_prior(rendered):
    world, station, labels, depth = rendered
    ids = render_labels(station.plant, station.scene_graph, station.object_names)
    est = CameraPoseEstimator(world, depth_camera_of(station.camera), ids, seed=3, prior_until=1.0)
    context = est.CreateDefaultContext()
    est.GetInputPort("label_image").FixValue(context, labels)
    est.GetInputPort("depth_image").FixValue(context, depth)
    prior = est.GetOutputPort("object_estimates").Eval(context)
    assert np.allclose(prior.beliefs["A"].particles[0], world.objects["A"].pose)  # the scenario's
    assert len(prior.beliefs["A"].particles) == world.objects["A"].samples
    context.SetTime(2.0)
    seen = est.GetOutputPort("object_estimates").Eval(context)
    assert seen.stamp == 2000
    a = seen.beliefs["A"]
    assert len(a.particles) == 10 and np.hypot(*(a.particles[0][:2] - TRUTH["A"][:2])) < 0.03
    again = est.GetOutputPort("object_estimates").Eval(context.Clone())
    assert np.array_equal(again.beliefs["A"].particles, a.particles)  # one answer per time
