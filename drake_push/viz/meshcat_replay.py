"""One Meshcat per process, recordings, and standalone HTML replays.

``StaticHtml()`` inlines the scene, the recorded animation and Meshcat's
JavaScript into a single file that plays back offline in any browser.
"""

import contextlib
import dataclasses as dc
from collections.abc import Iterator, Sequence
from functools import cache
from pathlib import Path

import numpy as np
from pydrake.geometry import Box, Cylinder, Meshcat, MeshcatParams, Rgba
from pydrake.math import RigidTransform, RotationMatrix

from drake_push.core.objects import ObjectType
from drake_push.core.paths import write_text_atomically


@cache
def get_meshcat() -> Meshcat:
    """The process's Meshcat server (Drake wants one per process); bound to localhost."""
    params = MeshcatParams()
    params.host = "localhost"
    return Meshcat(params)


def write_replay(meshcat: Meshcat, path: str | Path) -> Path:
    """Publish the current recording and write it as a standalone HTML file (atomically)."""
    meshcat.PublishRecording()
    html = meshcat.StaticHtml()
    return write_text_atomically(path, html)


@dc.dataclass
class Replay:
    """Where :func:`recording` wrote its replay (None until it has, or with no file asked for)."""

    path: Path | None = None


@contextlib.contextmanager
def recording(meshcat: Meshcat | None, html: str | Path | None = None) -> Iterator[Replay]:
    """Records Meshcat while the block runs (the diagram advancing) and, with ``html``, writes
    the replay when it ends; with no ``meshcat`` it records nothing."""
    replay = Replay()
    if meshcat is None:
        yield replay
        return
    meshcat.StartRecording(set_visualizations_while_recording=False)
    try:
        yield replay
    finally:
        meshcat.StopRecording()
    if html is not None:
        replay.path = write_replay(meshcat, html)


def fresh_meshcat(meshcat: Meshcat | None = None) -> Meshcat:
    """``meshcat`` (default: the process's), emptied for a new scene."""
    meshcat = meshcat or get_meshcat()
    meshcat.Delete()
    return meshcat


def draw_pose_samples(meshcat: Meshcat, otype: ObjectType, z: float, poses: Sequence[np.ndarray],
                      prefix: str = "uncertainty_samples", alpha: float = 0.15) -> None:
    """Translucent copies of an object of type ``otype`` at planar poses X_WO = (x, y, theta)
    (m, m, rad) on a support at height ``z`` (m): the samples of a pose uncertainty."""
    for n, X in enumerate(poses):
        X_WO = RigidTransform(RotationMatrix.MakeZRotation(X[2]), [X[0], X[1], z])
        for j, part in enumerate(otype.parts):
            shape = Cylinder(part.size[0], part.height) if part.kind == "cylinder" else \
                Box(part.size[0], part.size[1], part.height)
            path = f"{prefix}/{n}/{j}"
            meshcat.SetObject(path, shape, Rgba(*otype.rgba[:3], alpha))
            p_OP = [part.xy[0], part.xy[1], 0.5 * (part.z[0] + part.z[1])]
            meshcat.SetTransform(path, X_WO @ RigidTransform(p_OP))
