"""A particle-filter pose estimator as a Drake system."""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import Box, Cylinder, Rgba
from pydrake.systems.framework import BasicVector, Context, LeafSystem

from drake_push.core import se2
from drake_push.estimation.filters import Belief, ParticleFilter, UpdateInfo
from drake_push.systems.planner_io import ObjectEstimates


@dataclass
class EstimatorState:
    """The estimator's abstract state: belief, the planar hand pose X_Wh at the last update,
    updates done."""

    belief: Belief
    X_Wh_last: np.ndarray | None
    updates: int
    info: UpdateInfo | None = None


class ContactPoseEstimator(LeafSystem):
    """Tracks an object's planar pose from the hand's contact readings with a particle filter
    (conventional or manifold, :mod:`drake_push.estimation.filters`).

    .. pydrake_system::

        name: ContactPoseEstimator
        input_ports:
        - hand_pose
        - contacts
        output_ports:
        - particles
        - weights
        - mean_pose
        - object_estimates

    Input ``hand_pose``: planar X_Wh of the hand frame (m, m, rad). Input
    ``contacts``: S sensor readings (> 0.5 means contact), in the filter's
    sensor-layout order. Output ``particles``: N particle poses X_WO, stacked
    row by row (x, y, theta: m, m, rad; 3N values). Output ``weights``: N
    normalised weights. Output ``mean_pose``: the weighted mean X_WO. Output
    ``object_estimates``: the belief as an :class:`~drake_push.systems.planner_io.ObjectEstimates`
    of ``object_name``, stamped with the update count (what planner systems read).
    State: abstract (the belief and the last hand pose), updated every
    1 / ``rate_hz`` s from ``start_time``: the hand's motion since the last
    update is the control, the readings the observation. The filter's random draws come
    from a generator seeded by (seed, update index).
    """

    def __init__(self, particle_filter: ParticleFilter, initial_belief: Belief, rate_hz: float = 25.0,
                 seed: int = 0, start_time: float = 0.0, object_name: str = "object") -> None:
        super().__init__()
        self._name = str(object_name)
        self._filter = particle_filter
        self._seed = int(seed)
        n = len(initial_belief.weights)
        self._n = n
        self._hand = self.DeclareVectorInputPort("hand_pose", 3)
        self._contacts = self.DeclareVectorInputPort("contacts", particle_filter.observation.size)
        initial = EstimatorState(copy.deepcopy(initial_belief), None, 0)
        self._state = self.DeclareAbstractState(AbstractValue.Make(initial))
        self.DeclarePeriodicUnrestrictedUpdateEvent(1.0 / rate_hz, start_time, self._update)
        ticket = {self.abstract_state_ticket(self._state)}
        self.DeclareVectorOutputPort("particles", BasicVector(3 * n), self._output_particles, ticket)
        self.DeclareVectorOutputPort("weights", BasicVector(n), self._output_weights, ticket)
        self.DeclareVectorOutputPort("mean_pose", BasicVector(3), self._output_mean, ticket)
        self.DeclareAbstractOutputPort("object_estimates", lambda: AbstractValue.Make(ObjectEstimates()),
                                       self._output_estimates, ticket)

    @property
    def particle_filter(self) -> ParticleFilter:
        return self._filter

    def state(self, context: Context) -> EstimatorState:
        return context.get_abstract_state(self._state).get_value()

    def _update(self, context: Context, state) -> None:
        current = self.state(context)
        X_Wh = np.array(self._hand.Eval(context), dtype=float)
        z = np.asarray(self._contacts.Eval(context)) > 0.5
        rng = np.random.default_rng([self._seed, current.updates])
        X_Wh0 = X_Wh if current.X_Wh_last is None else current.X_Wh_last
        belief, info = self._filter.update(current.belief, X_Wh0, X_Wh, z, rng)
        state.get_mutable_abstract_state(self._state).set_value(
            EstimatorState(belief, X_Wh, current.updates + 1, info))

    def _output_particles(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self.state(context).belief.particles.reshape(-1))

    def _output_weights(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self.state(context).belief.weights)

    def _output_mean(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self.state(context).belief.mean())

    def _output_estimates(self, context: Context, output) -> None:
        state = self.state(context)
        output.set_value(ObjectEstimates({self._name: state.belief}, state.updates))


#: The drawn particles (thin blue slabs) and the estimate (a taller green block), for legends.
PARTICLE_RGBA = (0.1, 0.3, 0.95, 0.25)
ESTIMATE_RGBA = (0.1, 0.8, 0.3, 0.35)


class ParticleCloudVisualizer(LeafSystem):
    """Draws a particle cloud and its mean pose in Meshcat (recorded into replays).

    .. pydrake_system::

        name: ParticleCloudVisualizer
        input_ports:
        - particles
        - mean_pose

    Input ``particles``: N planar poses X_WO stacked (3N, m and rad). Input
    ``mean_pose``: the estimate X_WO (3). Each drawn particle is a thin slab of
    the object's outline lying on the support at height ``z`` (m); the mean is
    a taller translucent one. Publishes every ``period`` s; ``n_draw``
    particles (the first of each update's set, which resampling shuffles) are
    drawn, so replays stay small.
    """

    def __init__(self, meshcat, outline, n_particles: int, z: float, height: float, period: float,
                 n_draw: int = 60, path: str = "/particles") -> None:
        super().__init__()

        self._meshcat = meshcat
        self._z = float(z)
        self._path = path
        self._n_draw = min(int(n_draw), int(n_particles))
        self._particles = self.DeclareVectorInputPort("particles", 3 * n_particles)
        self._mean = self.DeclareVectorInputPort("mean_pose", 3)
        if outline.is_disk:
            slab, tall = Cylinder(outline.radius, 0.002), Cylinder(outline.radius, height)
        else:
            size = outline.vertices.max(axis=0) - outline.vertices.min(axis=0)
            slab, tall = Box(size[0], size[1], 0.002), Box(size[0], size[1], height)
        self._height = float(height)
        for i in range(self._n_draw):
            meshcat.SetObject(f"{path}/p{i}", slab, Rgba(*PARTICLE_RGBA))
        meshcat.SetObject(f"{path}/mean", tall, Rgba(*ESTIMATE_RGBA))
        self.DeclarePeriodicPublishEvent(period, 0.0, self._publish)

    @property
    def n_draw(self) -> int:
        """How many particles are drawn per update."""
        return self._n_draw

    def _publish(self, context: Context) -> None:
        t = context.get_time()
        X_WO = np.asarray(self._particles.Eval(context)).reshape(-1, 3)
        for i in range(self._n_draw):
            self._meshcat.SetTransform(f"{self._path}/p{i}", se2.to_transform(X_WO[i], self._z + 0.001), t)
        X_WO_mean = np.asarray(self._mean.Eval(context))
        X_W_mean = se2.to_transform(X_WO_mean, self._z + self._height / 2)
        self._meshcat.SetTransform(f"{self._path}/mean", X_W_mean, t)
