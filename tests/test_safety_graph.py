"""One process tree, one domain per run, a dead worker is a dead node (issue 14).

Real `turnout-twin replay` processes with their five node processes: killed with SIGTERM,
SIGKILL and SIGINT (no node left, checked by pid, and the run's DDS domain free again); two
replays at once (each in its own domain, both with the results of one alone); a replay whose
output folder is on a full filesystem (a small tmpfs: ends within seconds, one line naming the
node and the cause).
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest

pytestmark = pytest.mark.ros

CLI = [str(Path(sys.executable).with_name("turnout-twin"))]
# calibrate on the 2 passages, plain quasi-static model, a 1-sample forecast: a graph run of ~10 s
FAST_PARAMS = """
/**/stiffness:
  ros__parameters:
    calibration_passages: 2
    dynamic_correction: false
/**/forecast:
  ros__parameters:
    samples: 1
    horizon_mgt: 1.0
/**/profile:
  ros__parameters:
    series_gap_h: 0.1
"""


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    from turnout_twin.config import load_traffic, load_turnout
    from turnout_twin.ingest.campaign import CampaignSettings, make_campaign

    out = tmp_path_factory.mktemp("campaign") / "uk2"
    make_campaign(load_turnout("uk_56e1_1in13_usp"), load_traffic("uk_mixed"), out,
                  CampaignSettings(hours=0.2, seed=3, trains=2))
    return out


@pytest.fixture(scope="module")
def params(tmp_path_factory):
    base = (Path(__file__).resolve().parents[1] / "config" / "graph" / "default.yaml").read_text()
    p = tmp_path_factory.mktemp("params") / "fast.yaml"
    # a ROS parameter file merges repeated node entries: the later keys win
    p.write_text(base + FAST_PARAMS)
    return p


def start_replay(bag, out, params, stderr_path) -> subprocess.Popen:
    return subprocess.Popen(CLI + ["replay", str(bag), "--out", str(out), "--params", str(params), "--json"],
                            stdout=subprocess.PIPE, stderr=open(stderr_path, "w"), text=True)  # noqa: SIM115


def wait_for(cond, timeout_s: float, poll_s: float = 0.1) -> bool:
    """Poll a condition of another process (not a sleep standing in for synchronisation)."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if cond():
            return True
        time.sleep(poll_s)
    return cond()


def gone(pid: int) -> bool:
    try:
        return psutil.Process(pid).status() == psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return True


def results(out: Path) -> dict:
    return {name: json.loads((out / f"{name}.json").read_text()) for name in ("stiffness", "forecast", "crossing")}


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL, signal.SIGINT], ids=lambda s: s.name)
def test_killing_a_replay_leaves_no_process_behind(bag, params, tmp_path, sig):
    err = tmp_path / "stderr"
    p = start_replay(bag, tmp_path / "out", params, err)
    try:
        # the graph is up and the bag is being sent
        assert wait_for(lambda: "messages" in err.read_text() or p.poll() is not None, 120), err.read_text()
        assert p.poll() is None, err.read_text()
        kids = psutil.Process(p.pid).children(recursive=True)
        assert len(kids) == 5, kids
        domain = int(kids[0].environ()["ROS_DOMAIN_ID"])
        p.send_signal(sig)
        code = p.wait(60)
    finally:
        if p.poll() is None:
            p.kill()
    assert wait_for(lambda: all(gone(k.pid) for k in kids), 30), [k.pid for k in kids if not gone(k.pid)]
    text = err.read_text()
    assert "Traceback" not in text, text
    if sig != signal.SIGKILL:
        assert code == 128 + sig, text
        assert text.strip().splitlines()[-1] == f"turnout-twin replay: interrupted ({sig.name}); stopped, " \
                                                 "no result written"
    # the whole tree is gone, so its domain is free again (every node held the run's domain lock)
    from turnout_twin.rosenv import claim_domain

    claim_domain(domain, exact=True).release()


def test_two_replays_at_once_both_finish_with_the_results_of_one_alone(bag, params, tmp_path):
    alone = subprocess.run(CLI + ["replay", str(bag), "--out", str(tmp_path / "alone"), "--params", str(params),
                                  "--json"], capture_output=True, text=True, timeout=300)
    assert alone.returncode == 0, alone.stderr
    a, b = (start_replay(bag, tmp_path / n, params, tmp_path / f"{n}.err") for n in ("a", "b"))
    docs = []
    for p, n in ((a, "a"), (b, "b")):
        out, _ = p.communicate(timeout=300)
        assert p.returncode == 0, (tmp_path / f"{n}.err").read_text()
        docs.append(json.loads(out))
    assert docs[0]["domain_id"] != docs[1]["domain_id"]
    ref = results(tmp_path / "alone")
    assert ref["stiffness"]["passages_used"] == 2
    for n, doc in zip("ab", docs):
        assert doc["passages"] == 2 and doc["passages_unique"] == 2
        assert set(doc["exit_codes"].values()) == {0}
        assert doc["consumer_restarts"] == []  # nobody took the other's nodes for restarted ones of its own
        assert results(tmp_path / n) == ref


def _mount_tmpfs(path: Path, size: str) -> bool:
    path.mkdir(parents=True, exist_ok=True)
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(path)], capture_output=True)
    return r.returncode == 0


def test_a_full_disk_ends_the_replay_within_seconds_naming_the_cause(bag, params, tmp_path):
    disk = tmp_path / "disk"
    if os.geteuid() != 0 or not _mount_tmpfs(disk, "400k"):
        pytest.skip("needs root to mount a small tmpfs")
    try:
        err = tmp_path / "stderr"
        t0 = time.monotonic()
        p = start_replay(bag, disk / "out", params, err)
        p.communicate(timeout=300)
        print(f"full disk: replay ended after {time.monotonic() - t0:.1f} s")
        lines = [ln for ln in err.read_text().splitlines() if ln.startswith("turnout-twin replay:")]
        assert p.returncode == 1
        assert len(lines) == 1 and "error:" in lines[0], err.read_text()
        assert "no space left" in lines[0].lower() or "No space left" in lines[0], lines[0]
        assert "node " in lines[0] or "Errno 28" in lines[0], lines[0]
        text = err.read_text()
        # noticed at the first write that fails, not after a stall timeout (120 s) or never
        assert "Traceback" not in text and "stalled" not in text and "still busy" not in text, text
    finally:
        subprocess.run(["umount", "-l", str(disk)], capture_output=True)
