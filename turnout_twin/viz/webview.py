"""What an engineer sees: rerun's web viewer on 127.0.0.1, driven by headless Chromium.

:class:`WebViewer` serves an .rrd (or points the viewer at a live gRPC stream) with the
``rerun`` CLI of this environment, bound to 127.0.0.1, with rerun's usage analytics
turned off in a configuration of its own (``rerun analytics disable`` under a private
``XDG_CONFIG_HOME``: the user's own setting is neither read nor changed).
:class:`Browser` is Debian's ``/usr/bin/chromium`` through playwright (no browser
download), with software WebGL (SwiftShader); it lets only loopback requests through,
so nothing the page asks for leaves the machine (the wasm viewer asks for fonts, a
release check and usage events of its own: they are refused and counted in
``Browser.blocked``). :func:`image_stats` and :func:`image_difference` are the pixel
statistics the browser test compares against an empty viewer's.

playwright and PIL are imported when a browser is started, not with this module.
"""
from __future__ import annotations

import functools
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any
from urllib.parse import quote, urlparse

import numpy as np

from .errors import VizError
from .recording import LOOPBACK

__all__ = ["CHROMIUM", "CHROMIUM_ARGS", "VIEWPORT", "WebViewer", "Browser", "rerun_executable",
           "analytics_off_env", "image_stats", "image_difference", "find_tabs", "browser_missing"]

CHROMIUM = "/usr/bin/chromium"
# root in a container needs --no-sandbox; no GPU here: WebGL on SwiftShader
CHROMIUM_ARGS = ["--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist"]
VIEWPORT = (1600, 1000)
LOAD_TIMEOUT_S = 300.0         # s: with Chromium 156.0.8078.149 software rendering, the viewer ingests a 1.2 MB recording in minutes
SETTLE_POLL_S = 2.0            # a view counts as drawn when its screenshot stops changing
SETTLE_SHOTS = 3
# ... and "stops changing" is fewer than this share of its pixels changing between two polls: with
# Chromium's software rasterizer the turnout plan's labels flicker by a few hundred pixels for minutes
SETTLE_MAX_CHANGED = 1e-3
TAB_BAR_Y = (33, 60)           # css px: the tab strip of the viewport under the top bar (side panels collapsed)


def browser_missing() -> str | None:
    """Why a browser cannot be driven here (one line), or None if Chromium and playwright are there."""
    if not Path(CHROMIUM).exists():
        return f"{CHROMIUM} is missing (Debian package chromium: apt-get install chromium)"
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "the Python package playwright is missing (pip install playwright; no browser download needed)"
    return None


def rerun_executable() -> str:
    """The ``rerun`` CLI of this interpreter's environment (the version the recording was written with).

    The binary itself (``rerun_cli/rerun``), not the console script, which runs it as a child
    process: stopping the script would leave the viewer running.
    """
    try:
        import rerun_cli

        binary = Path(rerun_cli.__file__).parent / "rerun"
        if binary.exists():
            return str(binary)
    except ImportError:
        pass
    here = Path(sys.executable).parent / "rerun"
    found = str(here) if here.exists() else shutil.which("rerun")
    if not found:
        raise VizError("the rerun CLI is missing (it comes with the rerun-sdk package)")
    return found


def analytics_off_env(config_home: str | Path) -> dict[str, str]:
    """The environment for a rerun process with usage analytics off, in a configuration of its own.

    Runs ``rerun analytics disable`` with ``XDG_CONFIG_HOME``/``XDG_DATA_HOME`` under
    ``config_home`` and checks with ``rerun analytics config`` that it took.

    Raises
    ------
    VizError
        The CLI failed or analytics is still enabled.
    """
    home = Path(config_home).resolve()
    env = dict(os.environ, XDG_CONFIG_HOME=str(home / "config"), XDG_DATA_HOME=str(home / "data"))
    exe = rerun_executable()
    try:
        subprocess.run([exe, "analytics", "disable"], env=env, check=True, capture_output=True, timeout=60)
        out = subprocess.run([exe, "analytics", "config"], env=env, check=True, capture_output=True, timeout=60,
                             text=True).stdout
    except (OSError, subprocess.SubprocessError) as exc:
        raise VizError(f"rerun analytics disable failed: {exc}") from exc
    try:
        config = json.loads(out[out.index("{"):out.rindex("}") + 1])
    except ValueError as exc:
        raise VizError(f"rerun analytics config printed no JSON: {out[:200]!r}") from exc
    if config.get("analytics_enabled") is not False:
        raise VizError(f"rerun analytics is still enabled in {config.get('config_file_path')}")
    return env


def _free_port() -> int:
    with socket.socket() as s:
        s.bind((LOOPBACK, 0))
        return s.getsockname()[1]


def _listening(port: int) -> bool:
    with socket.socket() as s:
        s.settimeout(0.2)
        return s.connect_ex((LOOPBACK, port)) == 0


class WebViewer:
    """rerun's web viewer serving ``rrd`` (or showing the live stream ``connect``) on 127.0.0.1.

    ``url`` is the page to open. The process is the ``rerun`` CLI with ``--serve-web
    --bind 127.0.0.1``; its output goes to ``work_dir/rerun-web.log``. Use as a context
    manager: the process is stopped on exit.
    """

    def __init__(self, rrd: str | Path | None, work_dir: str | Path, *, connect: str | None = None,
                 web_port: int | None = None, grpc_port: int | None = None) -> None:
        if (rrd is None) == (connect is None):
            raise VizError("WebViewer: give an .rrd file or a stream to connect to, not both")
        if rrd is not None and not Path(rrd).is_file():
            raise VizError(f"{rrd}: no such .rrd file")
        if connect is not None and urlparse(connect.replace("rerun+", "")).hostname != LOOPBACK:
            raise VizError(f"{connect}: the viewer only connects to {LOOPBACK}")
        self.work_dir = Path(work_dir)
        self.work_dir.mkdir(parents=True, exist_ok=True)
        self.web_port = web_port or _free_port()
        self.grpc_port = grpc_port or _free_port()
        self.rrd = Path(rrd).resolve() if rrd is not None else None
        self.source = connect or f"rerun+http://{LOOPBACK}:{self.grpc_port}/proxy"
        self.url = f"http://{LOOPBACK}:{self.web_port}/?url={quote(self.source, safe='')}"
        self.log_path = self.work_dir / "rerun-web.log"
        self._proc: subprocess.Popen | None = None

    def start(self, timeout_s: float = 30.0) -> WebViewer:
        env = analytics_off_env(self.work_dir / "rerun-home")
        args = [rerun_executable(), *([str(self.rrd)] if self.rrd else []), "--serve-web", "--bind", LOOPBACK,
                "--web-viewer-port", str(self.web_port), "--port", str(self.grpc_port)]
        log = open(self.log_path, "wb")  # noqa: SIM115 - the viewer's log, open as long as the viewer runs
        try:
            # a session of its own: close() stops the viewer and anything it started, and nothing else
            self._proc = subprocess.Popen(args, env=env, stdout=log, stderr=subprocess.STDOUT,
                                          stdin=subprocess.DEVNULL, start_new_session=True)
        finally:
            log.close()
        deadline = time.monotonic() + timeout_s
        while not (_listening(self.web_port) and (self.rrd is None or _listening(self.grpc_port))):
            if self._proc.poll() is not None:
                raise VizError(f"rerun --serve-web exited with {self._proc.returncode}: {self._log_tail()}")
            if time.monotonic() > deadline:
                self.close()
                raise VizError(f"rerun --serve-web did not listen on {LOOPBACK}:{self.web_port} within "
                               f"{timeout_s:.0f} s: {self._log_tail()}")
            time.sleep(0.1)
        return self

    def _log_tail(self) -> str:
        try:
            return " | ".join(self.log_path.read_text(errors="replace").strip().splitlines()[-3:])
        except OSError:
            return "(no log)"

    def close(self) -> None:
        """Stop the viewer's process group (the process started here and its children)."""
        proc, self._proc = self._proc, None
        if proc is None:
            return
        for sig, wait_s in ((signal.SIGTERM, 10), (signal.SIGKILL, 10)):
            try:
                os.killpg(proc.pid, sig)
            except ProcessLookupError:
                break
            try:
                proc.wait(timeout=wait_s)
                break
            except subprocess.TimeoutExpired:
                continue

    def __enter__(self) -> WebViewer:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()


def image_stats(png: str | Path) -> dict[str, float]:
    """Mean and standard deviation of the grey levels, and the share of pixels far from the median."""
    grey = _grey(png)
    med = float(np.median(grey))
    return {"mean": float(grey.mean()), "std": float(grey.std()),
            "ink_fraction": float((np.abs(grey - med) > 40).mean())}


def image_difference(a: str | Path, b: str | Path, region: tuple[int, int, int, int] | None = None) -> float:
    """Share of pixels whose grey level differs by more than 24 between two screenshots (in ``region``)."""
    ga, gb = _grey(a), _grey(b)
    if ga.shape != gb.shape:
        return 1.0
    if region is not None:
        x0, y0, x1, y1 = region
        ga, gb = ga[y0:y1, x0:x1], gb[y0:y1, x0:x1]
    return float((np.abs(ga - gb) > 24).mean())


def _grey(png: str | Path | bytes) -> np.ndarray:
    import io

    from PIL import Image

    with Image.open(io.BytesIO(png) if isinstance(png, bytes) else png) as im:
        return np.asarray(im.convert("L"), dtype=float)


def find_tabs(png: str | Path, count: int, y_range: tuple[int, int] = TAB_BAR_Y, gap_px: int = 14,
              scale: float = 1.0) -> list[tuple[float, float]]:
    """Click points (css px) of the first ``count`` tabs in the viewport's tab strip of a screenshot.

    egui draws the viewer into one canvas (no DOM to query), so the tabs are found as the
    first groups of text pixels in the strip, separated by gaps wider than ``gap_px``.
    """
    grey = _grey(png)
    y0, y1 = int(y_range[0] * scale), int(y_range[1] * scale)
    strip = grey[y0:y1]
    ink = np.abs(strip - np.median(strip)) > 50
    cols = np.nonzero(ink.any(axis=0))[0]
    groups: list[list[int]] = []
    for c in cols:
        if groups and c - groups[-1][-1] <= gap_px * scale:
            groups[-1].append(int(c))
        else:
            groups.append([int(c)])
    groups = [g for g in groups if g[-1] - g[0] >= 8 * scale]     # a label, not a stray pixel
    if len(groups) < count:
        raise VizError(f"{png}: found {len(groups)} tab labels in the tab strip, expected {count}")
    y_mid = 0.5 * (y_range[0] + y_range[1])
    return [(0.5 * (g[0] + g[-1]) / scale, y_mid) for g in groups[:count]]


def _browser_errors(method: Callable[..., Any]) -> Callable[..., Any]:
    """Playwright's own errors (a timeout, a crashed page, a browser that will not start) as VizError,
    naming what was being done: the callers report VizError in one line."""
    @functools.wraps(method)
    def wrapped(*args: Any, **kwargs: Any) -> Any:
        from playwright.sync_api import Error as PlaywrightError

        try:
            return method(*args, **kwargs)
        except PlaywrightError as exc:
            first = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
            raise VizError(f"headless Chromium, {method.__name__.strip('_')}: {first}") from exc
    return wrapped


class Browser:
    """Headless Debian Chromium through playwright; only loopback requests leave the page.

    ``blocked`` lists the URLs refused (anything not on 127.0.0.1 and not data:/blob:).

    Raises
    ------
    VizError
        No Chromium or no playwright (see :func:`browser_missing`); any error of playwright's
        while starting the browser, loading a page or taking a screenshot.
    """

    def __init__(self, viewport: tuple[int, int] = VIEWPORT) -> None:
        missing = browser_missing()
        if missing:
            raise VizError(missing)
        self.viewport = viewport
        self.blocked: list[str] = []
        self.console_errors: list[str] = []
        self._pw: Any = None
        self._browser: Any = None

    @_browser_errors
    def __enter__(self) -> Browser:
        from playwright.sync_api import sync_playwright

        self._pw = sync_playwright().start()
        try:
            self._browser = self._pw.chromium.launch(executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS)
        except BaseException:
            self._pw.stop()     # the with-block's __exit__ does not run when __enter__ raises
            self._pw = None
            raise
        return self

    def __exit__(self, *exc: object) -> None:
        if self._browser is not None:
            self._browser.close()
        if self._pw is not None:
            self._pw.stop()

    def page(self) -> Any:
        """A new page (dark colour scheme, as the viewer's default look) with the loopback-only route."""
        w, h = self.viewport
        page = self._browser.new_page(viewport={"width": w, "height": h}, color_scheme="dark")

        def route(r: Any) -> None:
            url = r.request.url
            if url.startswith(("data:", "blob:", "file:")) or urlparse(url).hostname == LOOPBACK:
                r.continue_()
            else:
                self.blocked.append(url)
                r.abort()

        page.route("**/*", route)
        page.on("console", lambda m: self.console_errors.append(m.text) if m.type == "error" else None)
        return page

    @staticmethod
    def settle(page: Any, png: str | Path, *, min_wait_s: float = 0.0, timeout_s: float = 30.0,
               shots: int = SETTLE_SHOTS) -> float:
        """Screenshot ``page`` into ``png`` once it stops changing: ``shots`` screenshots
        ``SETTLE_POLL_S`` apart (after ``min_wait_s``) that differ from the last one in fewer than
        ``SETTLE_MAX_CHANGED`` of the pixels below the top bar. Returns the seconds it took.

        Raises
        ------
        VizError
            Still changing after ``timeout_s``.
        """
        t0 = time.monotonic()
        if min_wait_s:
            page.wait_for_timeout(min_wait_s * 1e3)
        # the top bar is left out of the comparison: on a gRPC source the viewer shows the age of the
        # newest message there ("127.2 s latency"), which ticks for as long as the page is open
        vp = page.viewport_size or {"width": VIEWPORT[0], "height": VIEWPORT[1]}
        below_top_bar = {"x": 0, "y": TAB_BAR_Y[0], "width": vp["width"], "height": vp["height"] - TAB_BAR_Y[0]}
        last: np.ndarray | None = None
        same = 0
        while True:
            grey = _grey(page.screenshot(clip=below_top_bar))
            steady = (last is not None and grey.shape == last.shape
                      and float((np.abs(grey - last) > 0).mean()) < SETTLE_MAX_CHANGED)
            same = same + 1 if steady else 0
            last = grey
            if same >= shots - 1:
                Path(png).write_bytes(page.screenshot())
                return time.monotonic() - t0
            if time.monotonic() - t0 > timeout_s:
                Path(png).write_bytes(page.screenshot())
                raise VizError(f"{png}: the page was still changing after {timeout_s:.0f} s")
            page.wait_for_timeout(SETTLE_POLL_S * 1e3)

    @_browser_errors
    def viewer_tabs(self, url: str, out_dir: str | Path, tabs: Sequence[str], *, prefix: str = "",
                    load_timeout_s: float = LOAD_TIMEOUT_S) -> dict[str, Any]:
        """Open the viewer at ``url``, wait for it to load, click each tab and screenshot it.

        Returns ``{"load_s", "files": {tab: png}, "tab_points": [(x, y)]}``; the first PNG
        (``<prefix>loaded.png``) is the viewer as it opens.
        """
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        page = self.page()
        page.goto(url)
        page.wait_for_selector("canvas", timeout=load_timeout_s * 1e3)
        first = out / f"{prefix}loaded.png"
        # the viewer draws a blank page, then its frame, then the data as it streams in: wait
        # for the first frame with the tab strip, then until nothing changes any more
        load_s = self.settle(page, first, min_wait_s=10.0, timeout_s=load_timeout_s, shots=4)
        points = find_tabs(first, len(tabs))
        files = {}
        for name, (x, y) in zip(tabs, points):
            page.mouse.click(x, y)
            png = out / f"{prefix}{_slug(name)}.png"
            self.settle(page, png, min_wait_s=1.0, timeout_s=60.0)
            files[name] = png
        page.close()
        return {"load_s": load_s, "files": files, "tab_points": points, "loaded": first}

    @_browser_errors
    def report(self, html: str | Path, png: str | Path) -> dict[str, Any]:
        """Open ``report.html`` (file://), full-page screenshot; returns its images' load state."""
        page = self.page()
        page.goto(Path(html).resolve().as_uri())
        page.wait_for_load_state("load")
        images = page.evaluate("() => Array.from(document.images).map(i => ({alt: i.alt, complete: i.complete, "
                               "width: i.naturalWidth, height: i.naturalHeight}))")
        page.screenshot(path=str(png), full_page=True)
        title = page.title()
        page.close()
        return {"title": title, "images": images}


def _slug(name: str) -> str:
    return "".join(c.lower() if c.isalnum() else "_" for c in name).strip("_")
