"""Headless Chromium driven over the DevTools protocol on a pipe (no driver, no package): open
a page, read what the browser made of it, follow its links, take a screenshot.

Chromium is Debian's package (``make browser`` installs it). ``--remote-debugging-pipe`` makes
it read JSON commands, each ended by a NUL byte, from file descriptor 3 and write the answers
and events to file descriptor 4.
"""

from __future__ import annotations

import base64
import fcntl
import json
import os
import select
import shutil
import subprocess
import tempfile
import time

#: What the page says about itself once loaded: its figures, its links, its width.
PAGE_FACTS = """JSON.stringify({
  title: document.title,
  images: Array.from(document.images).map(i => ({src: i.currentSrc || i.src, complete: i.complete,
    natural: i.naturalWidth, shown: i.getBoundingClientRect().width, right: i.getBoundingClientRect().right})),
  links: Array.from(document.querySelectorAll('a[href]')).map(a => a.href),
  ids: Array.from(document.querySelectorAll('[id]')).map(e => e.id),
  scrollWidth: document.documentElement.scrollWidth, innerWidth: window.innerWidth,
  textWidth: document.body.getBoundingClientRect().width})"""


def chromium_executable():
    """The Chromium binary, or None when it is not installed."""
    return shutil.which("chromium") or shutil.which("chromium-browser")


def _high(fd):
    """``fd`` moved to a number above 4, so that the child's 3 and 4 can be copies of it."""
    moved = fcntl.fcntl(fd, fcntl.F_DUPFD_CLOEXEC, 10)
    os.close(fd)
    return moved


class BrowserError(RuntimeError):
    """Chromium did not answer, or answered with an error."""


class Chromium:
    """One headless Chromium with one page (a tab) of ``width`` x ``height`` CSS pixels."""

    def __init__(self, width=1366, height=768, timeout=60.0):
        exe = chromium_executable()
        if exe is None:
            raise BrowserError("chromium is not installed: run `make browser`")
        self.timeout, self.next_id, self.buffer = timeout, 0, b""
        self.profile = tempfile.mkdtemp(prefix="fbm-chromium-")
        commands_r, self.commands = (_high(fd) for fd in os.pipe())
        self.answers, answers_w = (_high(fd) for fd in os.pipe())

        def pipes():  # in the child: its fd 3 reads our commands, its fd 4 writes the answers
            os.dup2(commands_r, 3)  # (dup2 onto another number makes the copy inheritable)
            os.dup2(answers_w, 4)

        self.proc = subprocess.Popen(
            [exe, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", "--mute-audio",
             "--remote-debugging-pipe", f"--user-data-dir={self.profile}", f"--window-size={width},{height}",
             "about:blank"],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            close_fds=False, preexec_fn=pipes)
        os.close(commands_r)
        os.close(answers_w)
        target = self.send("Target.createTarget", url="about:blank")["targetId"]
        self.session = self.send("Target.attachToTarget", targetId=target, flatten=True)["sessionId"]
        for domain in ("Page.enable", "Runtime.enable"):
            self.send(domain, session=True)
        self.send("Emulation.setDeviceMetricsOverride", session=True, width=width, height=height,
                  deviceScaleFactor=1, mobile=False)

    def _message(self, deadline):
        while b"\0" not in self.buffer:
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([self.answers], [], [], left)[0]:
                raise BrowserError("chromium did not answer in time")
            chunk = os.read(self.answers, 1 << 20)
            if not chunk:
                raise BrowserError("chromium closed its pipe")
            self.buffer += chunk
        raw, self.buffer = self.buffer.split(b"\0", 1)
        return json.loads(raw)

    def send(self, method, session=False, **params):
        """Send a command and return its result (events that come first are kept)."""
        self.next_id += 1
        message = {"id": self.next_id, "method": method, "params": params}
        if session:
            message["sessionId"] = self.session
        os.write(self.commands, json.dumps(message).encode() + b"\0")
        deadline = time.monotonic() + self.timeout
        while True:
            answer = self._message(deadline)
            if answer.get("id") == self.next_id:
                if "error" in answer:
                    raise BrowserError(f"{method}: {answer['error']}")
                return answer["result"]

    def _wait_for(self, event):
        deadline = time.monotonic() + self.timeout
        while True:
            if self._message(deadline).get("method") == event:
                return

    def open(self, url):
        """Navigate to ``url`` and wait for its load event; return Chromium's error text or None."""
        result = self.send("Page.navigate", session=True, url=url)
        if result.get("errorText"):
            return result["errorText"]
        self._wait_for("Page.loadEventFired")
        return None

    def facts(self):
        """:data:`PAGE_FACTS` of the page shown."""
        result = self.send("Runtime.evaluate", session=True, expression=PAGE_FACTS, returnByValue=True)
        return json.loads(result["result"]["value"])

    def screenshot(self, path):
        """The whole page (not only the window) as a PNG."""
        data = self.send("Page.captureScreenshot", session=True, format="png", captureBeyondViewport=True)["data"]
        path.write_bytes(base64.b64decode(data))
        return path

    def close(self):
        try:
            self.send("Browser.close")
        except BrowserError:
            pass
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        for fd in (self.commands, self.answers):
            os.close(fd)
        shutil.rmtree(self.profile, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
