"""Capture regions (thesis ch. 2.3): which initial object poses a straight push turns into a grasp.

:mod:`~drake_push.capture.region` builds and queries them on the batched
quasi-static simulator, :mod:`~drake_push.capture.grasp` states the grasp
criterion, :mod:`~drake_push.capture.cache` keeps them on disk.

Layer 3 (pure computation): imports ``core``, ``plant`` and ``mechanics``; no ``pydrake.systems``.
"""

from drake_push.capture.grasp import GraspZone
from drake_push.capture.region import CaptureRegion, RegionSpec, build_capture_region, capture_region

__all__ = ["CaptureRegion", "GraspZone", "RegionSpec", "build_capture_region", "capture_region"]
