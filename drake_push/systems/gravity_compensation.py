"""Feed-forward gravity compensation for PD-controlled joints of a MultibodyPlant."""

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex
from pydrake.systems.framework import BasicVector, Context, LeafSystem


class GravityCompensation(LeafSystem):
    """The actuation that cancels gravity on one model instance's actuated joints.

    .. pydrake_system::

        name: GravityCompensation
        input_ports:
        - plant_state
        output_ports:
        - actuation

    Input ``plant_state``: the plant's full state [q; v] (rad or m; rad/s or
    m/s); only q matters. Output ``actuation``
    (N m): one value per actuator of ``instance``, in actuator order, to feed the
    plant's actuation input, where it adds to the actuators' implicit PD terms
    (so a stiff but finite PD does not sag under the arm's own weight).
    """

    def __init__(self, plant: MultibodyPlant, instance: ModelInstanceIndex) -> None:
        super().__init__()
        self._plant = plant
        self._scratch = plant.CreateDefaultContext()
        actuators = sorted(plant.GetJointActuatorIndices(instance), key=int)
        self._dofs = np.array([plant.get_joint_actuator(a).joint().velocity_start() for a in actuators])
        self.DeclareVectorInputPort("plant_state", plant.num_multibody_states())
        self.DeclareVectorOutputPort("actuation", len(actuators), self._calc)

    def _calc(self, context: Context, output: BasicVector) -> None:
        self._plant.SetPositionsAndVelocities(self._scratch, self.get_input_port().Eval(context))
        tau_g = self._plant.CalcGravityGeneralizedForces(self._scratch)
        output.SetFromVector(-tau_g[self._dofs])
