"""A LeafSystem that moves objects as the quasi-static pushing model predicts."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import BasicVector, Context, DiscreteValues, LeafSystem

from drake_push.core import se2
from drake_push.core.errors import InputError
from drake_push.core.footprint import Footprint
from drake_push.core.objects import ObjectType
from drake_push.mechanics.calibration import Calibration
from drake_push.mechanics.limit_surface import Pressure, limit_surface
from drake_push.mechanics.pusher import Pusher
from drake_push.mechanics.simulate import simulate_push


@dataclass(frozen=True)
class PushedObject:
    """One object the pusher may move: its footprint (frame O), initial planar
    pose X_WO (x, y, theta), pusher friction, pressure distribution and the
    height of O above the support (for the 3-D poses). ``c`` and ``centre`` (the
    centre of friction in O), where given, replace the pressure's limit surface
    c and centroid: a calibrated object (:meth:`calibrated`)."""

    name: str
    footprint: Footprint
    X_WO: tuple[float, float, float]
    mu_c: float = 0.5
    pressure: Pressure = "uniform"
    z: float = 0.0
    c: float | None = None
    centre: tuple[float, float] | None = None

    @classmethod
    def calibrated(cls, name: str, footprint: Footprint, X_WO: tuple[float, float, float],
                   calibration: Calibration, z: float = 0.0) -> PushedObject:
        """The object with a calibration's centre of friction, c and mu_c
        (``mechanics.calibration``, e.g. from ``drake-push calibrate pushes``)."""
        return cls(name, footprint, X_WO, mu_c=calibration.mu_c, z=z, c=calibration.c,
                   centre=(float(calibration.centre[0]), float(calibration.centre[1])))

    @classmethod
    def of_type(cls, name: str, otype: ObjectType, X_WO: tuple[float, float, float], mu_c: float,
                pressure: Pressure = "uniform", z: float = 0.0, footprint: Footprint | None = None,
                ) -> PushedObject:
        """An object of type ``otype``: its calibrated centre of friction, c and mu_c where it
        has a calibration (``calibration:``), else ``mu_c`` and ``pressure``."""
        fp = otype.footprint() if footprint is None else footprint
        cal = otype.calibrated()
        if cal is None:
            return cls(name, fp, X_WO, mu_c=mu_c, pressure=pressure, z=z)
        return cls(name, fp, X_WO, mu_c=cal.mu_c, z=z, c=cal.c, centre=cal.centre)


class QuasiStaticPusher(LeafSystem):
    """Moves planar objects as a rigid hand pushes them (quasi-static, ellipsoidal
    limit surface), so that a diagram replays what the planners predict.

    .. pydrake_system::

        name: QuasiStaticPusher
        input_ports:
        - hand_pose
        - aperture
        output_ports:
        - object_poses
        - X_WO

    Input ``hand_pose``: planar pose X_Wh (x m, y m, theta rad) of the hand frame h
    (origin at the palm face centre, +x the push direction). Input ``aperture``
    (m, size 1): the preshape parameter handed to ``pusher_for_aperture`` to get
    the hand's footprint; leave it unconnected for a fixed pusher.

    State (discrete, updated every ``period`` s and on forced updates): the planar poses of the N
    objects (3 N), then the hand pose at the previous update (3) and a flag
    (1) saying whether that pose is valid. Each update pushes every object
    along the straight hand motion since the previous update.

    Output ``object_poses``: the planar poses X_WO stacked (3 N; x, y in m, theta in rad).
    Output ``X_WO``: a list of N RigidTransform, the objects' 3-D poses with O
    at height ``z`` of each object, for the plant or a visualizer.
    """

    def __init__(
        self,
        objects: Sequence[PushedObject],
        pusher: Pusher | None = None,
        pusher_for_aperture: Callable[[float], Pusher] | None = None,
        period: float = 0.01,
        max_step: float = 1e-3,
    ) -> None:
        super().__init__()
        if not objects:
            raise InputError("QuasiStaticPusher needs at least one object")
        if (pusher is None) == (pusher_for_aperture is None):
            raise InputError("QuasiStaticPusher: give exactly one of pusher, pusher_for_aperture")
        if not period > 0:
            raise InputError(f"QuasiStaticPusher: period must be positive, got {period}")
        self._objects = tuple(objects)
        self._pusher = pusher
        self._pusher_for_aperture = pusher_for_aperture
        self._cache: dict[float, Pusher] = {}
        self._max_step = max_step
        # Limit surfaces once, not per update.
        self._c = [limit_surface(o.footprint, o.pressure).c if o.c is None else o.c
                   for o in self._objects]
        n = len(self._objects)
        self._n = n
        x0 = np.concatenate([np.asarray(o.X_WO, dtype=float) for o in self._objects]
                            + [np.zeros(4)])
        self._hand_port = self.DeclareVectorInputPort("hand_pose", 3)
        self._aperture_port = self.DeclareVectorInputPort("aperture", 1)
        self._state = self.DeclareDiscreteState(x0)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        # The same update on demand (CalcForcedDiscreteVariableUpdate), for tests and stepping.
        self.DeclareForcedDiscreteUpdateEvent(self._update)
        self.DeclareVectorOutputPort("object_poses", 3 * n, self._calc_poses,
                                     prerequisites_of_calc={self.xd_ticket()})
        self.DeclareAbstractOutputPort("X_WO", lambda: AbstractValue.Make([RigidTransform()] * n),
                                       self._calc_transforms,
                                       prerequisites_of_calc={self.xd_ticket()})

    @property
    def objects(self) -> tuple[PushedObject, ...]:
        return self._objects

    def _current_pusher(self, context: Context) -> Pusher:
        if self._pusher is not None:
            return self._pusher
        if not self._aperture_port.HasValue(context):
            raise InputError("QuasiStaticPusher: the aperture input is not connected")
        a = round(float(self._aperture_port.Eval(context)[0]), 6)
        if a not in self._cache:
            self._cache[a] = self._pusher_for_aperture(a)
        return self._cache[a]

    def _update(self, context: Context, discrete_state: DiscreteValues) -> None:
        x = context.get_discrete_state(self._state).get_value().copy()
        n = self._n
        hand = np.asarray(self._hand_port.Eval(context), dtype=float)
        if x[3 * n + 3] > 0.5 and not np.allclose(hand, x[3 * n:3 * n + 3]):
            prev = x[3 * n:3 * n + 3]
            path = np.stack([prev, hand])
            pusher = self._current_pusher(context)
            for i, obj in enumerate(self._objects):
                r = simulate_push(obj.footprint, pusher, path, x[3 * i:3 * i + 3], mu_c=obj.mu_c,
                                  c=self._c[i], pressure=obj.pressure, centre=obj.centre,
                                  max_step=self._max_step)
                x[3 * i:3 * i + 3] = r.final_poses[0]
        x[3 * n:3 * n + 3] = hand
        x[3 * n + 3] = 1.0
        discrete_state.get_mutable_vector(self._state).set_value(x)

    def _calc_poses(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(context.get_discrete_state(self._state).get_value()[:3 * self._n])

    def _calc_transforms(self, context: Context, output: AbstractValue) -> None:
        x = context.get_discrete_state(self._state).get_value()
        output.set_value([
            se2.to_transform(x[3 * i:3 * i + 3], o.z) for i, o in enumerate(self._objects)])
