"""What an engineer sees, in a real browser: rerun's web viewer on 127.0.0.1 in headless Chromium.

A small campaign recording (the functional core, as in test_viz) and the same blueprint
without data are each served by the ``rerun`` CLI and opened in Debian's Chromium;
every tab is clicked and screenshotted. A tab renders when its screenshot differs from
the same tab of the empty recording, and from the other tabs. The HTML report opens
with every image loaded. The page gets only loopback requests through (the viewer's own
font, release-check and usage requests are refused: see webview.Browser). The PNGs stay in the
test's temporary directory (``pytest --basetemp`` to keep them somewhere).
"""
from __future__ import annotations

import pytest

from test_viz import _report_inputs, record_campaign
from turnout_twin.config import load_turnout
from turnout_twin.viz import TwinRecording, blueprint_views, write_report
from turnout_twin.viz.webview import Browser, WebViewer, browser_missing, image_difference, image_stats

pytestmark = [pytest.mark.browser, pytest.mark.timeout(600)]

_missing = browser_missing()
if _missing:
    pytestmark.append(pytest.mark.skip(reason=f"no browser: {_missing}"))

# share of the tab area (below the tab strip, above the log) whose pixels must differ from the
# empty viewer's: a plot's lines, markers and labels; the frames of empty views are the same in both
MIN_CHANGED = 0.01
TAB_AREA = (0, 70, 1600, 840)


@pytest.fixture(scope="module")
def shots(tmp_path_factory):
    work = tmp_path_factory.mktemp("browser")
    turnout = load_turnout("uk_56e1_1in13_usp")
    full = record_campaign(turnout, work / "twin.rrd")
    empty = work / "empty.rrd"
    with TwinRecording(turnout, recording_id="viz-empty") as rec:    # the blueprint, no data
        rec.save(empty)
    tabs = blueprint_views(full)["tabs"]
    out = {}
    with Browser() as browser:
        for name, rrd in (("full", full), ("empty", empty)):
            with WebViewer(rrd, work / name) as viewer:
                out[name] = browser.viewer_tabs(viewer.url, work / "png", tabs, prefix=f"{name}_")
        stiffness, forecast, reference = _report_inputs()
        report = write_report(work / "report", stiffness=stiffness, forecast=forecast, reference=reference,
                              title="browser test", extra={})
        out["report"] = browser.report(report, work / "png" / "report.png")
    out["tabs"] = tabs
    return out


def test_every_tab_renders_its_data(shots):
    for tab in shots["tabs"]:
        full, empty = shots["full"]["files"][tab], shots["empty"]["files"][tab]
        changed = image_difference(full, empty, TAB_AREA)
        assert changed > MIN_CHANGED, f"tab {tab}: {100 * changed:.2f} % of the pixels differ from the empty viewer"
        assert image_stats(full)["std"] > 0, f"tab {tab}: a blank canvas"


def test_tabs_are_different_pages(shots):
    files = [shots["full"]["files"][t] for t in shots["tabs"]]
    for i, a in enumerate(files):
        for b in files[i + 1:]:
            assert image_difference(a, b, TAB_AREA) > MIN_CHANGED, f"{a.name} and {b.name} show the same"


def test_report_renders_with_its_images(shots):
    r = shots["report"]
    assert r["title"] == "browser test"
    assert [i["alt"] for i in r["images"]] == ["stiffness", "settlement", "crossing"]
    for i in r["images"]:
        assert i["complete"] and i["width"] > 500 and i["height"] > 200, i


def test_live_stream_updates_as_trains_pass(tmp_path):
    """``--view``: the viewer on the recording's gRPC stream (127.0.0.1) shows new passages as they come."""
    from test_viz import HOUR, T0, _estimate, _passage
    from turnout_twin.viz.webview import _free_port

    turnout = load_turnout("uk_56e1_1in13_usp")
    rec = TwinRecording(turnout, recording_id="viz-live", serve_port=_free_port())

    def train(n: int) -> None:
        p = _passage(turnout)
        p.update(passage_id=f"live-{n}", speed_m_per_s=15.0 + 5 * n)
        rec.log_passage(T0 + n * HOUR, **p)
        rec.log_stiffness(T0 + n * HOUR + 1, **_estimate(turnout, 1.0 - 0.1 * n), passages_used=n + 1,
                          error_pct=1.0)
        rec.flush()

    try:
        rec.log_layout()
        train(0)
        with WebViewer(None, tmp_path / "viewer", connect=rec.uri) as viewer, Browser() as browser:
            page = browser.page()
            page.goto(viewer.url)
            page.wait_for_selector("canvas", timeout=60_000)
            before, after = tmp_path / "live_1.png", tmp_path / "live_3.png"
            browser.settle(page, before, min_wait_s=10.0, timeout_s=120.0, shots=4)
            train(1)
            train(2)
            browser.settle(page, after, min_wait_s=1.0, timeout_s=60.0)
            page.close()
        # the trackbed tab is open: the plan's colours, the profile and the time series moved on
        changed = image_difference(before, after, TAB_AREA)
        assert changed > MIN_CHANGED, f"{100 * changed:.2f} % of the pixels changed after two more trains"
    finally:
        rec.close()


def test_a_viewer_that_does_not_answer_is_a_one_line_error_not_a_traceback(tmp_path):
    # a loopback port nobody listens on: Chromium's navigation fails inside playwright, which
    # raises its own Error; the user sees a VizError naming the step (scripts/screenshots.py
    # prints it and exits 1)
    import socket

    from turnout_twin.viz import VizError
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    with Browser() as browser:
        with pytest.raises(VizError, match=r"headless Chromium, viewer_tabs: .*ERR_CONNECTION_REFUSED"):
            browser.viewer_tabs(f"http://127.0.0.1:{port}/", tmp_path, ["a"])
