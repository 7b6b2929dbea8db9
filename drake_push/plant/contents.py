"""Populate a MultibodyPlant from a world: the robot, furniture, obstacles and objects."""

from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant

from drake_push.core import se2
from drake_push.core.objects import SdfShape, furniture_sdf, object_sdf, single_body_sdf
from drake_push.core.world import WorldModel
from drake_push.plant.robot import WamBh280, add_wam_bh280

OBSTACLE_RGBA = (0.5, 0.5, 0.55, 1.0)

PEDESTAL_RGBA = (0.3, 0.3, 0.32, 1.0)



def add_plant_contents(
    plant: MultibodyPlant, world: WorldModel, weld_objects: bool = False, include_objects: bool = True,
    feet: bool = False,
) -> WamBh280:
    """Adds the robot, furniture, obstacles and objects of ``world`` to ``plant`` (unfinalized).

    Furniture and obstacles are welded; objects become free bodies named after
    the scenario's objects (immovable ones, or all with ``weld_objects``, are
    welded at their pose). With ``feet`` (physics mode) the objects stand on
    :func:`~drake_push.core.objects.support_feet`.
    """
    X_WB = world.X_WB
    robot = add_wam_bh280(plant, X_WB)
    parser = Parser(plant)
    if X_WB.translation()[2] > 0.01:  # a pedestal from the floor up to the mounting face
        height = float(X_WB.translation()[2])
        shape = SdfShape("pedestal", "cylinder", (0.12, height))
        (pedestal,) = parser.AddModelsFromString(
            single_body_sdf("robot_pedestal", [shape], PEDESTAL_RGBA, mass=50.0), "sdf")
        X_WP = RigidTransform([*X_WB.translation()[:2], height / 2])
        plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("robot_pedestal", pedestal), X_WP)
    for f in world.furniture:
        (instance,) = parser.AddModelsFromString(furniture_sdf(f.type, f.name), "sdf")
        X_WF = se2.to_transform(f.planar_pose)
        plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(f.name, instance), X_WF)
    for ob in world.obstacles:
        shape = SdfShape("box", "box", tuple(float(v) for v in ob.size))
        box_sdf = single_body_sdf(ob.name, [shape], OBSTACLE_RGBA, mass=10.0)
        (instance,) = parser.AddModelsFromString(box_sdf, "sdf")
        X_WOb = RigidTransform(RotationMatrix.MakeZRotation(ob.yaw), ob.center_W)
        plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(ob.name, instance), X_WOb)
    for obj in world.objects.values() if include_objects else ():
        (instance,) = parser.AddModelsFromString(object_sdf(obj.type, obj.name, feet=feet), "sdf")
        body = plant.GetBodyByName(obj.name, instance)
        X_WO = se2.to_transform(obj.pose, obj.z)
        if obj.movable and not weld_objects:
            plant.SetDefaultFloatingBaseBodyPose(body, X_WO)
        else:
            plant.WeldFrames(plant.world_frame(), body.body_frame(), X_WO)
    return robot
