"""Object pose estimates from the station's camera (:mod:`drake_push.estimation.camera`) as a
Drake system, and the two facts of a station's camera it needs (the depth camera's model, the
objects' render labels)."""

from __future__ import annotations

import zlib

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import Role
from pydrake.systems.framework import LeafSystem
from pydrake.systems.sensors import ImageDepth32F, ImageLabel16I

from drake_push.core.uncertainty import object_samples
from drake_push.core.world import WorldModel
from drake_push.estimation.camera import CameraNoise, DepthCamera, estimate_poses
from drake_push.estimation.filters import Belief
from drake_push.systems.planner_io import ObjectEstimates


def depth_camera_of(sensor) -> DepthCamera:
    """The pinhole model and pose in W of an RgbdSensor's depth camera (its parent is the world)."""
    core = sensor.default_depth_render_camera().core()
    info = core.intrinsics()
    X_WD = sensor.default_X_PB().multiply(core.sensor_pose_in_camera_body())
    return DepthCamera(info.focal_x(), info.focal_y(), info.center_x(), info.center_y(), X_WD.GetAsMatrix4())


def render_labels(plant, scene_graph, names: list[str]) -> dict[str, int]:
    """The render label of each named body's perception geometry (its pixels in the label image)."""
    inspector = scene_graph.model_inspector()
    out = {}
    for name in names:
        body = plant.GetBodyByName(name)
        for g in inspector.GetGeometries(plant.GetBodyFrameIdOrThrow(body.index()), Role.kPerception):
            out[name] = int(inspector.GetPerceptionProperties(g).GetProperty("label", "id"))
            break
    return out


class CameraPoseEstimator(LeafSystem):
    """Planar pose estimates of the movable objects from the camera's label and depth images,
    with the stated Gaussian noise model (:class:`~drake_push.estimation.camera.CameraNoise`).
    Objects not seen, and every object before ``prior_until`` (s), get the prior: samples of
    their scenario pose and uncertainty (a scene first known coarsely, as the planner of thesis
    ch. 7 starts). The noise is drawn from a generator seeded by ``seed`` and the context's time,
    so that evaluating the output twice at one time gives one answer. ``stamp`` on the output:
    the time in milliseconds.

    .. pydrake_system::

        name: CameraPoseEstimator
        input_ports:
        - label_image
        - depth_image
        output_ports:
        - object_estimates
    """

    def __init__(self, world: WorldModel, camera: DepthCamera, labels: dict[str, int],
                 noise: CameraNoise | None = None, seed: int = 0, prior_until: float = 0.0) -> None:
        super().__init__()
        self._prior_until = float(prior_until)
        self._world, self._camera, self._labels = world, camera, dict(labels)
        self._noise = noise or CameraNoise()
        self._seed = int(seed)
        self.DeclareAbstractInputPort("label_image", AbstractValue.Make(ImageLabel16I()))
        self.DeclareAbstractInputPort("depth_image", AbstractValue.Make(ImageDepth32F()))
        self.DeclareAbstractOutputPort("object_estimates", lambda: AbstractValue.Make(ObjectEstimates()),
                                       self._calc)

    def estimate(self, labels: np.ndarray, depth: np.ndarray, t: float = 0.0) -> ObjectEstimates:
        """The estimates from raw label and depth arrays at time ``t`` (s)."""
        w = self._world
        objects = {n: (lab, w.objects[n].type, w.objects[n].z, w.objects[n].pose)
                   for n, lab in self._labels.items()}
        seen = {} if t < self._prior_until else estimate_poses(
            np.asarray(labels).squeeze(), np.asarray(depth).squeeze(), self._camera, objects)
        rng = np.random.default_rng([self._seed, zlib.crc32(f"{t:.6f}".encode())])
        beliefs = {}
        for n in self._labels:
            if n in seen:
                X = self._noise.corrupt(seen[n], rng)
                pts = self._noise.belief(X, rng)
            else:
                pts = object_samples(w.objects[n], rng)
            beliefs[n] = Belief(pts, np.full(len(pts), 1.0 / len(pts)))
        return ObjectEstimates(beliefs, round(1e3 * t))

    def _calc(self, context, output) -> None:
        labels = self.get_input_port(0).Eval(context).data
        depth = self.get_input_port(1).Eval(context).data
        output.set_value(self.estimate(labels, depth, context.get_time()))
