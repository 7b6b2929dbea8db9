"""Drake LeafSystems: thin adapters of the pure modules (mechanics, planners,
estimators) with named ports, wired into diagrams by :mod:`drake_push.station`.
Every system of the package lives here; each documents its ports (and units)
in a ``.. pydrake_system::`` block.

Layer 4: imports the layers below; the station and the application import it.
"""

from drake_push.systems.camera_estimator import CameraPoseEstimator
from drake_push.systems.contact_sensors import ContactSensors
from drake_push.systems.estimator import ContactPoseEstimator, EstimatorState, ParticleCloudVisualizer
from drake_push.systems.gravity_compensation import GravityCompensation
from drake_push.systems.held_objects import HeldObjects, ObjectPositionsOverride
from drake_push.systems.plan_source import PlanarPoseSource
from drake_push.systems.planar_pose import FramePlanarPose
from drake_push.systems.planner_systems import (
    ClutterGraspPlannerSystem,
    PlannerSystem,
    PushGraspPlannerSystem,
    RemainingPushVisualizer,
    StraightPushPlannerSystem,
)
from drake_push.systems.plant_positions import PlantPositionsAssembler
from drake_push.systems.quasi_static_pusher import PushedObject, QuasiStaticPusher
from drake_push.systems.rearrangement_planner import RearrangementPlannerSystem
from drake_push.systems.rearrangement_source import RearrangedObjects, RearrangementPlanSource
from drake_push.systems.search_planner import SearchPlannerSystem

__all__ = [
    "CameraPoseEstimator",
    "ClutterGraspPlannerSystem",
    "ContactPoseEstimator",
    "ContactSensors",
    "EstimatorState",
    "FramePlanarPose",
    "GravityCompensation",
    "HeldObjects",
    "ObjectPositionsOverride",
    "ParticleCloudVisualizer",
    "PlanarPoseSource",
    "PlannerSystem",
    "PlantPositionsAssembler",
    "PushGraspPlannerSystem",
    "PushedObject",
    "QuasiStaticPusher",
    "RearrangedObjects",
    "RearrangementPlanSource",
    "RearrangementPlannerSystem",
    "RemainingPushVisualizer",
    "SearchPlannerSystem",
    "StraightPushPlannerSystem",
]
