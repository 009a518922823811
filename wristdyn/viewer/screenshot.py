"""A PNG of the viewer, taken by headless Chromium from the viewer's static page.

Regenerate the picture in the docs with

    python -m wristdyn.viewer.screenshot --out docs/viewer_wrist.png

It shows the spherical wrist at q = (Y, Z, X) = (0.5, 0.45, −0.55) rad holding itself
against gravity with the least tendon tensions (every T ≥ 0):

    min Σ T   s.t.   −Rᵀ T = g(q),  T ≥ 0       (g(q): Pinocchio's gravity torques)

so some tendons carry load (grey → red with tension) and the others are slack (dashed
cyan). Works with ``WRISTDYN_NO_VIEWER=1`` (no server is needed).
"""

from __future__ import annotations

import argparse
import io
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin
from PIL import Image

from wristdyn.viewer.browser import HeadlessChromium
from wristdyn.viewer.page import write_atomic
from wristdyn.viewer.rig_viewer import RigViewer
from wristdyn.viewer.style import TensionStyle

#: the pose of the docs picture (Y, Z, X) [rad]
DOC_POSE = (0.5, 0.45, -0.55)
#: largest PNG written [B]; larger screenshots are reduced to a 256-colour palette
MAX_PNG_BYTES = 300_000

_HIDE_CONTROLS = (
    "(function(){var g=document.querySelectorAll('.dg');"
    "for(var i=0;i<g.length;i++){g[i].style.display='none';} return g.length;})()"
)


def _write_png_atomic(path: Path, png: bytes) -> Path:
    target = path.resolve()
    tmp = target.with_name(f".{target.name}.tmp")
    try:
        tmp.write_bytes(png)
        tmp.replace(target)
    finally:
        if tmp.exists():
            tmp.unlink()
    return target


def png_of_page(html_file: Path, width: int = 1000, height: int = 750) -> bytes:
    """Screenshot [PNG bytes] of a static viewer page once its scene is loaded.

    html_file: the page; width, height: viewport [px]
    """
    with HeadlessChromium(width=width, height=height) as chrome:
        chrome.navigate(html_file.resolve().as_uri())
        chrome.wait_until("window.wristdynLoaded === true")
        chrome.evaluate(_HIDE_CONTROLS)
        time.sleep(0.3)  # a few animation frames for the renderer
        return chrome.screenshot()


def shrink(png: bytes, max_bytes: int = MAX_PNG_BYTES) -> bytes:
    """The PNG as is if small enough, else reduced to a 256-colour palette."""
    if len(png) <= max_bytes:
        return png
    img = Image.open(io.BytesIO(png)).convert("RGB").quantize(colors=256)
    out = io.BytesIO()
    img.save(out, format="PNG", optimize=True)
    return out.getvalue()


def screenshot_viewer(viewer: RigViewer, out: Path, width: int = 1000, height: int = 750) -> Path:
    """Write a PNG of a viewer's current scene (through its static page) to ``out``.

    viewer: the viewer; out: the .png file; width, height: image size [px]
    """
    with tempfile.TemporaryDirectory(prefix="wristdyn-shot-") as tmp:
        page = Path(tmp) / "scene.html"
        write_atomic(page, [viewer.static_html()])
        png = shrink(png_of_page(page, width, height))
    return _write_png_atomic(out, png)


def gravity_holding_tensions(viewer: RigViewer, q: Sequence[float]) -> np.ndarray:
    """Least tensions T ≥ 0 [N] holding the rig at rest at q [rad] (module docstring)."""
    assert viewer.drive is not None
    model = viewer.rig.model
    g = pin.computeGeneralizedGravity(model, model.createData(), np.asarray(q, dtype=float))
    return viewer.drive.coupling.least_pretension(np.asarray(g, dtype=float), t_min=0.0)


def doc_picture(out: Path) -> Path:
    """The docs picture: the wrist at :data:`DOC_POSE` holding itself up (module docstring)."""
    viewer = RigViewer("spherical_wrist_3dof", mode="offline", style=TensionStyle(t_max=1.5))
    tension = gravity_holding_tensions(viewer, DOC_POSE)
    viewer.show_pose(DOC_POSE, tension=tension)
    viewer.set_camera((1.0, -1.25, 0.55), distance=0.75 * viewer.view_size)
    return screenshot_viewer(viewer, out)


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: ``python -m wristdyn.viewer.screenshot [--out FILE]``."""
    p = argparse.ArgumentParser(description="PNG of the wrist in the viewer")
    p.add_argument("--out", default="docs/viewer_wrist.png", help="PNG file to write")
    args = p.parse_args(argv)
    path = doc_picture(Path(args.out))
    print(f"wrote {path} ({path.stat().st_size} bytes)")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
