"""Binary contact sensors on the BarrettHand's palm, proximal and distal links."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import QueryObject
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import BasicVector, Context, LeafSystem

from drake_push.core import se2
from drake_push.core.robot_facts import HAND_FRAME_NAME
from drake_push.estimation.geometry import ObjectOutline, signed_distances
from drake_push.estimation.observation import SensorNoise
from drake_push.estimation.sensors import SensorLayout, region_of


class ContactSensors(LeafSystem):
    """Binary contact readings of the hand's sensor patches, sampled at a fixed rate.

    .. pydrake_system::

        name: ContactSensors
        input_ports:
        - query_object
        output_ports:
        - contacts
        - hand_pose

    Input ``query_object``: the SceneGraph's QueryObject. Output ``contacts``:
    S values in {0, 1}, one per sensor patch in ``layout`` order. Output
    ``hand_pose``: the planar pose X_Wh of the hand frame (m, m, rad).
    State: the latest readings (discrete, S), updated every 1 / ``rate_hz`` s.

    A patch reads contact when an object is within ``contact_distance`` (m)
    of it. The 3-D signed-distance query between the hand's collision
    geometry and the objects' says which links are touched; within a touched
    link, the patches whose planar footprint is within ``contact_distance``
    of the object's outline read contact (the witness point's patch if none
    does). Each reading is then flipped with the false-positive or
    false-negative rate, drawn from a generator seeded by (seed, update index),
    so a simulation is reproducible.
    """

    def __init__(self, plant: MultibodyPlant, layout: SensorLayout, object_bodies: dict[str, ObjectOutline],
                 rate_hz: float = 25.0, contact_distance: float = 0.002,
                 noise: SensorNoise | None = None, seed: int = 0) -> None:
        super().__init__()

        self._plant = plant
        self._layout = layout
        self._eps = float(contact_distance)
        self._noise = noise or SensorNoise()
        self._seed = int(seed)
        self._rate = float(rate_hz)
        hand = plant.GetModelInstanceByName("bh280")
        self._hand_geometry = {gid for index in plant.GetBodyIndices(hand)
                               for gid in plant.GetCollisionGeometriesForBody(plant.get_body(index))}
        self._object_geometry: dict = {}
        self._object_frames: dict[str, object] = {}
        for name, outline in object_bodies.items():
            body = plant.GetBodyByName(name)
            self._object_frames[name] = (plant.GetBodyFrameIdOrThrow(body.index()), outline)
            for gid in plant.GetCollisionGeometriesForBody(body):
                self._object_geometry[gid] = name
        palm = plant.GetBodyByName("bh_palm", hand)
        self._palm_frame = plant.GetBodyFrameIdOrThrow(palm.index())
        self._X_PalmH = plant.GetFrameByName(HAND_FRAME_NAME, hand).GetFixedPoseInBodyFrame()
        self._query = self.DeclareAbstractInputPort("query_object", AbstractValue.Make(QueryObject()))
        self._state = self.DeclareDiscreteState(layout.size)
        self.DeclarePeriodicDiscreteUpdateEvent(1.0 / self._rate, 0.0, self._update)
        self.DeclareVectorOutputPort("contacts", BasicVector(layout.size), self._output_contacts,
                                     {self.xd_ticket(), })
        self.DeclareVectorOutputPort("hand_pose", BasicVector(3), self._output_hand_pose)

    @property
    def layout(self) -> SensorLayout:
        return self._layout

    def _X_WH(self, query: QueryObject):
        return query.GetPoseInWorld(self._palm_frame) @ self._X_PalmH

    def read(self, query: QueryObject) -> np.ndarray:
        """The noise-free readings (S,) bool for the scene in ``query``."""
        inspector = query.inspector()
        X_WH = self._X_WH(query)
        X_Wh = se2.from_transform(X_WH, axis=2)
        out = np.zeros(self._layout.size, dtype=bool)
        for pair in query.ComputeSignedDistancePairwiseClosestPoints(self._eps):
            if pair.distance >= self._eps:
                continue
            if pair.id_A in self._hand_geometry and pair.id_B in self._object_geometry:
                g_hand, g_obj, p_G = pair.id_A, pair.id_B, pair.p_ACa
            elif pair.id_B in self._hand_geometry and pair.id_A in self._object_geometry:
                g_hand, g_obj, p_G = pair.id_B, pair.id_A, pair.p_BCb
            else:
                continue
            name = inspector.GetName(g_hand)
            region = region_of(name) or ("palm" if name.endswith("knuckle_collision") else None)
            if region is None or region not in self._layout.regions:
                continue
            patches = self._patches_near(region, query, self._object_geometry[g_obj], X_Wh)
            if not patches.size:  # planar outline misses it: the witness point's patch
                p_H = X_WH.inverse() @ (query.GetPoseInWorld(g_hand) @ p_G)
                patches = np.array([self._layout.patch_of_point(region, np.array([p_H[2], p_H[0]]))])
            out[patches] = True
        return out

    def _patches_near(self, region: str, query: QueryObject, obj: str, X_Wh: np.ndarray) -> np.ndarray:
        frame, outline = self._object_frames[obj]
        X_WO = se2.from_transform(query.GetPoseInWorld(frame))
        d = self._layout.patch_minimum(signed_distances(outline, se2.relative(X_Wh, X_WO)[None],
                                                        self._layout.piece_set, 2 * self._eps))[0]
        r = self._layout.regions.index(region)
        idx = np.arange(r * self._layout.patches, (r + 1) * self._layout.patches)
        return idx[d[idx] < self._eps]

    def _update(self, context: Context, state) -> None:
        query = self._query.Eval(context)
        c = self.read(query)
        step = round(context.get_time() * self._rate)
        rng = np.random.default_rng([self._seed, step])
        flip = rng.random(c.shape) < np.where(c, self._noise.false_negative, self._noise.false_positive)
        state.get_mutable_vector().SetFromVector((c ^ flip).astype(float))

    def _output_contacts(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(context.get_discrete_state_vector().value())

    def _output_hand_pose(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(se2.from_transform(self._X_WH(self._query.Eval(context)), axis=2))
