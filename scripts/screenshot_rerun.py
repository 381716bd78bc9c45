#!/usr/bin/env python3
"""Screenshot of a run's Rerun recording in the Rerun web viewer, rendered in headless Chromium (the
README's ``docs/figures/rerun_web.png``). Not part of CI: it needs a browser.

    .venv/bin/cooparm run --out runs/paper          # writes runs/paper/run.rrd
    .venv/bin/python scripts/screenshot_rerun.py [runs/paper/run.rrd] [--out docs/figures/rerun_web.png]

What it needs besides the project (a script dependency, not a project one):

* Chromium: Debian's ``apt-get install -y chromium`` (``/usr/bin/chromium``; ``--chromium PATH`` for
  another binary);
* Playwright for Python: ``.venv/bin/pip install playwright``. It drives the installed Chromium; no
  ``playwright install`` browser download is needed.

How: the installed rerun-sdk's CLI serves the recording and its web viewer on loopback
(``rerun --serve-web --bind 127.0.0.1``, free ports; ``--serve-web`` rather than ``--web-viewer``,
which would also try to open a desktop browser). Chromium opens the viewer page with WebGL rendered in
software (ANGLE on SwiftShader), so no GPU is needed. The viewer follows the data as it arrives, so
once everything has arrived its time cursor rests at the end of ``sim_time``. The script waits for
what the page shows, not for a fixed time: the viewer application must have started (the page's
``window._handle``) without panicking, the picture must hold the recording's series (enough pixels of
the two colours the recording gives its first two series, tab10 blue and orange), and two successive
screenshots ``--settle`` seconds apart must be identical (every view drawn, the cursor at rest). Then it
writes the last screenshot. On a timeout it says which of these was still missing.
"""

from __future__ import annotations

import argparse
import io
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import NoReturn

import numpy as np

# the recording's first two series colours (cooparm_mj.closedloop.recording._TAB: tab10 blue, orange)
SERIES_COLOURS = ((31, 119, 180), (255, 127, 14))
COLOUR_TOLERANCE = 40  # per channel, 0-255: anti-aliased line pixels stay within it
MIN_SERIES_FRACTION = 2e-4  # of the picture's pixels, per colour (a 1600 x 1000 shot: 320 pixels)

CHROMIUM_FLAGS = [
    # the machine's closed network: no background connections, no first-run or sync chatter
    "--no-sandbox",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    # WebGL in software, the same with or without a GPU
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
]


def fail(message: str) -> NoReturn:
    """One line on stderr, exit status 2."""
    print(f"error: {message}", file=sys.stderr)
    raise SystemExit(2)


def find_rerun() -> str:
    """The rerun CLI of the rerun-sdk installed beside this interpreter, else the one on PATH."""
    beside = Path(sys.executable).parent / "rerun"
    found = str(beside) if beside.exists() else shutil.which("rerun")
    if found is None:
        fail("no rerun CLI beside this Python or on PATH: install the project (pip install -e .), it brings rerun-sdk")
    return found


class ViewerServer:
    """``rerun --serve-web`` on loopback for one recording; :attr:`url` is the page that opens it."""

    def __init__(self, rrd: Path, *, timeout: float) -> None:
        cmd = [find_rerun(), "--serve-web", "--bind", "127.0.0.1", "--web-viewer-port", "0", "--port", "0", str(rrd)]
        # a session of its own: the venv's `rerun` is a Python wrapper that runs the CLI binary as its
        # child, so closing ends the whole process group, not only the wrapper
        self.proc = subprocess.Popen(
            cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True
        )
        self.lines: list[str] = []
        self._found = threading.Event()
        self.url: str | None = None
        threading.Thread(target=self._read, daemon=True).start()
        if not self._found.wait(timeout) or self.url is None:  # no address in time, or the CLI ended
            self.close()
            tail = " | ".join(self.lines[-3:])
            fail(f"rerun --serve-web did not say where it serves within {timeout:g} s: {tail or 'no output'}")

    def _read(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            line = re.sub(r"\x1b\[[0-9;]*m", "", line).strip()  # drop the log's colour codes
            self.lines.append(line)
            m = re.search(r"connect at (http://\S+)", line)
            if m and self.url is None:
                self.url = m.group(1) + "&renderer=webgl"  # WebGL: no WebGPU adapter to probe for
                self._found.set()
        self._found.set()  # the CLI has ended

    def close(self) -> None:
        """End the wrapper and the CLI binary it started (the process group this server leads)."""
        for sig in (signal.SIGTERM, signal.SIGKILL):
            try:
                os.killpg(self.proc.pid, sig)
            except ProcessLookupError:  # the group has already gone
                break
            try:
                self.proc.wait(timeout=10)
                time.sleep(0.5)  # let the binary act on the signal too before checking the group
                os.killpg(self.proc.pid, 0)
            except ProcessLookupError:
                break
            except subprocess.TimeoutExpired:
                pass


def sim_time_end(rrd: Path) -> float:
    """The last time on the recording's ``sim_time`` timeline, s (read with the SDK's RrdReader)."""
    from rerun.chunk import RrdReader

    end = None
    try:
        for chunk in RrdReader(str(rrd)).stream():
            batch = None if chunk.is_static else chunk.to_record_batch()
            if batch is not None and "sim_time" in batch.schema.names and batch.num_rows:
                t = float(batch.column("sim_time").to_numpy().max() / np.timedelta64(1, "s"))
                end = t if end is None else max(end, t)
    except RuntimeError as exc:
        fail(f"{rrd} is not a readable Rerun recording: {exc}")
    if end is None:
        fail(f"{rrd} has no data on a sim_time timeline: expected a recording of `cooparm run`")
    return end


def series_fractions(png: bytes) -> tuple[float, ...]:
    """Fraction of the picture's pixels within COLOUR_TOLERANCE of each of SERIES_COLOURS."""
    from PIL import Image

    rgb = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=int)
    return tuple(float(np.mean(np.all(np.abs(rgb - np.array(c)) <= COLOUR_TOLERANCE, axis=-1))) for c in SERIES_COLOURS)


def capture(url: str, *, chromium: str, width: int, height: int, timeout: float, settle: float) -> bytes:
    """Open ``url`` in headless Chromium and return a PNG of the page once it shows the recording."""
    from playwright.sync_api import sync_playwright

    with tempfile.TemporaryDirectory(prefix="cooparm-chromium-") as profile, sync_playwright() as pw:
        ctx = pw.chromium.launch_persistent_context(
            profile,
            executable_path=chromium,
            headless=True,
            args=CHROMIUM_FLAGS,
            viewport={"width": width, "height": height},
            color_scheme="light",
        )
        try:
            page = ctx.pages[0] if ctx.pages else ctx.new_page()
            start = time.monotonic()
            page.goto(url, timeout=timeout * 1e3)
            # the page's script sets window._handle once the viewer has started, or shows center_text
            # (crash, load error, unsupported browser)
            page.wait_for_function(
                "window._handle !== undefined || document.getElementById('center_text').classList.contains('visible')",
                timeout=max(timeout - (time.monotonic() - start), 1.0) * 1e3,
                polling=500,
            )
            if page.evaluate("window._handle === undefined"):
                text = " ".join(page.inner_text("#center_text").split())
                fail(f"the Rerun web viewer did not start: {text}")
            previous, missing = None, "the first screenshot"
            while time.monotonic() - start < timeout:
                if page.evaluate("window._handle.has_panicked()"):
                    fail(f"the Rerun web viewer panicked: {page.evaluate('window._handle.panic_message()')}")
                shot = page.screenshot(type="png")
                fractions = series_fractions(shot)
                if min(fractions) < MIN_SERIES_FRACTION:
                    missing = "the recording's series in the picture (pixel fractions of its first two series "
                    missing += ", ".join(f"{f:.1e}" for f in fractions) + f" < {MIN_SERIES_FRACTION:g})"
                elif shot != previous:
                    missing = f"two identical screenshots {settle:g} s apart (the page was still changing)"
                else:
                    return shot
                previous = shot
                time.sleep(settle)
            fail(f"timed out after {time.monotonic() - start:.0f} s (--timeout {timeout:g}) waiting for {missing}")
        finally:
            ctx.close()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("rrd", nargs="?", type=Path, default=Path("runs/paper/run.rrd"))
    ap.add_argument("--out", type=Path, default=Path("docs/figures/rerun_web.png"))
    ap.add_argument("--width", type=int, default=1600, help="viewport width, CSS px (default 1600)")
    ap.add_argument("--height", type=int, default=1000, help="viewport height, CSS px (default 1000)")
    ap.add_argument("--chromium", default=None, help="Chromium binary (default: chromium on PATH)")
    ap.add_argument("--timeout", type=float, default=300.0, help="s, for the whole wait (default 300)")
    ap.add_argument("--settle", type=float, default=3.0, help="s between the two identical screenshots (default 3)")
    args = ap.parse_args()

    for name, value in (("--width", args.width), ("--height", args.height)):
        if value < 200:
            fail(f"{name} {value} is too small: expected at least 200 px")
    for name, value in (("--timeout", args.timeout), ("--settle", args.settle)):
        if not value > 0:
            fail(f"{name} {value} must be > 0 s")
    if not args.rrd.is_file():
        fail(f"no recording at {args.rrd}: make one with `cooparm run --out {args.rrd.parent}`")
    chromium = args.chromium or shutil.which("chromium")
    if chromium is None or not Path(chromium).is_file():
        where = f"Chromium at {chromium}" if chromium else "`chromium` on PATH"
        fail(f"no {where}: install it with `apt-get install -y chromium` (or pass --chromium PATH)")
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        fail(f"Playwright is not installed: `{sys.executable} -m pip install playwright` (no browser download needed)")

    t_end = sim_time_end(args.rrd)
    server = ViewerServer(args.rrd, timeout=60.0)
    try:
        size = {"width": args.width, "height": args.height}
        png = capture(server.url, chromium=chromium, **size, timeout=args.timeout, settle=args.settle)
    finally:
        server.close()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_bytes(png)
    print(f"wrote {args.out} ({args.width} x {args.height}) of {args.rrd} (sim_time 0 to {t_end:.3f} s)")


if __name__ == "__main__":
    main()
