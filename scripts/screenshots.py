"""Screenshots of what an engineer opens: each tab of the rerun recording in rerun's web viewer, and report.html.

usage: python scripts/screenshots.py [RRD] [--report HTML] [--out DIR]

Serves RRD (default out/demo/twin.rrd) with rerun's web viewer on 127.0.0.1 (usage
analytics off), opens it in headless Chromium (Debian's /usr/bin/chromium through
playwright, software WebGL), waits for it to load (~30 s here), clicks each tab of the
blueprint and writes one PNG per tab, and one of the report (default: report.html next
to RRD). Prints what it wrote, the pixel statistics and the requests it refused (only
loopback requests leave the page). Exit 1 with a one-line message on an error.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    from turnout_twin.viz import VizError, blueprint_views, empty_views
    from turnout_twin.viz.webview import Browser, WebViewer, image_stats

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("rrd", nargs="?", default="out/demo/twin.rrd", help="recording (default out/demo/twin.rrd)")
    p.add_argument("--report", metavar="HTML", help="report to screenshot (default: report.html next to RRD)")
    p.add_argument("--out", metavar="DIR", default="out/screenshots", help="where the PNGs go (default out/screenshots)")
    args = p.parse_args(argv)
    rrd, out = Path(args.rrd), Path(args.out)
    report = Path(args.report) if args.report else rrd.parent / "report.html"
    try:
        layout = blueprint_views(rrd)
        for problem in empty_views(rrd):
            print(f"empty view: {problem}")
        with WebViewer(rrd, out / "work") as viewer, Browser() as browser:
            shots = browser.viewer_tabs(viewer.url, out, layout["tabs"], prefix="viewer_")
            print(f"viewer loaded in {shots['load_s']:.0f} s: {shots['loaded']}")
            for tab, png in shots["files"].items():
                s = image_stats(png)
                print(f"tab {tab}: {png} (grey mean {s['mean']:.1f}, std {s['std']:.1f}, "
                      f"ink {100 * s['ink_fraction']:.1f} %)")
            if report.is_file():
                r = browser.report(report, out / "report.png")
                loaded = sum(1 for i in r["images"] if i["complete"] and i["width"] > 0)
                print(f"report: {out / 'report.png'} ({loaded}/{len(r['images'])} images loaded)")
            else:
                print(f"report: {report} not found, skipped")
            print(f"requests refused (not loopback): {len(browser.blocked)}"
                  + (f" ({', '.join(sorted({u.split('/')[2] for u in browser.blocked}))})" if browser.blocked else ""))
    except VizError as exc:
        print(f"screenshots: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
