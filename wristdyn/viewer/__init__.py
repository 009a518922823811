"""Meshcat viewer of the rigs: URDF visuals, joint axes, AXIS_xyz, tendons by tension.

:class:`RigViewer` draws a rig (a live Meshcat server, or offline with
``WRISTDYN_NO_VIEWER=1``), shows poses, plays traces and writes self-contained static
pages; ``wristdyn view`` is its command line (:mod:`wristdyn.view_cli`).
"""

from wristdyn.viewer.pulleys import Pulley, TendonPath, segments, tendon_paths
from wristdyn.viewer.rig_viewer import (
    MAX_HTML_BYTES,
    NO_VIEWER_ENV,
    ROOT,
    Playback,
    PoseState,
    RigViewer,
    no_viewer,
    tendon_matrix,
)
from wristdyn.viewer.style import TensionStyle

__all__ = [
    "MAX_HTML_BYTES",
    "NO_VIEWER_ENV",
    "ROOT",
    "Playback",
    "PoseState",
    "Pulley",
    "RigViewer",
    "TendonPath",
    "TensionStyle",
    "no_viewer",
    "segments",
    "tendon_matrix",
    "tendon_paths",
]
