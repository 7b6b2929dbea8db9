"""The WAM and BarrettHand in a MultibodyPlant: the parser with the ``drake_push`` package, adding the
arm and hand, setting the hand's coupled joints. The published numbers live in
:mod:`drake_push.core.robot_facts`."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame, ModelInstanceIndex

from drake_push import MODELS_DIR
from drake_push.core.robot_facts import (
    BH_URL,
    HAND_BODY_NAMES,
    HAND_FINGER_BODY_NAMES,
    HAND_FRAME_NAME,
    HAND_JOINT_NAMES,
    HAND_TIP_FRAME_NAMES,
    PALM_BODY_NAME,
    WAM_FLANGE_FRAME_NAME,
    WAM_JOINT_NAMES,
    WAM_LINK_NAMES,
    WAM_URL,
    X_FLANGE_HANDBASE,
    hand_positions,
)

if TYPE_CHECKING:  # a type hint only: the plant layer needs no Drake systems
    from pydrake.systems.framework import Context


def make_parser(plant: MultibodyPlant, model_name_prefix: str = "") -> Parser:
    """Returns a Parser for ``plant`` that resolves ``package://drake_push/...``.

    Further packages can be added through ``parser.package_map()``.
    ``model_name_prefix`` scopes the names of the models it adds.
    """
    parser = Parser(plant, model_name_prefix)
    parser.package_map().AddPackageXml(str(MODELS_DIR / "package.xml"))
    return parser


@dataclass(frozen=True, eq=False)
class WamBh280:
    """The WAM and hand added by :func:`add_wam_bh280`.

    ``base_frame``: arm base mounting face; ``flange_frame``: DH frame 7;
    ``hand_base_frame``: the hand's mount face (``bh_palm`` body frame);
    ``hand_frame``: the planning frame H (see the module docstring);
    ``tip_frames``: fingertips of fingers 1, 2, 3.
    """

    arm: ModelInstanceIndex
    hand: ModelInstanceIndex
    base_frame: Frame
    flange_frame: Frame
    hand_base_frame: Frame
    hand_frame: Frame
    tip_frames: tuple[Frame, Frame, Frame]
    palm_body_name: str = PALM_BODY_NAME
    finger_body_names: tuple[tuple[str, ...], ...] = HAND_FINGER_BODY_NAMES
    hand_body_names: tuple[str, ...] = HAND_BODY_NAMES
    arm_joint_names: tuple[str, ...] = WAM_JOINT_NAMES
    hand_joint_names: tuple[str, ...] = HAND_JOINT_NAMES

    def arm_position_indices(self, plant: MultibodyPlant) -> np.ndarray:
        """Indices of joints 1..7 in the plant's full ``q`` (e.g. IK variables)."""
        return np.array(
            [plant.GetJointByName(n, self.arm).position_start() for n in WAM_JOINT_NAMES]
        )

    def hand_position_indices(self, plant: MultibodyPlant) -> np.ndarray:
        """Indices of the hand joints, in :data:`HAND_JOINT_NAMES` order, in ``q``."""
        return np.array(
            [plant.GetJointByName(n, self.hand).position_start() for n in HAND_JOINT_NAMES]
        )


def add_wam_bh280(
    plant: MultibodyPlant, X_WB: RigidTransform | None = None, prefix: str = ""
) -> WamBh280:
    """Adds a WAM with a BH-280 on its flange to an unfinalized ``plant``.

    The arm's mounting face is welded to the world at ``X_WB`` (identity by
    default) and the hand to the flange at :data:`X_FLANGE_HANDBASE`. The
    model instances are named ``wam7`` and ``bh280``, scoped as
    ``<prefix>::wam7`` when ``prefix`` is given (e.g. two arms). Body, joint
    and frame names are those of the module constants, unique per instance.
    The hand's couplers are only enforced in a discrete plant.
    """
    parser = make_parser(plant, prefix)
    (arm,) = parser.AddModels(url=WAM_URL)
    (hand,) = parser.AddModels(url=BH_URL)
    base_frame = plant.GetFrameByName(WAM_LINK_NAMES[0], arm)
    plant.WeldFrames(
        plant.world_frame(), base_frame, X_WB if X_WB is not None else RigidTransform()
    )
    flange_frame = plant.GetFrameByName(WAM_FLANGE_FRAME_NAME, arm)
    hand_base_frame = plant.GetFrameByName(PALM_BODY_NAME, hand)
    plant.WeldFrames(flange_frame, hand_base_frame, X_FLANGE_HANDBASE)
    tips = tuple(plant.GetFrameByName(name, hand) for name in HAND_TIP_FRAME_NAMES)
    return WamBh280(
        arm=arm,
        hand=hand,
        base_frame=base_frame,
        flange_frame=flange_frame,
        hand_base_frame=hand_base_frame,
        hand_frame=plant.GetFrameByName(HAND_FRAME_NAME, hand),
        tip_frames=tips,  # type: ignore[arg-type]
    )


def set_hand(
    plant: MultibodyPlant,
    context: Context,
    robot: WamBh280,
    spread: float,
    proximal: float | Sequence[float],
) -> None:
    """Sets all hand joints in ``context`` to the preshape of :func:`hand_positions`."""
    for name, q in hand_positions(spread, proximal).items():
        plant.GetJointByName(name, robot.hand).set_angle(context, q)
