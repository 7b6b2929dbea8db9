"""Build the Drake diagram of a scenario: plant, scene graph, robot, furniture,
objects, and optionally a Meshcat visualizer.

Two object modes (``simulation.object_mode`` in the scenario):

* ``kinematic``: nothing is integrated. The robot's joint positions and the
  objects' planar poses come in on input ports (from plan sources and the
  quasi-static pusher) and are turned into geometry poses, so SceneGraph
  queries and Meshcat show exactly what the planner predicts.
* ``physics``: the objects are free bodies of a discrete MultibodyPlant with
  point contact between all bodies (the objects stand on small feet around their bases, so their
  support friction resists turning); the arm and hand joints are PD-controlled
  (implicit, inside the plant's SAP solver) to follow desired states, with
  feed-forward gravity compensation.

:func:`add_station` adds everything to a caller's DiagramBuilder and returns
the handles to connect to; :func:`make_station` wraps it in its own Diagram
with exported, named ports.

Layer 4, the top of the diagram layer: imports ``scenario``, ``systems`` and the layers below.
"""

import dataclasses as dc

import numpy as np
from pydrake.geometry import (
    MakeRenderEngineVtk,
    Meshcat,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    RenderEngineVtkParams,
    Role,
    SceneGraph,
)
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlant
from pydrake.multibody.tree import JointActuatorIndex, PdControllerGains
from pydrake.systems.framework import Diagram, DiagramBuilder, InputPort, OutputPort
from pydrake.systems.primitives import ConstantVectorSource, MatrixGain, SharedPointerSystem, TrajectorySource
from pydrake.systems.rendering import MultibodyPositionToGeometryPose
from pydrake.systems.sensors import CameraConfig, RgbdSensor

from drake_push.core.robot_facts import HAND_ACTUATED_JOINT_NAMES
from drake_push.core.world import Camera, WorldModel, scene_view
from drake_push.plant.contents import add_plant_contents
from drake_push.plant.robot import WamBh280
from drake_push.plant.trajectory import desired_state_selector
from drake_push.scenario.physics import check_physics_step
from drake_push.systems.gravity_compensation import GravityCompensation
from drake_push.systems.plant_positions import PlantPositionsAssembler

#: PD gains of the joints in physics mode (stiff enough to track, gentle enough to be stable).
ARM_GAINS = PdControllerGains(p=800.0, d=80.0)

HAND_GAINS = PdControllerGains(p=5.0, d=0.5)


@dc.dataclass
class Station:
    """Handles into a station added to a DiagramBuilder."""

    world: WorldModel
    plant: MultibodyPlant
    scene_graph: SceneGraph
    robot: WamBh280
    mode: str
    object_names: list[str]  # movable objects, in the order of the object-pose vectors
    #: kinematic mode: robot joint positions in (arm then hand, plant order), and
    #: planar object poses in (x, y, theta per object).
    robot_positions_input: InputPort | None = None
    object_poses_input: InputPort | None = None
    #: physics mode: desired arm and hand states (positions then velocities).
    arm_desired_state_input: InputPort | None = None
    hand_desired_state_input: InputPort | None = None
    visualizer: MeshcatVisualizer | None = None
    #: The scenario's camera (an RgbdSensor rendering with VTK), if it has one.
    camera: RgbdSensor | None = None

    @property
    def query_object_output(self) -> OutputPort:
        return self.scene_graph.get_query_output_port()

    #: kinematic mode: the poses of all bodies, from the assembled positions.
    kinematic_body_poses: OutputPort | None = None

    @property
    def body_poses_output(self) -> OutputPort:
        """Poses X_WB of every body (std::vector<RigidTransform>, indexed by BodyIndex)."""
        if self.kinematic_body_poses is not None:
            return self.kinematic_body_poses
        return self.plant.get_body_poses_output_port()

    def initial_object_poses(self) -> np.ndarray:
        """Planar start poses of the movable objects, stacked (3 per object)."""
        return np.concatenate([self.world.objects[n].pose for n in self.object_names]) \
            if self.object_names else np.zeros(0)

    def object_heights(self) -> list[float]:
        return [self.world.objects[n].z for n in self.object_names]


def add_station(
    builder: DiagramBuilder,
    world: WorldModel,
    meshcat: Meshcat | None = None,
    mode: str | None = None,
) -> Station:
    """Adds the station of ``world`` to ``builder`` and returns its handles."""
    sim = world.scenario.simulation
    mode = mode or sim.object_mode
    if mode == "kinematic":
        # The plant is only a model here (geometry, kinematics), not a system of the
        # diagram: a discrete plant in the diagram would step its contact solver on a
        # state nobody uses. SceneGraph takes the geometry poses from the robot's and
        # objects' input ports (via _make_kinematic); a SharedPointerSystem keeps the
        # plant alive as long as the diagram.

        plant = SharedPointerSystem.AddToBuilder(builder, MultibodyPlant(0.0))
        scene_graph = builder.AddNamedSystem("scene_graph", SceneGraph())
        plant.RegisterAsSourceForSceneGraph(scene_graph)
    else:  # a step too large for the scene is refused here too (a kinematic scenario run in physics)
        check_physics_step(world, world.scenario.name or "<scenario>")
        plant, scene_graph = AddMultibodyPlant(sim.plant, builder)
    robot = add_plant_contents(plant, world, feet=mode == "physics")
    object_names = [o.name for o in world.objects.values() if o.movable]
    if mode == "physics":
        _add_pd_actuators(plant, robot)
    plant.Finalize()
    station = Station(world, plant, scene_graph, robot, mode, object_names)
    if mode == "kinematic":
        _make_kinematic(builder, station)
    else:
        station.arm_desired_state_input = plant.get_desired_state_input_port(robot.arm)
        station.hand_desired_state_input = plant.get_desired_state_input_port(robot.hand)

        for name, instance in (("arm", robot.arm), ("hand", robot.hand)):
            gravity = builder.AddNamedSystem(f"{name}_gravity_compensation",
                                             GravityCompensation(plant, instance))
            builder.Connect(plant.get_state_output_port(), gravity.get_input_port())
            builder.Connect(gravity.get_output_port(), plant.get_actuation_input_port(instance))
    if world.scenario.camera is not None:
        station.camera = _add_camera(builder, station, world.scenario.camera.config, world.camera)
    if meshcat is not None:
        params = MeshcatVisualizerParams(role=Role.kIllustration, publish_period=sim.publish_period)
        station.visualizer = MeshcatVisualizer.AddToBuilder(
            builder, scene_graph.get_query_output_port(), meshcat, params
        )
        p_WC, p_WT = scene_view(world)  # framed on the scene's objects
        meshcat.SetCameraPose(camera_in_world=p_WC, target_in_world=p_WT)
    return station


def _add_camera(builder: DiagramBuilder, station: Station, config: CameraConfig,
                camera: Camera) -> RgbdSensor:
    """An RGB-D camera made from the scenario's CameraConfig, rendered by VTK (works without
    a display), posed where the world model's camera is (the scenario's ``look_at`` applied)."""
    scene_graph = station.scene_graph
    if not scene_graph.HasRenderer(config.renderer_name):
        params = config.renderer_class if isinstance(config.renderer_class, RenderEngineVtkParams) \
            else RenderEngineVtkParams()
        params.default_clear_color = config.background.rgba[:3]
        scene_graph.AddRenderer(config.renderer_name, MakeRenderEngineVtk(params))
    color, depth = config.MakeCameras()
    X_BC = config.X_BC.GetDeterministicValue()
    X_WS = camera.X_WC if X_BC.IsExactlyIdentity() else camera.X_WC @ X_BC.inverse()  # S: sensor body
    sensor = RgbdSensor(parent_id=scene_graph.world_frame_id(), X_PB=X_WS,
                        color_camera=color, depth_camera=depth)
    added = builder.AddNamedSystem("camera", sensor)
    builder.Connect(scene_graph.get_query_output_port(), added.query_object_input_port())
    return added


def _add_pd_actuators(plant: MultibodyPlant, robot: WamBh280) -> None:
    """PD-controlled actuators on every arm joint and on the hand's independent joints."""
    for names, instance, gains in ((robot.arm_joint_names, robot.arm, ARM_GAINS),
                                   (HAND_ACTUATED_JOINT_NAMES, robot.hand, HAND_GAINS)):
        # (GetJointActuatorIndices needs a finalized plant, so scan all actuators.)
        actuators = [plant.get_joint_actuator(JointActuatorIndex(i)) for i in range(plant.num_actuators())]
        existing = {a.joint().index(): a for a in actuators if a.model_instance() == instance}
        for name in names:
            joint = plant.GetJointByName(name, instance)
            actuator = existing.get(joint.index()) or plant.AddJointActuator(f"{name}_actuator", joint)
            actuator.set_controller_gains(gains)


def _make_kinematic(builder: DiagramBuilder, station: Station) -> None:
    plant = station.plant
    assembler = builder.AddNamedSystem("plant_positions", PlantPositionsAssembler(
        plant, [station.robot.arm, station.robot.hand], station.object_names, station.object_heights()))
    to_pose = builder.AddNamedSystem("positions_to_poses", MultibodyPositionToGeometryPose(plant))
    builder.Connect(assembler.GetOutputPort("plant_positions"), to_pose.get_input_port())
    builder.Connect(to_pose.get_output_port(),
                    station.scene_graph.get_source_pose_port(plant.get_source_id()))
    station.robot_positions_input = assembler.GetInputPort("robot_positions")
    station.object_poses_input = assembler.GetInputPort("object_poses")
    station.kinematic_body_poses = assembler.GetOutputPort("body_poses")


def make_station(world: WorldModel, meshcat: Meshcat | None = None, mode: str | None = None
                 ) -> tuple[Diagram, Station]:
    """The station as its own Diagram with exported ports.

    Kinematic mode inputs: ``robot_positions``, ``object_poses``. Physics mode
    inputs: ``arm_desired_state``, ``hand_desired_state``; output ``plant_state``
    and ``contact_results``. Both: outputs ``query_object`` and ``body_poses``, and
    ``camera_rgb_image``, ``camera_depth_image`` (m, float) and ``camera_label_image``
    when the scenario has a camera.
    """
    builder = DiagramBuilder()
    station = add_station(builder, world, meshcat, mode)
    if station.mode == "kinematic":
        builder.ExportInput(station.robot_positions_input, "robot_positions")
        builder.ExportInput(station.object_poses_input, "object_poses")
    else:
        builder.ExportInput(station.arm_desired_state_input, "arm_desired_state")
        builder.ExportInput(station.hand_desired_state_input, "hand_desired_state")
        builder.ExportOutput(station.plant.get_state_output_port(), "plant_state")
        builder.ExportOutput(station.plant.get_contact_results_output_port(), "contact_results")
    builder.ExportOutput(station.query_object_output, "query_object")
    builder.ExportOutput(station.body_poses_output, "body_poses")
    if station.camera is not None:
        builder.ExportOutput(station.camera.color_image_output_port(), "camera_rgb_image")
        builder.ExportOutput(station.camera.depth_image_32F_output_port(), "camera_depth_image")
        builder.ExportOutput(station.camera.label_image_output_port(), "camera_label_image")
    diagram = builder.Build()
    diagram.set_name(f"station_{world.scenario.name or 'scenario'}")
    return diagram, station


def connect_robot_trajectory(builder: DiagramBuilder, station: Station, trajectory) -> None:
    """Drives the robot along ``trajectory`` (a PiecewisePolynomial of the robot's positions
    ``[arm, hand]``, e.g. from :func:`drake_push.plant.trajectory.robot_trajectory`) in either mode:
    positions straight into the kinematic station, or desired states (positions and
    their time derivatives) for the PD-controlled joints of the physics station."""
    if station.mode == "kinematic":
        source = builder.AddNamedSystem("plan_source", TrajectorySource(trajectory))
        builder.Connect(source.get_output_port(), station.robot_positions_input)
        return
    plant, robot = station.plant, station.robot
    n_arm, n_hand = plant.num_positions(robot.arm), plant.num_positions(robot.hand)
    n = n_arm + n_hand
    source = builder.AddNamedSystem("plan_source", TrajectorySource(trajectory, output_derivative_order=1))
    for name, instance, offset, port in (("arm", robot.arm, 0, station.arm_desired_state_input),
                                         ("hand", robot.hand, n_arm, station.hand_desired_state_input)):
        gain = builder.AddNamedSystem(f"{name}_desired_state",
                                      MatrixGain(desired_state_selector(plant, instance, offset, n)))
        builder.Connect(source.get_output_port(), gain.get_input_port())
        builder.Connect(gain.get_output_port(), port)


def connect_planner(builder: DiagramBuilder, station: Station, planner) -> None:
    """Wires a planner system (:mod:`drake_push.systems.planner_systems`) to the station, by port
    name: its commands into the station's inputs (kinematic: ``robot_positions``; physics: the
    arm's and hand's desired states), and the arm's measured positions into its
    ``measured_arm_positions`` (physics: the plant's arm state; kinematic: its own command, which
    the kinematic robot follows exactly)."""
    n_arm = station.plant.num_positions(station.robot.arm)
    if station.mode == "kinematic":
        source = planner.GetOutputPort("robot_positions")
        builder.Connect(source, station.robot_positions_input)
    else:
        builder.Connect(planner.GetOutputPort("arm_desired_state"), station.arm_desired_state_input)
        builder.Connect(planner.GetOutputPort("hand_desired_state"), station.hand_desired_state_input)
        source = station.plant.get_state_output_port(station.robot.arm)  # [q; v] of the arm
    select = np.hstack([np.eye(n_arm), np.zeros((n_arm, source.size() - n_arm))])
    gain = builder.AddNamedSystem(f"{planner.get_name()}_measured_arm", MatrixGain(select))
    builder.Connect(source, gain.get_input_port())
    builder.Connect(gain.get_output_port(), planner.GetInputPort("measured_arm_positions"))


def fix_static_objects(builder: DiagramBuilder, station: Station) -> None:
    """Holds every object at its start pose (kinematic mode, when nothing moves them)."""
    poses = ConstantVectorSource(station.initial_object_poses())
    source = builder.AddNamedSystem("static_object_poses", poses)
    builder.Connect(source.get_output_port(), station.object_poses_input)
