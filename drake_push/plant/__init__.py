"""The plant (layer 2): the robot and a world in a Drake ``MultibodyPlant``, the hand's geometry from
its model, IK and collision checks, and the one stage from a plan to the robot's timed joint
trajectory. Imports ``core`` and Drake's multibody, geometry, planning and solvers, never
``pydrake.systems``."""
