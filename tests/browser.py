"""Headless Chromium driven over the DevTools protocol on a pipe (``--remote-debugging-pipe``):
no port, no websocket library. Pages load with the network emulated offline, and every console
error, uncaught exception and failed load (``Log.entryAdded`` at level error) is collected.
"""

from __future__ import annotations

import base64
import fcntl
import json
import os
import select
import shutil
import subprocess
import time
from pathlib import Path

#: Debian's package (``chromium``), or another build under a usual name.
NAMES = ("chromium", "chromium-browser", "google-chrome")
#: After the load event, how long a page may still log: a static page, one that draws with
#: scripts (the plots page's Vega).
SETTLE_S = 0.2
SCRIPTED_SETTLE_S = 2.0


def executable() -> str | None:
    """The Chromium on PATH, if any."""
    return next(filter(None, map(shutil.which, NAMES)), None)


class Browser:
    """One headless Chromium with one tab; ``load`` a page, read its errors, take screenshots."""

    def __init__(self, profile: Path, timeout_s: float = 60.0) -> None:
        chromium = executable()
        if chromium is None:
            raise RuntimeError("chromium not found")
        to_browser, self._write = os.pipe()
        self._read, from_browser = os.pipe()
        # Above 4, so that moving them onto 3 and 4 in the child overwrites neither.
        to_browser, from_browser = (_above(fd, 10) for fd in (to_browser, from_browser))
        self.timeout_s = timeout_s
        # Chromium reads the protocol on fd 3 and writes it on fd 4.
        self._process = subprocess.Popen(
            [
                chromium,
                "--headless",
                "--no-sandbox",  # as root (CI), Chromium refuses to start sandboxed
                "--disable-gpu",
                "--remote-debugging-pipe",
                f"--user-data-dir={profile}",
                "--window-size=1200,1600",
                "--host-resolver-rules=MAP * ~NOTFOUND",
                "about:blank",
            ],
            pass_fds=(3, 4),
            preexec_fn=lambda: (os.dup2(to_browser, 3), os.dup2(from_browser, 4)),
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        os.close(to_browser)
        os.close(from_browser)
        self._buffer = b""
        self._id = 0
        self.events: list[dict] = []
        target = next(
            t["targetId"]
            for t in self.call("Target.getTargets")["targetInfos"]
            if t["type"] == "page"
        )
        self._session = self.call("Target.attachToTarget", targetId=target, flatten=True)[
            "sessionId"
        ]
        for domain in ("Page", "Runtime", "Log", "Network"):
            self.call(f"{domain}.enable", session=True)
        self.call(
            "Network.emulateNetworkConditions",
            session=True,
            offline=True,
            latency=0,
            downloadThroughput=-1,
            uploadThroughput=-1,
        )

    def _send(self, method: str, session: bool, params: dict) -> int:
        self._id += 1
        message = {"id": self._id, "method": method, "params": params}
        if session:
            message["sessionId"] = self._session
        os.write(self._write, json.dumps(message).encode() + b"\0")
        return self._id

    def _next(self, deadline: float) -> dict | None:
        """The next message, or None once ``deadline`` (monotonic) has passed."""
        while b"\0" not in self._buffer:
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([self._read], [], [], left)[0]:
                return None
            chunk = os.read(self._read, 1 << 20)
            if not chunk:
                raise RuntimeError("chromium closed the DevTools pipe")
            self._buffer += chunk
        raw, self._buffer = self._buffer.split(b"\0", 1)
        return json.loads(raw)

    def call(self, method: str, session: bool = False, **params: object) -> dict:
        """Send a command and wait for its result; events that arrive meanwhile are kept."""
        wanted = self._send(method, session, params)
        deadline = time.monotonic() + self.timeout_s
        while (message := self._next(deadline)) is not None:
            if message.get("id") == wanted:
                if "error" in message:
                    raise RuntimeError(f"{method}: {message['error']}")
                return message.get("result", {})
            self.events.append(message)
        raise TimeoutError(f"{method}: no answer in {self.timeout_s} s")

    def load(self, url: str, settle_s: float = SETTLE_S) -> list[str]:
        """Open ``url``, wait for its load event and ``settle_s`` more; its errors, one line
        each."""
        self.events.clear()
        self.call("Page.navigate", session=True, url=url)
        deadline = time.monotonic() + self.timeout_s
        while not any(e.get("method") == "Page.loadEventFired" for e in self.events):
            message = self._next(deadline)
            if message is None:
                raise TimeoutError(f"{url}: not loaded in {self.timeout_s} s")
            self.events.append(message)
        settle = time.monotonic() + settle_s
        while (message := self._next(settle)) is not None:
            self.events.append(message)
        return [line for event in self.events if (line := _error(event))]

    def screenshot(self, path: Path) -> Path:
        """The tab's viewport as a PNG at ``path``."""
        data = self.call("Page.captureScreenshot", session=True, format="png")["data"]
        path.write_bytes(base64.b64decode(data))
        return path

    def close(self) -> None:
        try:
            self._send("Browser.close", False, {})
            self._process.wait(timeout=10)
        except (OSError, subprocess.TimeoutExpired):
            self._process.kill()
            self._process.wait()
        finally:
            os.close(self._write)
            os.close(self._read)


def _above(fd: int, lowest: int) -> int:
    """``fd`` moved to a descriptor of at least ``lowest``."""
    moved = fcntl.fcntl(fd, fcntl.F_DUPFD, lowest)
    os.close(fd)
    return moved


def _error(event: dict) -> str | None:
    """An event's one-line description if it is an error of the page, else None."""
    method, params = event.get("method"), event.get("params", {})
    if method == "Runtime.consoleAPICalled" and params.get("type") in ("error", "assert"):
        text = " ".join(str(a.get("value", a.get("description", ""))) for a in params["args"])
        return f"console.{params['type']}: {text}"
    if method == "Runtime.exceptionThrown":
        details = params["exceptionDetails"]
        return f"exception: {details.get('exception', {}).get('description', details['text'])}"
    if method == "Log.entryAdded" and params["entry"]["level"] == "error":
        entry = params["entry"]
        return f"{entry['source']}: {entry['text']} {entry.get('url', '')}".strip()
    return None
