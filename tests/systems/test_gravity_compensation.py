"""GravityCompensation: the actuation that cancels gravity on one model instance's joints."""

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import RevoluteJoint, SpatialInertia, UnitInertia

from drake_push.systems.gravity_compensation import GravityCompensation


def _pendulum(plant: MultibodyPlant, name: str, links: int):
    """A chain of ``links`` actuated revolute joints about y in its own model instance."""
    instance = plant.AddModelInstance(name)
    parent = plant.world_body()
    for i in range(links):
        M = SpatialInertia(1.0 + i, [0.3, 0.0, 0.0], UnitInertia.SolidSphere(0.05).ShiftFromCenterOfMass(
            [-0.3, 0.0, 0.0]))
        body = plant.AddRigidBody(f"{name}_link{i}", instance, M)
        joint = plant.AddJoint(RevoluteJoint(f"{name}_joint{i}", parent.body_frame(), body.body_frame(),
                                             [0.0, 1.0, 0.0]))
        plant.AddJointActuator(f"{name}_motor{i}", joint)
        parent = body
    return instance


def test_actuation_cancels_gravity_on_the_instance_only():
    plant = MultibodyPlant(0.0)
    _pendulum(plant, "other", 1)  # another instance before: its dofs are not ours
    arm = _pendulum(plant, "arm", 2)
    plant.Finalize()
    system = GravityCompensation(plant, arm)
    assert system.get_output_port().size() == 2
    context = system.CreateDefaultContext()
    x = np.array([0.3, -0.4, 1.1, 0.5, 0.2, -0.1])  # [q; v], velocities do not matter
    system.get_input_port().FixValue(context, x)
    u = system.get_output_port().Eval(context)

    plant_context = plant.CreateDefaultContext()
    plant.SetPositionsAndVelocities(plant_context, x)
    tau_g = plant.CalcGravityGeneralizedForces(plant_context)
    dofs = [plant.GetJointByName(f"arm_joint{i}").velocity_start() for i in range(2)]
    # tau_g is the generalized force gravity applies; the actuation is its opposite.
    np.testing.assert_allclose(u, -tau_g[dofs])
    assert np.all(np.abs(u) > 0.1)  # a pendulum off the vertical needs holding up
    # Applied through the plant's actuation input, it removes gravity from the arm's joints.
    B = plant.MakeActuationMatrix()
    u_all = np.zeros(plant.num_actuators())
    u_all[[int(a) for a in plant.GetJointActuatorIndices(arm)]] = u
    np.testing.assert_allclose((tau_g + B @ u_all)[dofs], 0.0, atol=1e-12)
