"""Playing a whole rearrangement plan: what the hand does per time, and the objects it moves.

* :class:`RearrangementPlanSource` is a thin adapter over the pure
  :class:`~drake_push.planning.rearrangement.playback.Timeline`: per time, the index of the held
  object, of the pushed object, of the running action and the hand's preshape. The robot's
  positions come from the same plan's Motion through Drake's TrajectorySource
  (:func:`drake_push.station.connect_robot_trajectory`).
* :class:`RearrangedObjects` moves the objects in the kinematic station: the pushed object as
  the quasi-static model predicts (:func:`drake_push.mechanics.simulate.simulate_push`, the
  model of :class:`~drake_push.systems.quasi_static_pusher.QuasiStaticPusher`) and the held one
  rigidly with the hand (as :class:`~drake_push.systems.held_objects.HeldObjects`). One system
  keeps both because a plan hands objects between them: a push-grasp pushes an object into the
  hand and then grasps it where the push left it, and neither of those systems takes object
  poses in.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import BasicVector, Context, DiscreteValues, LeafSystem

from drake_push.capture.grasp import held_in_world
from drake_push.core import se2
from drake_push.core.errors import InputError
from drake_push.core.robot_facts import Preshape
from drake_push.core.world import WorldModel
from drake_push.mechanics.limit_surface import limit_surface
from drake_push.mechanics.pusher import Pusher
from drake_push.mechanics.simulate import simulate_push
from drake_push.planning.rearrangement.playback import Timeline
from drake_push.plant.hand import hand_footprint
from drake_push.systems.held_objects import NOTHING, planar_poses, pose_to_vector, vector_to_pose

#: ``pushed`` for "every object the hand meets" (RearrangedObjects).
EVERY = -2

#: Heights of the hand's contact band are rounded to this (m), so footprints are cached.
BAND_STEP = 0.005


class RearrangementPlanSource(LeafSystem):
    """What the hand does to which object while a rearrangement plan plays.

    .. pydrake_system::

        name: RearrangementPlanSource
        output_ports:
        - held
        - pushed
        - step
        - preshape

    ``timeline``: the plan's timeline (:func:`~drake_push.planning.rearrangement.playback.
    rearrangement_motion`); ``object_names``: the order of the object indices.
    Output ``held`` (size 1): the index of the object in the hand, -1 for none. Output
    ``pushed`` (size 1): the index of the object the hand pushes, -1 for none. Output ``step``
    (size 1): the index of the running action in ``plan.steps`` (-1 before the first). Output
    ``preshape`` (size 2): the running segment's spread and proximal flex (rad).
    """

    def __init__(self, timeline: Timeline, object_names: Sequence[str]) -> None:
        super().__init__()
        self._timeline = timeline
        self._index = {n: i for i, n in enumerate(object_names)}
        unknown = {i.object for i in (*timeline.holds, *timeline.pushes)} - set(self._index)
        if unknown:
            raise InputError(f"RearrangementPlanSource: the plan moves unknown objects {sorted(unknown)}")
        self.DeclareVectorOutputPort("held", 1, self._calc_held)
        self.DeclareVectorOutputPort("pushed", 1, self._calc_pushed)
        self.DeclareVectorOutputPort("step", 1, self._calc_step)
        self.DeclareVectorOutputPort("preshape", 2, self._calc_preshape)

    def _of(self, name: str | None) -> float:
        return float(NOTHING if name is None else self._index[name])

    def _calc_held(self, context: Context, output: BasicVector) -> None:
        output.SetAtIndex(0, self._of(self._timeline.held_at(context.get_time())))

    def _calc_pushed(self, context: Context, output: BasicVector) -> None:
        output.SetAtIndex(0, self._of(self._timeline.pushed_at(context.get_time())))

    def _calc_step(self, context: Context, output: BasicVector) -> None:
        output.SetAtIndex(0, float(self._timeline.step_at(context.get_time())))

    def _calc_preshape(self, context: Context, output: BasicVector) -> None:
        p = self._timeline.preshape_at(context.get_time())
        output.SetFromVector([p.spread, p.proximal])


class RearrangedObjects(LeafSystem):
    """Object poses for a kinematic diagram that plays a rearrangement plan.

    .. pydrake_system::

        name: RearrangedObjects
        input_ports:
        - robot_positions
        - held
        - pushed
        - preshape
        output_ports:
        - object_poses
        - object_positions

    Input ``robot_positions`` (rad): arm then hand, as the station's ``robot_positions`` input
    takes them; the hand pose X_WH comes from them by forward kinematics of ``plant``. Inputs
    ``held`` and ``pushed`` (size 1 each): object indices (in ``object_names``) or -1 (none), e.g.
    from :class:`RearrangementPlanSource`; ``pushed`` may also be :data:`EVERY` (-2): the hand
    pushes whichever objects it meets (each against the hand alone), as in a grasp through clutter.
    Input ``preshape`` (size 2): spread and proximal (rad), for
    the hand's pushing footprint.

    State (discrete, updated every ``period`` s and on forced updates): per object [qw, qx, qy,
    qz, x, y, z] of X_WO (7 N), X_HO of the held object (7), the held index (1), the planar hand
    pose h (x m, y m, push direction rad) at the previous update (3) and whether it is valid (1).
    Each update first grasps or releases (a new ``held`` is grasped where it stands or, with
    ``draw_in``, where the closing hand draws it, as PickUp plans it:
    :func:`~drake_push.capture.grasp.held_poses`; a released object stays where the hand left
    it), then pushes the ``pushed`` object(s) (if not held) along
    the hand's straight planar motion since the previous update, with the hand's footprint in
    the band of heights the object spans.

    Output ``object_poses`` (3 N): x, y (m) and yaw (rad) of each O in W. Output
    ``object_positions`` (7 N): X_WO in the plant's free-body layout (quaternion, then m), the
    held object at the current hand pose, for
    :class:`~drake_push.systems.held_objects.ObjectPositionsOverride`.
    """

    def __init__(self, plant: MultibodyPlant, robot, world: WorldModel, object_names: Sequence[str],
                 period: float = 0.01, max_step: float = 1e-3, draw_in: bool = False) -> None:
        super().__init__()
        self._draw_in = draw_in
        if not period > 0:
            raise InputError(f"RearrangedObjects: period must be > 0, got {period}")
        self._plant, self._robot = plant, robot
        self._objects = [world.object(n) for n in object_names]
        self._n = n = len(self._objects)
        self._c = [limit_surface(o.type.footprint(), "uniform").c for o in self._objects]
        self._mu = [float(np.mean(o.type.mu_c)) for o in self._objects]
        self._max_step = max_step
        self._n_arm = plant.num_positions(robot.arm)
        self._scratch = plant.CreateDefaultContext()
        self._pushers: dict[tuple, Pusher | None] = {}
        x0 = np.concatenate([*(pose_to_vector(se2.to_transform(o.pose, o.z)) for o in self._objects),
                             pose_to_vector(RigidTransform()), [NOTHING], np.zeros(4)])
        self._layout = 7 * n  # start of X_HO
        self._state = self.DeclareDiscreteState(x0)
        self.DeclareVectorInputPort("robot_positions", self._n_arm + plant.num_positions(robot.hand))
        self.DeclareVectorInputPort("held", 1)
        self.DeclareVectorInputPort("pushed", 1)
        self.DeclareVectorInputPort("preshape", 2)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclareForcedDiscreteUpdateEvent(self._update)
        self.DeclareVectorOutputPort("object_poses", 3 * n, self._calc_planar)
        self.DeclareVectorOutputPort("object_positions", 7 * n, self._calc_positions)

    def _X_WH(self, context: Context) -> RigidTransform:
        q = self.get_input_port(0).Eval(context)
        self._plant.SetPositions(self._scratch, self._robot.arm, q[:self._n_arm])
        self._plant.SetPositions(self._scratch, self._robot.hand, q[self._n_arm:])
        return self._robot.hand_frame.CalcPoseInWorld(self._scratch)

    def _poses(self, context: Context, x: np.ndarray) -> np.ndarray:
        """(N, 7) X_WO vectors, the held object at the current hand pose."""
        m = self._layout
        poses = x[:m].reshape(self._n, 7).copy()
        held = round(float(x[m + 7]))
        if held != NOTHING:
            poses[held] = pose_to_vector(self._X_WH(context) @ vector_to_pose(x[m:m + 7]))
        return poses

    def _pusher(self, i: int, preshape: Preshape, palm_z: float) -> Pusher | None:
        """The hand's footprint in the heights object ``i`` spans (None: the hand misses them)."""
        lo, hi = self._objects[i].z_range
        band = (round((lo - palm_z) / BAND_STEP) * BAND_STEP, round((hi - palm_z) / BAND_STEP) * BAND_STEP)
        key = (round(preshape.spread, 4), round(preshape.proximal, 4), *band)
        if key not in self._pushers:
            try:
                polygons = hand_footprint(Preshape(key[0], key[1]), band).polygons \
                    if band[0] < band[1] else ()
            except InputError:
                polygons = ()
            self._pushers[key] = Pusher(polygons=polygons, name="hand") if polygons else None
        return self._pushers[key]

    def _update(self, context: Context, discrete_state: DiscreteValues) -> None:
        x = context.get_discrete_state(self._state).get_value().copy()
        m, n = self._layout, self._n
        held = round(float(x[m + 7]))
        wanted = round(float(self.get_input_port(1).Eval(context)[0]))
        if wanted != NOTHING and not 0 <= wanted < n:
            raise InputError(f"RearrangedObjects: held = {wanted}, not an object index (0..{n - 1})")
        X_WH = self._X_WH(context)
        if wanted != held:
            poses = self._poses(context, x)  # releases the old object where the hand is now
            X_HO = RigidTransform() if wanted == NOTHING else X_WH.inverse() @ vector_to_pose(poses[wanted])
            if wanted != NOTHING and self._draw_in:
                X_HO = self._drawn(wanted, X_WH, X_WH @ X_HO, Preshape(*self.get_input_port(3).Eval(context)))
            x[:m] = poses.ravel()
            x[m:m + 7] = pose_to_vector(X_HO)
            x[m + 7] = wanted
        hand = se2.from_transform(X_WH, axis=2)  # h: +x along the palm normal
        pushed = round(float(self.get_input_port(2).Eval(context)[0]))
        moved = x[m + 11] > 0.5 and not np.allclose(hand, x[m + 8:m + 11])
        if pushed != NOTHING and pushed != EVERY and not 0 <= pushed < n:
            raise InputError(f"RearrangedObjects: pushed = {pushed}, not an object index (0..{n - 1}),"
                             f" {NOTHING} or {EVERY}")
        if pushed != NOTHING and moved:
            preshape = Preshape(*self.get_input_port(3).Eval(context))
            for i in range(n) if pushed == EVERY else (pushed,):
                if i != wanted:
                    self._push(i, x, np.stack([x[m + 8:m + 11], hand]), preshape, X_WH.translation()[2])
        x[m + 8:m + 11] = hand
        x[m + 11] = 1.0
        discrete_state.set_value(self._state, x)

    def _drawn(self, i: int, X_WH: RigidTransform, X_WO: RigidTransform, preshape: Preshape
               ) -> RigidTransform:
        """X_HO of object ``i`` (at X_WO) once the hand, closing to ``preshape``, has drawn it in."""
        o = self._objects[i]
        lo, hi = o.z_range
        palm_z = X_WH.translation()[2]
        pose = np.array([*X_WO.translation()[:2], RollPitchYaw(X_WO.rotation()).yaw_angle()])
        try:
            drawn, _ = held_in_world(o.type, se2.from_transform(X_WH, axis=2), pose, preshape,
                                     (lo - palm_z, hi - palm_z))
        except InputError:  # a band the hand's footprint refuses: held where it stands
            return X_WH.inverse() @ X_WO
        return X_WH.inverse() @ se2.to_transform(drawn[0], X_WO.translation()[2])

    def _push(self, i: int, x: np.ndarray, path: np.ndarray, preshape: Preshape, palm_z: float) -> None:
        """Object ``i``'s pose in the state vector ``x``, pushed along the planar hand ``path`` (2, 3)."""
        pusher = self._pusher(i, preshape, palm_z)
        if pusher is None:
            return
        X = vector_to_pose(x[7 * i:7 * i + 7])
        X_WO = np.array([*X.translation()[:2], RollPitchYaw(X.rotation()).yaw_angle()])
        r = simulate_push(self._objects[i].type.footprint(), pusher, path, X_WO, mu_c=self._mu[i],
                          c=self._c[i], max_step=self._max_step)
        x[7 * i:7 * i + 7] = pose_to_vector(se2.to_transform(r.final_poses[0], X.translation()[2]))

    def _calc_planar(self, context: Context, output: BasicVector) -> None:
        poses = self._poses(context, context.get_discrete_state(self._state).get_value())
        output.SetFromVector(planar_poses(poses).ravel())

    def _calc_positions(self, context: Context, output: BasicVector) -> None:
        x = context.get_discrete_state(self._state).get_value()
        output.SetFromVector(self._poses(context, x).ravel())
