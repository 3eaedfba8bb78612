"""Headless Chromium (Debian's `chromium`) driven over the DevTools protocol on a pipe
(--remote-debugging-pipe: commands on fd 3, answers and events on fd 4, NUL-terminated JSON),
for the tests of pages the server serves: open a page, evaluate expressions in it, wait for a
condition, take a PNG screenshot, and collect every console error, uncaught exception and
browser log error (network failures, blocked content) the page caused.

Needs nothing beyond the standard library. Every call has a deadline; the browser runs in a
temporary profile and is killed by pid when it is closed.
"""

import base64
import json
import os
import select
import shutil
import subprocess
import tempfile
import time
from typing import List, Optional


class BrowserError(RuntimeError):
    pass


def find_chromium() -> Optional[str]:
    for name in ("chromium", "chromium-browser", "chromium-headless-shell"):
        path = shutil.which(name)
        if path:
            return path
    return None


class HeadlessChromium:
    def __init__(self, binary: str, width: int = 1280, height: int = 800,
                 start_timeout_s: float = 30.0):
        self._profile = tempfile.TemporaryDirectory(prefix="sgalign-chromium-")
        self.log_path = os.path.join(self._profile.name, "chromium.log")
        self._log = open(self.log_path, "w")
        to_browser_r, self._to_browser = os.pipe()
        self._from_browser, from_browser_w = os.pipe()

        def pipes_as_fd_3_and_4():
            os.dup2(to_browser_r, 3)
            os.dup2(from_browser_w, 4)

        # SwiftShader is the software WebGL of Chromium's own build: no GPU needed.
        self._proc = subprocess.Popen(
            [binary, "--headless", "--remote-debugging-pipe", "--no-sandbox",
             "--no-first-run", "--no-default-browser-check", "--disable-extensions",
             "--disable-background-networking", "--disable-sync", "--mute-audio",
             "--disable-dev-shm-usage",  # containers often have a small /dev/shm
             "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
             f"--user-data-dir={self._profile.name}", f"--window-size={width},{height}",
             "about:blank"],
            stdin=subprocess.DEVNULL, stdout=self._log, stderr=subprocess.STDOUT,
            preexec_fn=pipes_as_fd_3_and_4, close_fds=False)
        os.close(to_browser_r)
        os.close(from_browser_w)
        self._buffer = b""
        self._next_id = 0
        self._session: Optional[str] = None
        self.events: List[dict] = []
        self.width, self.height = width, height
        try:
            target = self.call("Target.createTarget", {"url": "about:blank"},
                               timeout_s=start_timeout_s, session=False)["targetId"]
            self._session = self.call("Target.attachToTarget",
                                      {"targetId": target, "flatten": True},
                                      session=False)["sessionId"]
            for domain in ("Page", "Runtime", "Log"):
                self.call(domain + ".enable")
            self.call("Emulation.setDeviceMetricsOverride",
                      {"width": width, "height": height, "deviceScaleFactor": 1,
                       "mobile": False})
        except Exception:
            self.close()
            raise

    # ---- the protocol ----------------------------------------------------------------------

    def _send(self, message: dict) -> None:
        data = json.dumps(message).encode() + b"\0"
        while data:
            written = os.write(self._to_browser, data)
            data = data[written:]

    def _receive(self, deadline: float) -> dict:
        while b"\0" not in self._buffer:
            left = deadline - time.monotonic()
            if left <= 0:
                raise BrowserError("chromium did not answer in time; its log:\n" + self.log())
            ready, _, _ = select.select([self._from_browser], [], [], left)
            if not ready:
                continue
            chunk = os.read(self._from_browser, 1 << 20)
            if not chunk:
                raise BrowserError("chromium closed its pipe; its log:\n" + self.log())
            self._buffer += chunk
        message, self._buffer = self._buffer.split(b"\0", 1)
        return json.loads(message)

    def call(self, method: str, params: Optional[dict] = None, timeout_s: float = 30.0,
             session: bool = True) -> dict:
        """Sends one command and returns its result; events that arrive meanwhile are kept in
        self.events. BrowserError for a protocol error or past the timeout."""
        self._next_id += 1
        message = {"id": self._next_id, "method": method, "params": params or {}}
        if session and self._session:
            message["sessionId"] = self._session
        self._send(message)
        deadline = time.monotonic() + timeout_s
        while True:
            answer = self._receive(deadline)
            if answer.get("id") == self._next_id:
                if "error" in answer:
                    raise BrowserError(f"{method}: {answer['error']}")
                return answer.get("result", {})
            if "method" in answer:
                self.events.append(answer)

    # ---- what a test asks --------------------------------------------------------------------

    def open(self, url: str, timeout_s: float = 30.0) -> None:
        result = self.call("Page.navigate", {"url": url}, timeout_s=timeout_s)
        if result.get("errorText"):
            raise BrowserError(f"cannot open {url}: {result['errorText']}")

    def evaluate(self, expression: str, timeout_s: float = 30.0):
        result = self.call("Runtime.evaluate", {"expression": expression, "returnByValue": True},
                           timeout_s=timeout_s)
        if "exceptionDetails" in result:
            raise BrowserError(f"{expression}: {result['exceptionDetails']}")
        return result["result"].get("value")

    def wait_for(self, expression: str, timeout_s: float, poll_s: float = 0.1):
        """Polls `expression` until it is truthy and returns its value; BrowserError past the
        timeout, with the last value."""
        deadline = time.monotonic() + timeout_s
        value = None
        while time.monotonic() < deadline:
            value = self.evaluate(expression, timeout_s=max(1.0, deadline - time.monotonic()))
            if value:
                return value
            time.sleep(poll_s)
        raise BrowserError(f"waited {timeout_s} s for {expression}; last value {value!r}")

    def screenshot_png(self) -> bytes:
        result = self.call("Page.captureScreenshot", {"format": "png"})
        return base64.b64decode(result["data"])

    def errors(self) -> List[str]:
        """Console errors and assertions, uncaught exceptions and browser log entries of level
        error, in the order they came."""
        found = []
        for event in self.events:
            method, params = event["method"], event.get("params", {})
            if method == "Runtime.consoleAPICalled" and params.get("type") in ("error", "assert"):
                found.append("console.error: " + " ".join(
                    str(a.get("value", a.get("description", ""))) for a in params.get("args", [])))
            elif method == "Runtime.exceptionThrown":
                details = params.get("exceptionDetails", {})
                found.append("exception: " + str(details.get("exception", {}).get(
                    "description", details.get("text", ""))))
            elif method == "Log.entryAdded" and params.get("entry", {}).get("level") == "error":
                entry = params["entry"]
                found.append(f"log ({entry.get('source')}): {entry.get('text')} "
                             f"{entry.get('url', '')}")
        return found

    def log(self) -> str:
        if not self._log.closed:
            self._log.flush()
        with open(self.log_path, errors="replace") as f:
            return f.read()[-4000:]

    def close(self) -> None:
        if self._proc.poll() is None:
            try:
                self._send({"id": self._next_id + 1, "method": "Browser.close", "params": {}})
                self._proc.wait(timeout=10)
            except (OSError, subprocess.TimeoutExpired):
                self._proc.kill()
                self._proc.wait()
        for fd in (self._to_browser, self._from_browser):
            try:
                os.close(fd)
            except OSError:
                pass
        if not self._log.closed:
            self._log.close()
        self._profile.cleanup()

    def __enter__(self) -> "HeadlessChromium":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
