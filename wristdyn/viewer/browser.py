"""Headless Chromium driven over the Chrome DevTools protocol (stdlib + websockets).

Used by the viewer's browser test and by the screenshot script: it starts the system's
Chromium (Debian's ``chromium`` package, ``/usr/bin/chromium``) with a fresh profile and
remote debugging on a free local port, opens one page, and offers navigation, script
evaluation, screenshots and the list of URLs the page requested. Nothing is
downloaded; Chromium's background networking is off.

>>> with HeadlessChromium() as chrome:
...     chrome.navigate("http://127.0.0.1:7000/static/")
...     png = chrome.screenshot()
"""

from __future__ import annotations

import base64
import contextlib
import json
import os
import shutil
import subprocess
import tempfile
import time
import urllib.request
from pathlib import Path
from typing import Any

from websockets.sync.client import ClientConnection, connect

from wristdyn.exceptions import SpecError

#: where Debian's chromium package puts the browser
CHROMIUM = "/usr/bin/chromium"
#: flags that make headless Chromium work on a machine with no GPU and no network
FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-dev-shm-usage",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--hide-scrollbars",
    "--mute-audio",
)


def chromium_path() -> str | None:
    """The Chromium executable: ``$WRISTDYN_CHROMIUM``, else /usr/bin/chromium, if present."""
    exe = os.environ.get("WRISTDYN_CHROMIUM", CHROMIUM)
    return exe if Path(exe).exists() else None


class BrowserError(SpecError):
    """Chromium could not be started or a DevTools call failed."""


class HeadlessChromium:
    """One headless Chromium with one page, over the DevTools protocol.

    width, height: viewport size [px]
    executable: the browser (default :func:`chromium_path`)
    timeout: seconds to wait for the browser and for each call [s]
    """

    def __init__(
        self,
        width: int = 1000,
        height: int = 750,
        executable: str | None = None,
        timeout: float = 30.0,
    ) -> None:
        exe = executable or chromium_path()
        if exe is None:
            raise BrowserError(f"no Chromium at {CHROMIUM}; install Debian's chromium package")
        self.timeout = timeout
        self.width, self.height = width, height
        self._profile = tempfile.mkdtemp(prefix="wristdyn-chromium-")
        self._proc = subprocess.Popen(
            [
                exe,
                *FLAGS,
                f"--user-data-dir={self._profile}",
                "--remote-debugging-port=0",
                "--remote-allow-origins=*",
                f"--window-size={width},{height}",
                "about:blank",
            ],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        self._ws: ClientConnection | None = None
        self._stack = contextlib.ExitStack()
        self._next_id = 0
        self.events: list[dict[str, Any]] = []
        try:
            port = self._wait_port()
            self._ws = self._stack.enter_context(
                connect(self._page_ws(port), max_size=None, open_timeout=timeout)
            )
            self.call("Page.enable")
            self.call("Runtime.enable")
            self.call("Network.enable")
            self.call(
                "Emulation.setDeviceMetricsOverride",
                width=width,
                height=height,
                deviceScaleFactor=1,
                mobile=False,
            )
        except BaseException:
            self.close()
            raise

    # ---- start-up ---------------------------------------------------------------------

    def _wait_port(self) -> int:
        marker = Path(self._profile) / "DevToolsActivePort"
        deadline = time.monotonic() + self.timeout
        while time.monotonic() < deadline:
            if self._proc.poll() is not None:
                raise BrowserError(f"Chromium exited at start with status {self._proc.returncode}")
            if marker.exists():
                lines = marker.read_text().split()
                if lines:
                    return int(lines[0])
            time.sleep(0.05)
        raise BrowserError(f"Chromium did not open its DevTools port within {self.timeout} s")

    def _page_ws(self, port: int) -> str:
        deadline = time.monotonic() + self.timeout
        while time.monotonic() < deadline:
            with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=5) as r:
                targets = json.loads(r.read().decode())
            pages = [t for t in targets if t.get("type") == "page"]
            if pages:
                return str(pages[0]["webSocketDebuggerUrl"])
            time.sleep(0.05)
        raise BrowserError("Chromium opened no page")

    # ---- protocol ---------------------------------------------------------------------

    def call(self, method: str, **params: Any) -> dict[str, Any]:
        """Send one DevTools command and return its result (events seen meanwhile are
        kept in :attr:`events`)."""
        if self._ws is None:
            raise BrowserError("the browser is closed")
        self._next_id += 1
        msg_id = self._next_id
        self._ws.send(json.dumps({"id": msg_id, "method": method, "params": params}))
        deadline = time.monotonic() + self.timeout
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise BrowserError(f"DevTools call {method} timed out after {self.timeout} s")
            msg = json.loads(self._ws.recv(timeout=left))
            if msg.get("id") == msg_id:
                if "error" in msg:
                    raise BrowserError(f"DevTools call {method} failed: {msg['error']}")
                return dict(msg.get("result", {}))
            if "method" in msg:
                self.events.append(msg)

    def navigate(self, url: str) -> None:
        """Load a page and wait for its load event."""
        self.events.clear()
        self.call("Page.navigate", url=url)
        self.wait_for_event("Page.loadEventFired")

    def wait_for_event(self, method: str) -> dict[str, Any]:
        """Wait for a DevTools event (one already seen counts)."""
        for ev in self.events:
            if ev["method"] == method:
                return ev
        if self._ws is None:
            raise BrowserError("the browser is closed")
        deadline = time.monotonic() + self.timeout
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise BrowserError(f"no {method} within {self.timeout} s")
            msg = json.loads(self._ws.recv(timeout=left))
            if "method" in msg:
                self.events.append(msg)
                if msg["method"] == method:
                    return msg

    def evaluate(self, expression: str) -> Any:
        """Evaluate JavaScript in the page (promises awaited) and return its JSON value."""
        res = self.call(
            "Runtime.evaluate", expression=expression, returnByValue=True, awaitPromise=True
        )
        if "exceptionDetails" in res:
            raise BrowserError(f"script failed: {res['exceptionDetails']}")
        return res.get("result", {}).get("value")

    def wait_until(self, expression: str, timeout: float | None = None, poll: float = 0.1) -> Any:
        """Evaluate ``expression`` until it is truthy (an exception counts as false);
        returns its value."""
        guarded = (
            f"(function () {{ try {{ return ({expression}); }} catch (e) {{ return false; }} }})()"
        )
        deadline = time.monotonic() + (timeout or self.timeout)
        while True:
            value = self.evaluate(guarded)
            if value:
                return value
            if time.monotonic() > deadline:
                raise BrowserError(f"page never satisfied: {expression}")
            time.sleep(poll)

    def screenshot(self) -> bytes:
        """A PNG of the viewport."""
        res = self.call("Page.captureScreenshot", format="png")
        return base64.b64decode(res["data"])

    def requested_urls(self) -> list[str]:
        """Every URL the page requested since the last navigation."""
        return [
            ev["params"]["request"]["url"]
            for ev in self.events
            if ev["method"] == "Network.requestWillBeSent"
        ]

    # ---- shutdown ---------------------------------------------------------------------

    def close(self) -> None:
        """Close the connection, stop this Chromium and remove its profile."""
        if self._ws is not None:
            self._ws = None
            with contextlib.suppress(Exception):
                self._stack.close()
        if self._proc.poll() is None:
            self._proc.terminate()
            try:
                self._proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self._proc.kill()
                self._proc.wait(timeout=10)
        shutil.rmtree(self._profile, ignore_errors=True)

    def __enter__(self) -> HeadlessChromium:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
