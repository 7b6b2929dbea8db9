"""ParticleCloudVisualizer: the particle slabs and the mean it draws in Meshcat."""

import numpy as np
import pytest
from pydrake.geometry import Meshcat
from pydrake.systems.analysis import Simulator

from drake_push.core import se2
from drake_push.estimation.geometry import ObjectOutline
from drake_push.systems import ParticleCloudVisualizer


@pytest.fixture(scope="module")
def meshcat():
    return Meshcat()  # binds loopback only


def _X_W(meshcat: Meshcat, path: str) -> np.ndarray:
    """The 4x4 transform last set at ``path``, from Meshcat's msgpack message: "matrix" is an
    array of 16 big-endian doubles (0xcb each), column-major."""
    packed = meshcat._GetPackedTransform(path)
    start = packed.index(b"matrix\xdc\x00\x10") + 9
    body = packed[start:start + 16 * 9]
    assert body[::9] == b"\xcb" * 16
    return np.frombuffer(b"".join(body[9 * i + 1:9 * i + 9] for i in range(16)), ">f8").reshape(4, 4).T


@pytest.mark.parametrize("outline", [ObjectOutline(radius=0.04),
                                     ObjectOutline(np.array([[-0.03, -0.02], [0.03, -0.02],
                                                             [0.03, 0.02], [-0.03, 0.02]]))],
                         ids=["disk", "box"])
def test_publishes_the_first_particles_and_the_mean(meshcat, outline):
    meshcat.Delete()
    n, z, height = 5, 0.7, 0.1
    system = ParticleCloudVisualizer(meshcat, outline, n_particles=n, z=z, height=height, period=0.1,
                                     n_draw=3, path="/cloud")
    assert [meshcat.HasPath(f"/cloud/p{i}") for i in range(n)] == [True] * 3 + [False] * 2
    assert meshcat.HasPath("/cloud/mean")
    rng = np.random.default_rng(0)
    X_WO = np.column_stack([rng.uniform(-0.5, 0.5, (n, 2)), rng.uniform(-3, 3, n)])
    X_WO_mean = np.array([0.1, 0.2, 0.3])
    simulator = Simulator(system)
    context = simulator.get_mutable_context()
    system.GetInputPort("particles").FixValue(context, X_WO.reshape(-1))
    system.GetInputPort("mean_pose").FixValue(context, X_WO_mean)
    simulator.Initialize()  # the periodic publish at t = 0
    for i in range(3):  # slabs just above the support, the mean at half the object's height
        np.testing.assert_array_equal(_X_W(meshcat, f"/cloud/p{i}"),
                                      se2.to_transform(X_WO[i], z + 0.001).GetAsMatrix4())
    np.testing.assert_array_equal(_X_W(meshcat, "/cloud/mean"),
                                  se2.to_transform(X_WO_mean, z + height / 2).GetAsMatrix4())
