"""A self-contained static HTML page of a Meshcat scene, written atomically.

The page inlines Meshcat's viewer script (``meshcat/viewer/dist/main.min.js``, shipped
with the meshcat package) and every scene command as base64 text that the page decodes
and replays in order, so it loads from a file with no server and no network. A live
viewer takes the page from its Meshcat server instead (``static_html()``); both embed
the same commands.
"""

from __future__ import annotations

import contextlib
import html
import os
import secrets
from collections.abc import Iterable, Iterator
from pathlib import Path

import meshcat

from wristdyn.exceptions import SpecError

#: the Meshcat viewer script the page inlines
MESHCAT_JS = Path(meshcat.__file__).resolve().parent / "viewer" / "dist" / "main.min.js"
#: bytes of page text around the script and the commands (head, styles, loader)
PAGE_OVERHEAD = 1200
#: bytes per embedded command besides its base64 text (quotes, comma, newline)
PER_COMMAND_OVERHEAD = 4

_HEAD = """<!DOCTYPE html>
<html>
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
body {{ margin: 0; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<script>
"""
_LOADER_START = """
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
var wristdynCommands = [
"""
_LOADER_END = """];
(function () {
  for (var i = 0; i < wristdynCommands.length; i++) {
    var s = atob(wristdynCommands[i]);
    var bytes = new Uint8Array(s.length);
    for (var k = 0; k < s.length; k++) { bytes[k] = s.charCodeAt(k); }
    viewer.handle_command_bytearray(bytes);
  }
  wristdynCommands = null;
  window.wristdynLoaded = true;
})();
</script>
</body>
</html>
"""


def viewer_script() -> str:
    """The Meshcat viewer script, safe to inline in a <script> element."""
    try:
        text = MESHCAT_JS.read_text(encoding="utf-8")
    except OSError as exc:
        raise SpecError(f"cannot read the Meshcat viewer script {MESHCAT_JS}: {exc}") from None
    return text.replace("</script", "<\\/script")


def script_size() -> int:
    """Bytes of the inlined viewer script [B]."""
    return MESHCAT_JS.stat().st_size


def page_chunks(title: str, commands: Iterable[str]) -> Iterator[str]:
    """The page text, piece by piece.

    title: page title; commands: base64 text of each packed Meshcat command, in order
    """
    yield _HEAD.format(title=html.escape(title))
    yield viewer_script()
    yield _LOADER_START
    for c in commands:
        yield f'"{c}",\n'
    yield _LOADER_END


def write_atomic(path: str | os.PathLike[str], chunks: Iterable[str]) -> Path:
    """Write text to ``path`` atomically: into a temporary file beside it, then renamed.

    path: the target file; chunks: its text, piece by piece
    On any error the target is left as it was and the temporary file is removed.
    Returns the resolved path.
    """
    target = Path(path).resolve()
    if not target.parent.is_dir():
        raise SpecError(f"cannot write {target}: folder {target.parent} does not exist")
    tmp = target.with_name(f".{target.name}.{secrets.token_hex(6)}.tmp")
    try:
        with open(tmp, "w", encoding="utf-8", newline="\n") as fh:
            for chunk in chunks:
                fh.write(chunk)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
    return target
