#!/usr/bin/env python3
"""The interactive view (`chaplygin simulate|plan --plot OUT.html`) in headless Chromium.

For each case, writes the page with the command line, opens it in headless Chromium
driven over the DevTools protocol (on a pipe: no port, no extra package), and asserts
that the page reports it drew (`<body data-state="drawn">`), that nothing was logged as
an error (console errors, uncaught exceptions, browser log entries of level error), that
it asked for nothing over the network (everything is in the page), and that a screenshot
of it is not blank (the variance of its grey levels, and the share of pixels off the
background). Standard library only.

Without Chromium the test fails when CI is set and is skipped (with a message) otherwise.
The command line is $CHAPLYGIN_CLI, else ${CARGO_TARGET_DIR:-target}/debug/chaplygin.
"""

import base64
import json
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import time
import zlib

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
WIDTH, HEIGHT = 900, 620

# (name, subcommand, request file or inline request)
CASES = [
    ("knife edge on the torus", "simulate", "examples/knife_edge_torus.json"),
    ("rolling sphere on a sphere, planned", "plan", "examples/plan_rolling_sphere_sphere.json"),
    ("rolling disk on the plane", "simulate", "examples/rolling_disk_plane.json"),
    (
        "knife edge on a formula surface",
        "simulate",
        {
            "system": "knife_edge",
            "surface": {"type": "implicit", "phi": "x3 - 0.3*x1^2 + 0.3*x2^2"},
            "start": {"x": [0.0, 0.0, 0.0], "heading": [1.0, 0.0, 0.0]},
            "segments": [
                {"duration": 3.0, "controls": {"speed": 1.0, "turn_rate": 0.5}},
                {"duration": 2.0, "controls": {"speed": 1.0, "turn_rate": -1.0}},
            ],
        },
    ),
]


def chromium():
    for name in ("chromium", "chromium-browser"):
        path = shutil.which(name)
        if path:
            return path
    return None


def decode_png(data):
    """(width, height, rows of grey levels) of an 8-bit RGB or RGBA PNG."""
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError("not a PNG")
    pos, idat, header = 8, b"", None
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos : pos + 4])
        kind = data[pos + 4 : pos + 8]
        body = data[pos + 8 : pos + 8 + length]
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    width, height, depth, colour, _, _, interlace = header
    if depth != 8 or colour not in (2, 6) or interlace:
        raise ValueError(f"unsupported PNG: depth {depth}, colour type {colour}")
    channels = 3 if colour == 2 else 4
    stride = width * channels
    raw = zlib.decompress(idat)
    rows, previous = [], bytearray(stride)
    for y in range(height):
        kind = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1 : (y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - channels] if i >= channels else 0
            b = previous[i]
            c = previous[i - channels] if i >= channels else 0
            if kind == 1:
                line[i] = (line[i] + a) & 255
            elif kind == 2:
                line[i] = (line[i] + b) & 255
            elif kind == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif kind == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                line[i] = (line[i] + pred) & 255
        rows.append([sum(line[x * channels : x * channels + 3]) // 3 for x in range(width)])
        previous = line
    return width, height, rows


class Browser:
    """Headless Chromium on --remote-debugging-pipe (fd 3 in, fd 4 out, NUL-framed JSON)."""

    def __init__(self, exe, profile):
        to_child_r, self.to_child = os.pipe()
        self.from_child, from_child_w = os.pipe()
        # Out of the way of 3 and 4 before the child moves them there.
        hi_r = os.dup2(to_child_r, 100)
        hi_w = os.dup2(from_child_w, 101)
        for fd in (to_child_r, from_child_w):
            os.close(fd)

        def move():
            os.dup2(hi_r, 3)
            os.dup2(hi_w, 4)

        args = [
            exe,
            "--headless",
            "--remote-debugging-pipe",
            "--no-sandbox",
            "--no-first-run",
            "--no-default-browser-check",
            "--disable-extensions",
            "--use-angle=swiftshader",
            "--enable-unsafe-swiftshader",
            f"--window-size={WIDTH + 80},{HEIGHT + 240}",
            f"--user-data-dir={profile}",
            "about:blank",
        ]
        self.process = subprocess.Popen(
            args,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            pass_fds=(3, 4),
            preexec_fn=move,
        )
        os.close(hi_r)
        os.close(hi_w)
        self.buffer = b""
        self.next_id = 0
        self.events = []

    def _read_message(self, deadline):
        while b"\0" not in self.buffer:
            if time.monotonic() > deadline:
                raise TimeoutError("Chromium did not answer in time")
            chunk = os.read(self.from_child, 1 << 20)
            if not chunk:
                raise RuntimeError("Chromium closed the DevTools pipe")
            self.buffer += chunk
        message, self.buffer = self.buffer.split(b"\0", 1)
        return json.loads(message)

    def call(self, method, params=None, session=None, timeout=60):
        self.next_id += 1
        message = {"id": self.next_id, "method": method, "params": params or {}}
        if session:
            message["sessionId"] = session
        os.write(self.to_child, json.dumps(message).encode() + b"\0")
        deadline = time.monotonic() + timeout
        while True:
            reply = self._read_message(deadline)
            if reply.get("id") == self.next_id:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply.get("result", {})
            self.events.append(reply)

    def close(self):
        try:
            self.call("Browser.close", timeout=10)
        except Exception:
            pass
        try:
            self.process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()


def errors_in(events):
    out = []
    for e in events:
        method, params = e.get("method"), e.get("params", {})
        if method == "Runtime.consoleAPICalled" and params.get("type") in ("error", "assert"):
            out.append("console." + params["type"] + ": " + " ".join(
                str(a.get("value", a.get("description", ""))) for a in params.get("args", [])))
        elif method == "Runtime.exceptionThrown":
            d = params.get("exceptionDetails", {})
            out.append("exception: " + str(d.get("exception", {}).get("description", d.get("text"))))
        elif method == "Log.entryAdded" and params.get("entry", {}).get("level") == "error":
            out.append("log: " + params["entry"].get("text", ""))
    return out


def requests_in(events):
    return [
        e["params"]["request"]["url"]
        for e in events
        if e.get("method") == "Network.requestWillBeSent"
        and not e["params"]["request"]["url"].startswith(("file:", "blob:", "data:", "about:"))
    ]


def check_page(browser, page, shot):
    target = browser.call("Target.createTarget", {"url": "about:blank"})["targetId"]
    session = browser.call("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
    for domain in ("Page", "Runtime", "Log", "Network"):
        browser.call(domain + ".enable", session=session)
    browser.events.clear()
    browser.call("Page.navigate", {"url": "file://" + page}, session=session)
    state, deadline = "loading", time.monotonic() + 90
    while state == "loading" and time.monotonic() < deadline:
        time.sleep(0.25)
        state = browser.call(
            "Runtime.evaluate", {"expression": "document.body ? document.body.dataset.state : 'loading'",
                                 "returnByValue": True}, session=session)["result"].get("value")
    # Let anything the first frames log arrive.
    time.sleep(0.5)
    browser.call("Runtime.evaluate", {"expression": "1"}, session=session)
    picture = browser.call("Page.captureScreenshot", {"format": "png"}, session=session)
    png = base64.b64decode(picture["data"])
    with open(shot, "wb") as f:
        f.write(png)
    problems = errors_in(browser.events)
    network = requests_in(browser.events)
    browser.call("Target.closeTarget", {"targetId": target})
    return state, problems, network, png


def main():
    exe = chromium()
    if exe is None:
        message = "chromium is not installed (apt-get install chromium)"
        if os.environ.get("CI"):
            print(f"browser test: FAILED: {message}; CI is set, so it may not be skipped")
            return 1
        print(f"browser test: SKIPPED: {message}")
        return 0
    cli = os.environ.get("CHAPLYGIN_CLI") or os.path.join(
        os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target")), "debug", "chaplygin")
    if not os.path.isabs(cli):
        cli = os.path.join(ROOT, cli)
    if not os.access(cli, os.X_OK):
        print(f"browser test: FAILED: no command line at {cli} (build it: cargo build -p chaplygin-cli)")
        return 1
    passed, failed = 0, 0
    with tempfile.TemporaryDirectory(prefix="chaplygin-browser-") as tmp:
        browser = Browser(exe, os.path.join(tmp, "profile"))
        try:
            for k, (name, command, request) in enumerate(CASES):
                if isinstance(request, dict):
                    path = os.path.join(tmp, f"request-{k}.json")
                    with open(path, "w") as f:
                        json.dump(request, f)
                else:
                    path = os.path.join(ROOT, request)
                page = os.path.join(tmp, f"view-{k}.html")
                run = subprocess.run(
                    [cli, command, path, "--plot", page, "--plot-size", f"{WIDTH}x{HEIGHT}"],
                    capture_output=True, text=True)
                if run.returncode != 0:
                    print(f"FAIL {name}: chaplygin exited {run.returncode}: {run.stderr.strip()}")
                    failed += 1
                    continue
                shot = os.environ.get("CHAPLYGIN_SCREENSHOTS")
                shot = os.path.join(shot, f"view-{k}.png") if shot else os.path.join(tmp, f"view-{k}.png")
                state, problems, network, png = check_page(browser, page, shot)
                width, height, rows = decode_png(png)
                grey = [v for row in rows for v in row]
                mean = sum(grey) / len(grey)
                variance = sum((v - mean) ** 2 for v in grey) / len(grey)
                background = max(set(grey[:: max(1, len(grey) // 5000)]), key=grey.count)
                off = sum(1 for v in grey if abs(v - background) > 24) / len(grey)
                why = []
                if state != "drawn":
                    why.append(f"the page says {state!r}, not 'drawn'")
                why += problems
                why += [f"network request {u}" for u in network]
                # A page of text on white has a variance of a few hundred and a few % of
                # pixels off the background; the drawn surface covers far more.
                if variance < 300 or off < 0.08:
                    why.append(f"the screenshot looks blank: variance {variance:.0f}, {100 * off:.1f}% off the background")
                if why:
                    print(f"FAIL {name}: " + "; ".join(why))
                    failed += 1
                else:
                    size = os.path.getsize(page)
                    print(f"ok   {name}: {width}x{height} screenshot, grey variance {variance:.0f}, "
                          f"{100 * off:.1f}% drawn, page {size / 1e6:.2f} MB")
                    passed += 1
        finally:
            browser.close()
    print(f"browser_test: {passed} passed, {failed} failed")
    return 0 if failed == 0 and passed == len(CASES) else 1


if __name__ == "__main__":
    sys.exit(main())
