"""Barrett WAM 7-DOF + BarrettHand BH-280: the published numbers, as data.

The robot models ``models/wam7/wam7.sdf`` and ``models/bh280/bh280.sdf`` are
generated from these constants by ``tools/gen_robot_models.py``. Here: the DH
table, limits, masses, hand dimensions, the names of bodies, joints and
frames, the hand's coupled joint positions for a preshape, and the arm's
forward kinematics in numpy. Putting the models into a MultibodyPlant is
:mod:`drake_push.plant.robot`.

Frames (all right-handed; monogram names as used in the code):

* ``B_arm`` (``wam_base`` body frame): origin on the base mounting face, +z
  along joint 1's axis. ``X_WB`` in :func:`add_wam_bh280` places it.
* ``D0`` (``wam_dh_frame_0``): DH frame 0, on joint 1's axis at the J1/J2
  intersection, ``WAM_SHOULDER_HEIGHT`` above the mounting face, axes parallel
  to ``B_arm``. The body frame of ``wam_link_i`` *is* DH frame ``i``
  (Spong convention, ``X_{i-1,i} = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``), so
  published COMs and inertias apply unchanged.
* ``F`` (``wam_flange``): DH frame 7, the tool flange, 0.060 m past the wrist
  centre along joint 7's axis.
* ``B_hand`` (``bh_palm`` body frame): the hand's mount face, +z out of the
  palm, x/y in Barrett's convention (finger 3 towards +y, fingers 1/2 at
  x = -/+ Aw). ``X_F_Bhand = Tz(0.012) Rz(+90 deg)`` (12 mm F/T sensor).
* ``H`` (``bh_hand_frame``, the planning hand frame): origin at the centre of
  the palm face, where the knuckle plane (``BH_KNUCKLE_HEIGHT`` above the
  mount face) meets the palm axis; +z is the palm normal (approach
  direction); +x points from finger 3 towards the midpoint of fingers 1 and
  2, so with spread 0 all fingers close in the H x-z plane; y = z x x
  (finger 2 on +y, finger 1 on -y). With this mounting H is parallel to the
  flange frame: ``X_FH = Tz(0.088)``.

Hand joints: the spread joints of fingers 1 and 2 both read 0..pi (0: both
fingers parallel, opposite finger 3; pi/2: T-shape; pi: beside finger 3);
finger 2's spread and each distal flex are coupler constraints
(``drake:mimic``). A discrete plant (any of Drake's SAP approximations, the
default) enforces them when simulated; a continuous plant can still be used
for kinematics (IK, collision checks) but Drake refuses to simulate it.
Kinematic code sets every hand joint with :func:`set_hand`; the hand's 8
joint positions stay in ``q`` (IK should hold them fixed).
"""

from __future__ import annotations

import dataclasses as dc
import math
import re
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from drake_push.core.errors import InputError

__all__ = [
    "BH_A1",
    "BH_A2",
    "BH_A3",
    "BH_AW",
    "BH_D3",
    "BH_DISTAL_LIMITS",
    "BH_DISTAL_MASS",
    "BH_DISTAL_OFFSET",
    "BH_KNUCKLE_HEIGHT",
    "BH_PALM_HEIGHT",
    "BH_PALM_MASS",
    "BH_PALM_RADIUS",
    "BH_PROXIMAL_LIMITS",
    "BH_PROXIMAL_MASS",
    "BH_SPREAD_LIMITS",
    "BH_SPREAD_LINK_MASS",
    "BH_TOTAL_MASS",
    "BH_URL",
    "DISTAL_COUPLING_RATIO",
    "FT_SENSOR_THICKNESS",
    "HAND_ACTUATED_JOINT_NAMES",
    "HAND_BODY_NAMES",
    "HAND_DISTAL_JOINT_NAMES",
    "HAND_FINGER_BODY_NAMES",
    "HAND_FRAME_NAME",
    "HAND_JOINT_NAMES",
    "HAND_PROXIMAL_JOINT_NAMES",
    "HAND_SPREAD_JOINT_NAMES",
    "HAND_TIP_FRAME_NAMES",
    "OPEN_HAND",
    "PACKAGE_NAME",
    "PALM_BODY_NAME",
    "PUSH_PRESHAPE",
    "WAM_BASE_MASS",
    "WAM_DH",
    "WAM_DH0_FRAME_NAME",
    "WAM_FLANGE_FRAME_NAME",
    "WAM_HOME",
    "WAM_JOINT_NAMES",
    "WAM_LINK_COMS",
    "WAM_LINK_INERTIAS",
    "WAM_LINK_MASSES",
    "WAM_LINK_NAMES",
    "WAM_POSITION_LOWER",
    "WAM_POSITION_UPPER",
    "WAM_SHOULDER_HEIGHT",
    "WAM_URL",
    "WAM_VELOCITY_LIMITS",
    "X_FLANGE_HANDBASE",
    "X_HANDBASE_H",
    "DHParams",
    "Preshape",
    "hand_collision_part",
    "hand_positions",
    "wam_forward_kinematics",
]

PACKAGE_NAME = "drake_push"

WAM_URL = f"package://{PACKAGE_NAME}/wam7/wam7.sdf"

BH_URL = f"package://{PACKAGE_NAME}/bh280/bh280.sdf"


def _readonly(values: Sequence[float]) -> np.ndarray:
    array = np.array(values, dtype=float)
    array.flags.writeable = False
    return array


class DHParams(NamedTuple):
    """One row of a Spong DH table: ``T = Rz(theta) Tz(d) Tx(a) Rx(alpha)``."""

    a: float  #: [m]
    alpha: float  #: [rad]
    d: float  #: [m]


#: Spong DH table of the WAM, joint 1 to joint 7 (theta_i = q_i, no offsets).
WAM_DH: tuple[DHParams, ...] = (
    DHParams(0.0, -math.pi / 2, 0.0),
    DHParams(0.0, math.pi / 2, 0.0),
    DHParams(0.045, -math.pi / 2, 0.55),
    DHParams(-0.045, math.pi / 2, 0.0),
    DHParams(0.0, -math.pi / 2, 0.30),
    DHParams(0.0, math.pi / 2, 0.0),
    DHParams(0.0, 0.0, 0.060),
)

#: Height of the J1/J2 intersection (DH frame 0) above the base mounting face [m].
WAM_SHOULDER_HEIGHT = 0.346

#: HERB's wrist force/torque sensor between flange and hand [m].
FT_SENSOR_THICKNESS = 0.012

WAM_LINK_NAMES: tuple[str, ...] = ("wam_base", *(f"wam_link_{i}" for i in range(1, 8)))

WAM_JOINT_NAMES: tuple[str, ...] = tuple(f"wam_joint_{i}" for i in range(1, 8))

WAM_FLANGE_FRAME_NAME = "wam_flange"

WAM_DH0_FRAME_NAME = "wam_dh_frame_0"

WAM_POSITION_LOWER = _readonly([-2.6, -2.0, -2.8, -0.9, -4.76, -1.6, -3.0])  #: [rad]

WAM_POSITION_UPPER = _readonly([2.6, 2.0, 2.8, 3.1, 1.24, 1.6, 3.0])  #: [rad]

#: Joint speed limits used on HERB [rad/s] (symmetric).
WAM_VELOCITY_LIMITS = _readonly([0.75, 0.75, 2.0, 2.0, 2.5, 2.5, 2.5])

WAM_BASE_MASS = 9.9706  #: [kg]

#: Masses of links 1..7 [kg].
WAM_LINK_MASSES = _readonly([10.7677, 3.8749, 1.8023, 2.4002, 0.1238, 0.4180, 0.0686])

#: Centres of mass of links 1..7 in their DH frames [m].
WAM_LINK_COMS = _readonly(
    [
        [-0.00443, 0.12189, -0.00066],
        [-0.00237, 0.03106, 0.01542],
        [-0.03826, 0.20751, 0.00003],
        [0.00553, 0.00007, 0.11928],
        [0.00005, 0.02886, 0.00148],
        [-0.00006, -0.01686, 0.02419],
        [0.00015, 0.00007, -0.00335],
    ]
)

#: Principal moments of inertia about the COM, axes parallel to the DH frame
#: (Ixx, Iyy, Izz) [kg m^2], links 1..7.
WAM_LINK_INERTIAS = _readonly(
    [
        [0.1349, 0.1133, 0.0905],
        [0.0214, 0.0138, 0.0156],
        [0.0591, 0.0032, 0.0593],
        [0.0107, 0.0106, 0.0028],
        [3.7e-4, 1.9e-4, 3.8e-4],
        [5.5e-4, 2.4e-4, 4.5e-4],
        [3.9e-5, 3.9e-5, 7.6e-5],
    ]
)

BH_AW = 0.025  #: spread pivots of fingers 1/2 from the palm axis [m]

BH_A1 = 0.050  #: spread pivot (palm axis for finger 3) to proximal flex joint [m]

BH_A2 = 0.070  #: proximal link, flex joint to distal joint [m]

BH_A3 = 0.050  #: distal link, distal joint to fingertip [m]

#: Fingertip offset normal to the distal link, towards the grasp side [m]
#: (Barrett's D3); the distal link is modelled 2*D3 thick, so the fingertip
#: pad lies D3 from the link's axis.
BH_D3 = 0.0095

#: Fixed bend of the distal link relative to the proximal at zero flex (Barrett's
#: phi3 = 42 deg); it puts the open fingertips 0.158 m from the palm axis and
#: reproduces the published finger spans at 0.5 and 1.0 rad of flex.
BH_DISTAL_OFFSET = math.radians(42.0)

BH_KNUCKLE_HEIGHT = 0.076  #: knuckle plane (palm face) above the mount face [m]

BH_PALM_RADIUS = 0.0445  #: [m]

#: Palm height including the knuckle housings that stand above the palm face [m].
BH_PALM_HEIGHT = 0.090

BH_SPREAD_LIMITS = (0.0, math.pi)  #: [rad], fingers 1 and 2 (mirrored)

BH_PROXIMAL_LIMITS = (0.0, 2.443)  #: [rad] (140 deg)

BH_DISTAL_LIMITS = (0.0, 0.838)  #: [rad] (48 deg)

#: Distal flex = DISTAL_COUPLING_RATIO * proximal flex (TorqueSwitch engaged).
DISTAL_COUPLING_RATIO = 1.0 / 3.0

BH_PALM_MASS = 0.61  #: [kg], includes finger 3's fixed knuckle

BH_SPREAD_LINK_MASS = 0.14  #: [kg], fingers 1 and 2 each

BH_PROXIMAL_MASS = 0.062  #: [kg], each finger

BH_DISTAL_MASS = 0.042  #: [kg], each finger

BH_TOTAL_MASS = BH_PALM_MASS + 2 * BH_SPREAD_LINK_MASS + 3 * (BH_PROXIMAL_MASS + BH_DISTAL_MASS)

PALM_BODY_NAME = "bh_palm"

HAND_FRAME_NAME = "bh_hand_frame"

FINGERS = (1, 2, 3)

HAND_SPREAD_JOINT_NAMES: tuple[str, ...] = (
    "bh_finger_1_spread_joint",
    "bh_finger_2_spread_joint",
)

HAND_PROXIMAL_JOINT_NAMES: tuple[str, ...] = tuple(f"bh_finger_{k}_proximal_joint" for k in FINGERS)

HAND_DISTAL_JOINT_NAMES: tuple[str, ...] = tuple(f"bh_finger_{k}_distal_joint" for k in FINGERS)

HAND_JOINT_NAMES: tuple[str, ...] = (
    HAND_SPREAD_JOINT_NAMES + HAND_PROXIMAL_JOINT_NAMES + HAND_DISTAL_JOINT_NAMES
)

#: The hand's independent degrees of freedom (the others are couplers).
HAND_ACTUATED_JOINT_NAMES: tuple[str, ...] = (
    HAND_SPREAD_JOINT_NAMES[0],
    *HAND_PROXIMAL_JOINT_NAMES,
)

#: Bodies of each finger, from the palm outwards (finger 3's knuckle is part
#: of the palm).
HAND_FINGER_BODY_NAMES: tuple[tuple[str, ...], ...] = (
    ("bh_finger_1_knuckle", "bh_finger_1_proximal", "bh_finger_1_distal"),
    ("bh_finger_2_knuckle", "bh_finger_2_proximal", "bh_finger_2_distal"),
    ("bh_finger_3_proximal", "bh_finger_3_distal"),
)

HAND_BODY_NAMES: tuple[str, ...] = (
    PALM_BODY_NAME,
    *(name for finger in HAND_FINGER_BODY_NAMES for name in finger),
)

#: Frames at the end of each distal link, on its axis (the outermost point
#: of the fingertip when the finger is open).
HAND_TIP_FRAME_NAMES: tuple[str, ...] = tuple(f"bh_finger_{k}_tip" for k in FINGERS)

#: Pose of the hand's mount face in the flange frame: F/T sensor, +90 deg about z.
X_FLANGE_HANDBASE = RigidTransform(RotationMatrix.MakeZRotation(math.pi / 2), [0, 0, 0.012])

#: Pose of the planning hand frame H in the hand's mount-face frame.
X_HANDBASE_H = RigidTransform(
    RotationMatrix.MakeZRotation(-math.pi / 2), [0.0, 0.0, BH_KNUCKLE_HEIGHT]
)

# Collision geometries of the hand are named ``bh_<part>_collision`` with
# <part> one of ``palm`` or ``finger_<k>_<link>``, link in {knuckle, proximal,
# distal}; SceneGraph scopes them as ``<hand model instance>::bh_...``.
_HAND_COLLISION_NAME = re.compile(
    r"(?:.*::)?bh_(?:(palm)|finger_([123])_(knuckle|proximal|distal))_collision"
)


def hand_collision_part(geometry_name: str) -> tuple[int, str] | None:
    """Which part of the hand a collision geometry is, from its (scoped) name.

    Returns ``(finger, link)``: ``(0, "palm")`` for the palm or ``(k, link)``
    with finger k in 1..3 and link in ``knuckle``, ``proximal``, ``distal``
    (finger 3's knuckle block is fixed to the palm body). Returns None for any
    other geometry (arm, scene, hand visuals).
    """
    match = _HAND_COLLISION_NAME.fullmatch(geometry_name)
    if match is None:
        return None
    if match.group(1):
        return 0, "palm"
    return int(match.group(2)), match.group(3)


def _check_range(name: str, value: float, limits: tuple[float, float]) -> float:
    value = float(value)
    tolerance = 1e-9
    if not math.isfinite(value) or not limits[0] - tolerance <= value <= limits[1] + tolerance:
        raise InputError(f"{name} = {value} is outside [{limits[0]}, {limits[1]}] rad")
    return min(max(value, limits[0]), limits[1])


def hand_positions(spread: float, proximal: float | Sequence[float]) -> dict[str, float]:
    """Every hand joint position [rad] for a preshape.

    ``spread`` (0..pi) drives fingers 1 and 2 symmetrically; ``proximal``
    (0..2.443) is one flex for all fingers or one per finger (1, 2, 3); each
    distal flex is ``DISTAL_COUPLING_RATIO`` times its proximal. Raises
    InputError for values outside the joint ranges.
    """
    spread = _check_range("spread", spread, BH_SPREAD_LIMITS)
    values = np.asarray(proximal, dtype=float)
    if values.ndim == 0:
        values = np.full(3, values)
    if values.shape != (3,):
        raise InputError(f"proximal needs 1 or 3 values, got shape {values.shape}")
    flex = [_check_range(f"proximal[{k}]", v, BH_PROXIMAL_LIMITS) for k, v in enumerate(values)]
    positions = dict.fromkeys(HAND_SPREAD_JOINT_NAMES, spread)
    for name, q in zip(HAND_PROXIMAL_JOINT_NAMES, flex, strict=True):
        positions[name] = q
    for name, q in zip(HAND_DISTAL_JOINT_NAMES, flex, strict=True):
        positions[name] = DISTAL_COUPLING_RATIO * q
    return positions


def _dh_transforms(a: float, alpha: float, d: float, theta: np.ndarray) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    ca, sa = math.cos(alpha), math.sin(alpha)
    T = np.zeros((*theta.shape, 4, 4))
    T[..., 0, 0], T[..., 0, 1], T[..., 0, 2], T[..., 0, 3] = c, -s * ca, s * sa, a * c
    T[..., 1, 0], T[..., 1, 1], T[..., 1, 2], T[..., 1, 3] = s, c * ca, -c * sa, a * s
    T[..., 2, 1], T[..., 2, 2], T[..., 2, 3] = sa, ca, d
    T[..., 3, 3] = 1.0
    return T


def wam_forward_kinematics(q: np.ndarray | Sequence[float]) -> np.ndarray:
    """Poses of the flange (DH frame 7) in the base frame from the DH table.

    ``q`` has shape (..., 7); returns homogeneous transforms X_BF of shape
    (..., 4, 4). Pure numpy, vectorised over configurations (IK seeding,
    reachability maps); agrees with the plant's kinematics.
    """
    q = np.asarray(q, dtype=float)
    if q.shape[-1:] != (7,):
        raise InputError(f"WAM configurations need 7 values, got shape {q.shape}")
    X = np.broadcast_to(np.eye(4), (*q.shape[:-1], 4, 4)).copy()
    X[..., 2, 3] = WAM_SHOULDER_HEIGHT
    for i, row in enumerate(WAM_DH):
        X = X @ _dh_transforms(row.a, row.alpha, row.d, q[..., i])
    return X


#: A comfortable arm configuration in front of the robot (elbow up, wrist bent).
WAM_HOME = np.array([0.0, -0.6, 0.0, 2.2, 0.0, 0.2, 0.0])


@dc.dataclass(frozen=True)
class Preshape:
    """BarrettHand preshape: spread (rad, fingers 1/2) and one proximal flex (rad) for all fingers."""

    spread: float = 0.0
    proximal: float = 0.0

    def joint_positions(self) -> dict[str, float]:
        return hand_positions(self.spread, self.proximal)


#: The hand fully open, and the preshape the demos push with (aperture about 0.24 m).
OPEN_HAND = Preshape(0.0, 0.0)

PUSH_PRESHAPE = Preshape(0.0, 0.5)
