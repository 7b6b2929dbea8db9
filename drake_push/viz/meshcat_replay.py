"""One Meshcat per process, recordings, and standalone HTML replays.

``StaticHtml()`` inlines the scene, the recorded animation and Meshcat's
JavaScript into a single file that plays back offline in any browser. Every
replay written here opens Meshcat's control panel (play, pause, the time
scrubber) and may carry a :class:`Caption`: a panel naming what is drawn.
"""

import contextlib
import dataclasses as dc
import html as html_lib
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


#: Meshcat draws its world frame W at the origin, under the robot's base: the legend says so.
WORLD_FRAME = ("red / green / blue lines at the origin: the world frame W (x, y, z; 0.5 m)",
               (1.0, 0.3, 0.0, 1.0))


@dc.dataclass(frozen=True)
class Caption:
    """A panel over a replay: a ``title`` (what is shown), ``lines`` of explanation and a
    ``legend`` of (text, rgba) entries, each drawn with a swatch of its colour."""

    title: str
    lines: tuple[str, ...] = ()
    legend: tuple[tuple[str, tuple[float, float, float, float]], ...] = ()


#: Opens Meshcat's control panel (folded away by default) with the animation's play / pause /
#: time controls in view; the long scene tree stays folded.
_OPEN_CONTROLS = ("<script>viewer.gui.open(); if (viewer.gui.__folders.Scene) "
                  "viewer.gui.__folders.Scene.close();</script>")


def caption_html(caption: Caption) -> str:
    """The caption as a fixed panel (top left) of the replay's page."""
    def swatch(rgba) -> str:
        r, g, b = (round(255 * c) for c in rgba[:3])
        return (f'<span style="display:inline-block;width:12px;height:12px;margin-right:5px;'
                f'vertical-align:middle;background:rgba({r},{g},{b},{max(rgba[3], 0.35):.2f});'
                f'border:1px solid #444"></span>')
    rows = "".join(f"<div>{html_lib.escape(line)}</div>" for line in caption.lines)
    rows += "".join(f"<div>{swatch(rgba)}{html_lib.escape(text)}</div>" for text, rgba in caption.legend)
    return ('<div id="replay-caption" style="position:fixed;left:8px;top:8px;z-index:10;max-width:46vw;'
            'background:rgba(255,255,255,0.85);font:12px sans-serif;padding:6px 8px;border-radius:4px">'
            f"<b>{html_lib.escape(caption.title)}</b>{rows}</div>")


def inject_html(page: str, snippet: str) -> str:
    """``page`` with ``snippet`` added at the end of its body."""
    head, sep, tail = page.rpartition("</body>")
    return head + snippet + sep + tail if sep else page + snippet


def write_replay(meshcat: Meshcat, path: str | Path, caption: Caption | None = None) -> Path:
    """Publish the current recording and write it as a standalone HTML file (atomically),
    with its controls open and ``caption`` (if any) over it."""
    meshcat.PublishRecording()
    snippet = _OPEN_CONTROLS + (caption_html(caption) if caption is not None else "")
    return write_text_atomically(path, inject_html(meshcat.StaticHtml(), snippet))


@dc.dataclass
class Replay:
    """Where :func:`recording` wrote its replay (None until it has, or with no file asked for)."""

    path: Path | None = None


@contextlib.contextmanager
def recording(meshcat: Meshcat | None, html: str | Path | None = None,
              caption: Caption | None = None) -> Iterator[Replay]:
    """Records Meshcat while the block runs (the diagram advancing) and, with ``html``, writes
    the replay (with ``caption``) when it ends; with no ``meshcat`` it records nothing. What the
    block's caller adds to ``meshcat.get_mutable_recording()`` before it ends is replayed too."""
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
        replay.path = write_replay(meshcat, html, caption)


def fresh_meshcat(meshcat: Meshcat | None = None) -> Meshcat:
    """``meshcat`` (default: the process's), emptied for a new scene."""
    meshcat = meshcat or get_meshcat()
    meshcat.Delete()
    return meshcat


def _X_WO(X: np.ndarray, z: float) -> RigidTransform:
    """The 3-D pose of an object frame O at planar pose X = (x, y, theta) on a support at height z."""
    return RigidTransform(RotationMatrix.MakeZRotation(float(X[2])), [float(X[0]), float(X[1]), z])


def draw_pose_samples(meshcat: Meshcat, otype: ObjectType, z: float, poses: Sequence[np.ndarray],
                      prefix: str = "uncertainty_samples", alpha: float = 0.15,
                      rgb: Sequence[float] | None = None) -> list[str]:
    """Translucent copies of an object of type ``otype`` (in its colour, or ``rgb``) at planar poses
    X_WO = (x, y, theta) (m, m, rad) on a support at height ``z`` (m): the samples of a pose
    uncertainty. Sample n is the Meshcat folder ``prefix/n`` posed at X_WO (its parts inside it,
    so :func:`animate_pose_samples` can move it); returns those folders."""
    colour = Rgba(*(otype.rgba[:3] if rgb is None else rgb), alpha)
    folders = []
    for n, X in enumerate(poses):
        folder = f"{prefix}/{n}"
        for j, part in enumerate(otype.parts):
            shape = Cylinder(part.size[0], part.height) if part.kind == "cylinder" else \
                Box(part.size[0], part.size[1], part.height)
            meshcat.SetObject(f"{folder}/{j}", shape, colour)
            meshcat.SetTransform(f"{folder}/{j}", RigidTransform([part.xy[0], part.xy[1],
                                                                   0.5 * (part.z[0] + part.z[1])]))
        meshcat.SetTransform(folder, _X_WO(X, z))
        folders.append(folder)
    return folders


def animate_pose_samples(meshcat: Meshcat, folders: Sequence[str], times: np.ndarray, poses: np.ndarray,
                         z: float) -> None:
    """In the current recording: sample folder ``folders[n]`` (from :func:`draw_pose_samples`)
    at planar pose ``poses[n, k]`` at time ``times[k]`` (s), held before the first and after the
    last; e.g. every uncertainty sample along its predicted push."""
    animation = meshcat.get_mutable_recording()
    fps = animation.frames_per_second()
    frames = np.round(np.asarray(times, float) * fps).astype(int)
    for folder, path in zip(folders, poses, strict=True):
        full = folder if folder.startswith("/") else f"/drake/{folder}"
        if frames[0] > 0:
            animation.SetTransform(0, full, _X_WO(path[0], z))
        for frame, X in zip(frames, path, strict=True):
            animation.SetTransform(int(frame), full, _X_WO(X, z))
