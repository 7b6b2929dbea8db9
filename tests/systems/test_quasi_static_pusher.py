import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from drake_push.core.errors import InputError
from drake_push.core.footprint import Circle, Rectangle
from drake_push.mechanics.calibration import Calibration
from drake_push.mechanics.pusher import Pusher
from drake_push.mechanics.simulate import simulate_push, straight_path
from drake_push.systems.quasi_static_pusher import PushedObject, QuasiStaticPusher

OBJECTS = [PushedObject("can", Circle(0.04), (0.06, 0.01, 0.0), z=0.06),
           PushedObject("box", Rectangle(0.06, 0.04), (0.5, 0.5, 0.3), z=0.02)]


def test_ports_and_initial_outputs():
    dut = QuasiStaticPusher(OBJECTS, pusher=Pusher.palm(0.1))
    assert dut.get_input_port(0).get_name() == "hand_pose"
    assert dut.get_input_port(1).get_name() == "aperture"
    assert dut.GetOutputPort("object_poses").size() == 6
    ctx = dut.CreateDefaultContext()
    poses = dut.GetOutputPort("object_poses").Eval(ctx)
    assert poses == pytest.approx([0.06, 0.01, 0.0, 0.5, 0.5, 0.3])
    X = dut.GetOutputPort("X_WO").Eval(ctx)
    assert len(X) == 2 and X[1].translation() == pytest.approx([0.5, 0.5, 0.02])


def test_discrete_updates_match_the_batched_simulator():
    pusher = Pusher.palm(0.1)
    dut = QuasiStaticPusher(OBJECTS, pusher=pusher)
    ctx = dut.CreateDefaultContext()
    dut.get_input_port(0).FixValue(ctx, [0.0, 0.0, 0.0])
    state = dut.AllocateDiscreteVariables()
    # First update only records the hand pose.
    dut.CalcForcedDiscreteVariableUpdate(ctx, state)
    ctx.SetDiscreteState(state.get_vector(0).get_value())
    for x in np.linspace(0.005, 0.05, 10):
        dut.get_input_port(0).FixValue(ctx, [x, 0.0, 0.0])
        dut.CalcForcedDiscreteVariableUpdate(ctx, state)
        ctx.SetDiscreteState(state.get_vector(0).get_value())
    poses = dut.GetOutputPort("object_poses").Eval(ctx)
    ref = simulate_push(Circle(0.04), pusher, straight_path(np.zeros(3), 0.05), OBJECTS[0].X_WO,
                        mu_c=0.5)
    assert poses[:3] == pytest.approx(ref.final_poses[0], abs=1e-6)
    assert poses[0] == pytest.approx(0.09, abs=1e-6)  # 30 mm of pushing after touching at 20 mm
    assert poses[3:] == pytest.approx([0.5, 0.5, 0.3])  # out of reach: untouched


def test_aperture_input_selects_the_footprint_in_a_diagram():
    calls = []

    def hand(aperture: float) -> Pusher:
        calls.append(aperture)
        return Pusher.two_finger_hand(aperture=aperture)

    builder = DiagramBuilder()
    dut = builder.AddSystem(QuasiStaticPusher(OBJECTS[:1], pusher_for_aperture=hand,
                                              period=0.01))
    traj = PiecewisePolynomial.FirstOrderHold([0.0, 1.0], np.array([[-0.05, 0.1], [0, 0], [0, 0]]))
    src = builder.AddSystem(TrajectorySource(traj))
    builder.Connect(src.get_output_port(), dut.GetInputPort("hand_pose"))
    ap = builder.AddSystem(ConstantVectorSource([0.12]))
    builder.Connect(ap.get_output_port(), dut.GetInputPort("aperture"))
    diagram = builder.Build()
    sim = Simulator(diagram)
    sim.AdvanceTo(1.0)
    ctx = dut.GetMyContextFromRoot(sim.get_context())
    x = dut.GetOutputPort("object_poses").Eval(ctx)
    assert x[0] > 0.1 and abs(x[1] - 0.01) < 0.02
    assert calls == [0.12]  # footprint built once and cached


def test_bad_construction():
    with pytest.raises(InputError):
        QuasiStaticPusher([], pusher=Pusher.palm(0.1))
    with pytest.raises(InputError):
        QuasiStaticPusher(OBJECTS, pusher=Pusher.palm(0.1), pusher_for_aperture=lambda a: None)
    with pytest.raises(InputError):
        QuasiStaticPusher(OBJECTS, pusher=Pusher.palm(0.1), period=0.0)


def test_a_calibrated_object_moves_as_its_calibration_says():
    box = Rectangle(0.06, 0.04)
    cal = Calibration(centre=np.array([0.004, -0.002]), offset=np.array([0.004, -0.002]),
                      c=0.01, c_uniform=0.0135, mu_c=0.2)
    obj = PushedObject.calibrated("box", box, (0.06, 0.012, 0.0), cal, z=0.02)
    assert (obj.mu_c, obj.c, obj.centre) == (0.2, 0.01, (0.004, -0.002))
    pusher = Pusher.probe(0.005)
    dut = QuasiStaticPusher([obj], pusher=pusher)
    ctx = dut.CreateDefaultContext()
    state = dut.AllocateDiscreteVariables()
    for x in (0.0, 0.03):
        dut.get_input_port(0).FixValue(ctx, [x, 0.0, 0.0])
        dut.CalcForcedDiscreteVariableUpdate(ctx, state)
        ctx.SetDiscreteState(state.get_vector(0).get_value())
    got = dut.GetOutputPort("object_poses").Eval(ctx)
    path = np.array([[0.0, 0.0, 0.0], [0.03, 0.0, 0.0]])
    want = simulate_push(box, pusher, path, np.array(obj.X_WO), mu_c=0.2, c=0.01,
                         centre=[0.004, -0.002]).final_poses[0]
    default = simulate_push(box, pusher, path, np.array(obj.X_WO), mu_c=0.2).final_poses[0]
    assert got == pytest.approx(want, abs=1e-12)
    assert not np.allclose(want, default, atol=1e-4)


def test_an_object_types_calibration_reaches_the_diagrams_pusher(tmp_path):
    import yaml

    from drake_push.core.objects import object_type
    from tests.core.test_calibrated import calibration_doc

    path = tmp_path / "box.yaml"
    path.write_text(yaml.safe_dump(calibration_doc()))
    plain = object_type("poptart_box")
    obj = PushedObject.of_type("box", plain.with_calibration(path), (0.0, 0.0, 0.0), 0.5, "rim")
    assert (obj.mu_c, obj.c, obj.pressure) == (0.35, pytest.approx(0.0136), "uniform")
    assert obj.centre == pytest.approx((0.004, -0.003))
    default = PushedObject.of_type("box", plain, (0.0, 0.0, 0.0), 0.5, "rim")
    assert (default.mu_c, default.c, default.centre, default.pressure) == (0.5, None, None, "rim")
