"""What a rearrangement replay shows besides the robot and the objects: the planner's reasoning.

Per action of the plan, under one Meshcat folder named by its caption ("step 2 of 4: sweep
large_box"): the negative goal region the action's planning step was given (translucent
voxels, its surface voxels merged into one mesh), the manipulated object's uncertainty samples
at the action's start (nu[0]) and end (nu[-1]), translucent. Each folder is visible only while
its action plays: :func:`animate_visibility` writes that into the recording (Meshcat's
animation, so the standalone HTML replays it), and :func:`add_caption_overlay` adds the
captions with their times to the replay's HTML page.
"""

from __future__ import annotations

import html as html_lib
import re
from pathlib import Path

import numpy as np
from pydrake.geometry import Meshcat, Rgba

from drake_push.core.paths import write_text_atomically
from drake_push.core.world import WorldModel
from drake_push.planning.rearrangement.action import RearrangementPlan
from drake_push.planning.rearrangement.playback import Timeline
from drake_push.planning.volumes import Volume
from drake_push.viz.meshcat_replay import draw_pose_samples

#: Meshcat folder of the reasoning drawings.
PREFIX = "reasoning"

#: Most voxels drawn per NGR (surface voxels, subsampled evenly beyond this).
MAX_VOXELS = 3000

NGR_RGBA = Rgba(0.85, 0.1, 0.1, 0.25)

#: The 8 corners and 12 triangles of a unit cube centred at the origin.
_CORNERS = np.array([[x, y, z] for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)])
_FACES = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                   [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])


def folder_name(caption: str) -> str:
    """A caption as a Meshcat path element ("/" is the path separator)."""
    return re.sub(r"[^A-Za-z0-9 _.:()-]", "_", caption.replace("/", " of "))


def step_paths(timeline: Timeline, prefix: str = PREFIX) -> list[str]:
    """The Meshcat folder of each action of the timeline."""
    return [f"{prefix}/{k:02d} {folder_name(c)}" for k, c in enumerate(timeline.captions)]


def surface_voxels(volume: Volume, max_voxels: int = MAX_VOXELS) -> np.ndarray:
    """Centres (k, 3) of the volume's voxels with an empty face neighbour, at most ``max_voxels``
    (an even subsample beyond)."""
    occ = np.asarray(volume.occupancy, bool)
    padded = np.pad(occ, 1)
    inner = np.ones_like(occ)
    for axis in range(3):
        for shift in (-1, 1):
            inner &= np.roll(padded, shift, axis=axis)[1:-1, 1:-1, 1:-1]
    centres = volume.grid.centres(occ & ~inner)
    if len(centres) > max_voxels:
        centres = centres[np.linspace(0, len(centres) - 1, max_voxels).astype(int)]
    return centres


def draw_voxels(meshcat: Meshcat, path: str, centres: np.ndarray, h: float, rgba: Rgba = NGR_RGBA) -> None:
    """Cubes of edge ``h`` (m, drawn a little smaller) at ``centres`` (k, 3), as one mesh."""
    if len(centres) == 0:
        return
    k = len(centres)
    vertices = (centres[:, None, :] + 0.9 * h * _CORNERS[None]).reshape(-1, 3)
    faces = (_FACES[None] + 8 * np.arange(k)[:, None, None]).reshape(-1, 3)
    meshcat.SetTriangleMesh(path, vertices.T, faces.T, rgba)


def draw_reasoning(meshcat: Meshcat, world: WorldModel, plan: RearrangementPlan, timeline: Timeline,
                   prefix: str = PREFIX, max_voxels: int = MAX_VOXELS) -> dict[str, list[str]]:
    """Draws, per action, its NGR (from the planning step that chose it) and its object's
    samples nu[0] and nu[-1] under its folder; returns folder -> the paths drawn in it."""
    folders = step_paths(timeline, prefix)
    ngr_of: dict[int, Volume] = {}
    for ps in plan.planning_steps:
        k = next((i for i, a in enumerate(plan.steps) if a is ps.action), None)
        if k is None:  # a copy of the action: match by kind and object
            k = next((i for i, a in enumerate(plan.steps)
                      if a.action == ps.action.action and a.object == ps.action.object), None)
        if k is not None and ps.ngr is not None and ps.ngr.count > 0:
            ngr_of[k] = ps.ngr
    drawn: dict[str, list[str]] = {}
    for k, (action, folder) in enumerate(zip(plan.steps, folders, strict=True)):
        paths = []
        if k in ngr_of:
            vol = ngr_of[k]
            draw_voxels(meshcat, f"{folder}/ngr", surface_voxels(vol, max_voxels), vol.grid.h)
            paths.append(f"{folder}/ngr")
        if action.object is not None and action.object in world.objects and len(action.nu):
            obj = world.objects[action.object]
            z = obj.z
            draw_pose_samples(meshcat, obj.type, z, action.nu[0], prefix=f"{folder}/nu_start", alpha=0.12)
            draw_pose_samples(meshcat, obj.type, z, action.nu[-1], prefix=f"{folder}/nu_end", alpha=0.3)
            paths += [f"{folder}/nu_start", f"{folder}/nu_end"]
        drawn[folder] = paths
    return drawn


def animate_visibility(meshcat: Meshcat, timeline: Timeline, prefix: str = PREFIX) -> None:
    """In the current recording: each action's folder visible from its start to its end only
    (the last one stays visible at the end)."""
    animation = meshcat.get_mutable_recording()
    fps = animation.frames_per_second()
    folders = step_paths(timeline, prefix)
    for k, (folder, (t0, t1)) in enumerate(zip(folders, timeline.steps, strict=True)):
        start = round(t0 * fps)
        if start > 0:
            animation.SetProperty(0, folder, "visible", False)
        animation.SetProperty(start, folder, "visible", True)
        if k < len(folders) - 1:
            animation.SetProperty(max(round(t1 * fps), start + 1), folder, "visible", False)


def add_caption_overlay(path: str | Path, timeline: Timeline, title: str = "") -> Path:
    """Adds a fixed panel to the replay's HTML page listing each action's caption and times."""
    path = Path(path)
    rows = "".join(f"<tr><td>{t0:.1f}&ndash;{t1:.1f} s</td><td>{html_lib.escape(c)}</td></tr>"
                   for c, (t0, t1) in zip(timeline.captions, timeline.steps, strict=True))
    head = f"<b>{html_lib.escape(title)}</b><br>" if title else ""
    panel = ('<div id="rearrangement-captions" style="position:fixed;left:8px;bottom:8px;z-index:10;'
             'background:rgba(255,255,255,0.85);font:12px sans-serif;padding:6px;border-radius:4px">'
             f"{head}<table>{rows}</table></div>")
    text = path.read_text()
    text = text.replace("</body>", panel + "</body>", 1) if "</body>" in text else text + panel
    return write_text_atomically(path, text)
