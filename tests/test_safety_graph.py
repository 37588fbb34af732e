"""One process tree, one domain per run, a dead worker is a dead node.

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
# no calibration (it needs 3 passages, the bag has 2: the stiffness node keeps them pending in its state
# file), so a graph run takes ~10 s; what is compared: the passages (in that state file), the crossing
FAST_PARAMS = {"stiffness": {"calibration_passages": 3, "dynamic_correction": False},
               "forecast": {"samples": 1, "horizon_mgt": 1.0}, "profile": {"series_gap_h": 0.1}}


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    from turnout_twin.config import load_traffic, load_turnout
    from turnout_twin.sim.campaign import CampaignSettings, make_campaign

    out = tmp_path_factory.mktemp("campaign") / "uk2"
    make_campaign(load_turnout("uk_56e1_1in13_usp"), load_traffic("uk_mixed"), out,
                  CampaignSettings(hours=0.2, seed=3, trains=2))
    return out


@pytest.fixture(scope="module")
def params(tmp_path_factory):
    import yaml

    doc = yaml.safe_load((Path(__file__).resolve().parents[1] / "config" / "graph" / "default.yaml").read_text())
    for node, values in FAST_PARAMS.items():
        doc[f"/**/{node}"]["ros__parameters"].update(values)
    p = tmp_path_factory.mktemp("params") / "fast.yaml"
    p.write_text(yaml.safe_dump(doc))
    return p


def start_replay(bag, out, params, stderr_path, *extra: str) -> subprocess.Popen:
    return subprocess.Popen(CLI + ["replay", str(bag), "--out", str(out), "--params", str(params), "--json", *extra],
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
    state = json.loads((out / "state" / "stiffness_uk_56e1_1in13_usp.json").read_text())
    return {"crossing": json.loads((out / "crossing.json").read_text()), "passages": state["pending"],
            "handled": state["handled"]}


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
        t_kill = time.time()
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
    from turnout_twin.rosenv import RosEnvError, claim_domain, domain_lock_path

    def free() -> bool:
        try:
            claim_domain(domain, exact=True).release()
            return True
        except RosEnvError:
            return False

    # a process psutil already reports as a zombie (its leader thread gone) can hold the lock for a
    # moment more, until its last thread ends: polled, bounded
    if not wait_for(free, 10):
        lock = str(domain_lock_path(domain))
        holders = []
        for pr in psutil.process_iter(["pid", "ppid", "cmdline", "create_time"]):
            try:
                if any(f.path == lock for f in pr.open_files()):
                    holders.append((pr.info["pid"], pr.info["ppid"], " ".join(pr.info["cmdline"] or [])[-160:],
                                    round(pr.info["create_time"] - t_kill, 2)))
            except psutil.Error:
                pass
        raise AssertionError(f"domain {domain} still held after the kill; holders (pid, ppid, cmd, started s "
                             f"after the kill): {holders}; kids were {[k.pid for k in kids]}") from None


def test_two_replays_at_once_both_finish_with_the_results_of_one_alone(bag, params, tmp_path):
    alone = subprocess.run(CLI + ["replay", str(bag), "--out", str(tmp_path / "alone"), "--params", str(params),
                                  "--json"], capture_output=True, text=True, timeout=300)
    assert alone.returncode == 0, alone.stderr
    a, b = (start_replay(bag, tmp_path / n, params, tmp_path / f"{n}.err") for n in ("a", "b"))
    docs = []
    try:
        for p, n in ((a, "a"), (b, "b")):
            out, _ = p.communicate(timeout=300)
            assert p.returncode == 0, (tmp_path / f"{n}.err").read_text()
            docs.append(json.loads(out))
    finally:
        for p in (a, b):  # a failed wait must not leave a replay running (it stops its own nodes)
            if p.poll() is None:
                p.terminate()
                p.wait(60)
    assert docs[0]["domain_id"] != docs[1]["domain_id"]
    ref = results(tmp_path / "alone")
    assert len(ref["passages"]) == 2 and len(ref["handled"]) == 2 and ref["crossing"]["sections"]
    for n, doc in zip("ab", docs):
        assert doc["passages"] == 2 and doc["passages_unique"] == 2
        assert set(doc["exit_codes"].values()) == {0}
        assert doc["consumer_restarts"] == []  # nobody took the other's nodes for restarted ones of its own
        assert results(tmp_path / n) == ref


def _mount_tmpfs(path: Path, size: str) -> bool:
    path.mkdir(parents=True, exist_ok=True)
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(path)], capture_output=True)
    return r.returncode == 0


@pytest.mark.parametrize("composed", [False, True], ids=["processes", "composed"])
def test_a_full_disk_ends_the_replay_within_seconds_naming_the_cause(bag, params, tmp_path, composed):
    disk = tmp_path / "disk"
    if os.geteuid() != 0 or not _mount_tmpfs(disk, "400k"):
        pytest.skip("needs root to mount a small tmpfs")
    try:
        err = tmp_path / "stderr"
        t0 = time.monotonic()
        p = start_replay(bag, disk / "out", params, err, *(["--composed"] if composed else []))
        try:
            p.communicate(timeout=300)
        finally:
            if p.poll() is None:
                p.terminate()
                p.wait(60)
        print(f"full disk: replay ended after {time.monotonic() - t0:.1f} s")
        lines = [ln for ln in err.read_text().splitlines() if ln.startswith("turnout-twin replay:")]
        assert p.returncode == 1
        assert len(lines) == 1 and "error:" in lines[0], err.read_text()
        assert "no space left" in lines[0].lower() or "No space left" in lines[0], lines[0]
        # which writer meets the full disk first (the stiffness worker's or the forecast node's state
        # file), and in which thread, depends on the timing; either way the line names the node and the
        # cause, with the exit code of the one table: 3 a worker thread died, 1 an OSError in the node
        import re
        assert (re.search(r"node (stiffness|forecast) exited with code (3 \(log: .*\): its worker thread died"
                          r"|1 \(log: .*\): it failed \(the line above in its log\)): ", lines[0])
                if not composed else "the composed graph stopped: OSError: [Errno 28]" in lines[0]), lines[0]
        text = err.read_text()
        # noticed at the first write that fails, not after a stall timeout (120 s) or never
        assert "Traceback" not in text and "stalled" not in text and "still busy" not in text, text
    finally:
        subprocess.run(["umount", "-l", str(disk)], capture_output=True)


def test_the_ingest_node_refuses_another_turnouts_blocks_and_names_unknown_channels(ros_context, executor):
    import numpy as np
    from rclpy.node import Node
    from rclpy.parameter import Parameter
    from turnout_twin_msgs.msg import SensorBlock

    from rosutil import spin_until
    from test_ingest_node import FS, _geophone_blocks
    from turnout_twin.config import load_turnout
    from turnout_twin.nodes.common import QOS_SENSOR_REPLAY
    from turnout_twin.nodes.ingest_node import IngestNode

    t = load_turnout("uk_56e1_1in13_usp")
    node = IngestNode(context=ros_context, parameter_overrides=[Parameter("sensor_qos", value="replay"),
                                                               Parameter("turnout", value=t.name)])
    probe = Node("probe", namespace="/turnout", context=ros_context)
    executor.add_node(node)
    executor.add_node(probe)
    pub = probe.create_publisher(SensorBlock, "geophone/raw", QOS_SENSOR_REPLAY)
    assert spin_until(executor, lambda: pub.get_subscription_count() > 0, 10)
    quiet = np.random.default_rng(0).normal(0, 2e-5, (len(t.channels), int(4 * FS)))
    blocks = _geophone_blocks(quiet, t, 1_750_000_000 * 10**9, int(0.5 * FS))
    for b in blocks[:3]:
        b.header.frame_id = "at_60e1_500_1in12"   # recorded at another turnout
    blocks[4].channel_ids[0] = "B999-cess"          # a channel the turnout does not have
    blocks[5].channel_ids[0] = "B999-cess"
    for b in blocks:
        pub.publish(b)
    assert spin_until(executor, lambda: node.counters["blocks_received"] == len(blocks), 30)
    assert node.counters["blocks_other_turnout"] == 3 and node.counters["bad_sensor_block"] == 3
    assert node.unknown_channels == {"B999-cess"} and node.counters["bad_unknown_channel"] == 1


def test_a_bag_of_another_turnout_is_refused_naming_both(tmp_path):
    from turnout_twin.bags import BagError, BagWriter, sensor_block, turnout_for_bag
    from turnout_twin.config import load_turnout

    t = load_turnout("uk_56e1_1in13_usp")
    import numpy as np

    def bag_with(frame_id, name):
        with BagWriter(tmp_path / name) as w:
            w.write("geophone/raw", sensor_block(stamp_ns=10**18, turnout_id=frame_id, sensor_kind="geophone",
                                                 channel_ids=[t.channels[0].id], sample_rate_hz=500.0,
                                                 data=np.zeros((1, 10), np.float32)), 10**18)
        return tmp_path / name

    other = bag_with("at_60e1_500_1in12", "other")
    with pytest.raises(BagError, match="recorded at turnout 'at_60e1_500_1in12'.*--turnout is 'uk_56e1_1in13_usp'"):
        turnout_for_bag(other, "uk_56e1_1in13_usp")
    assert turnout_for_bag(other, None) == "at_60e1_500_1in12"
    # a frame_id is a name, never a config path
    for fid in ("../../etc/passwd", "/tmp/x.yaml", "a b"):
        with pytest.raises(BagError, match="not a turnout name"):
            turnout_for_bag(bag_with(fid, f"p{abs(hash(fid))}"), None)


def test_a_second_live_run_on_the_same_domain_is_refused_and_the_first_stops_clean(tmp_path):
    from turnout_twin.rosenv import claim_domain

    with claim_domain() as c:  # a domain nobody holds now
        domain = c.domain_id
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain)}
    err = tmp_path / "first.err"
    first = subprocess.Popen(CLI + ["run", "--rrd", str(tmp_path / "live.rrd")], env=env,
                             stderr=open(err, "w"), stdout=subprocess.DEVNULL)  # noqa: SIM115
    try:
        assert wait_for(lambda: "nodes in /turnout" in err.read_text() or first.poll() is not None, 60), \
            err.read_text()
        kids = psutil.Process(first.pid).children()
        assert len(kids) == 5
        # the rerun node (the slowest to start) has opened its recording: the graph is up
        assert wait_for(lambda: (tmp_path / "live.rrd").is_file(), 60)
        second = subprocess.run(CLI + ["run"], env=env, capture_output=True, text=True, timeout=60)
        assert second.returncode == 1
        assert second.stderr.strip().splitlines() == [
            f"turnout-twin run: error: DDS domain {domain} is in use by another turnout-twin run (pid {first.pid}); "
            "stop it or set ROS_DOMAIN_ID to another domain"]
        first.send_signal(signal.SIGTERM)
        assert first.wait(60) == 0, err.read_text()
    finally:
        if first.poll() is None:
            first.kill()
    assert wait_for(lambda: all(gone(k.pid) for k in kids), 30)
    text = err.read_text()
    # the whole log on a failure: a node that did not stop has its stacks in it
    assert "stopped (ingest=0, profile=0, stiffness=0, forecast=0, rerun=0)" in text and "Traceback" not in text, text


# A node whose clean-up hangs, as a DDS teardown has under load: the watch of run_node, in its own
# process; the hang is an Event nobody sets (for ever, or until the case's own end)
_HANGING_CLEANUP = """
import sys, threading
from turnout_twin.nodes.common import CleanupWatch
case = sys.argv[1]
watch = CleanupWatch(0.5)
if case != "outputs_open":
    watch.outputs_closed()
if case == "quick":
    watch.done()
    sys.exit(5)
threading.Event().wait(None if case == "teardown_hangs" else 6.0)
watch.done()
sys.exit(7)
"""


@pytest.mark.parametrize("case, code, warned", [("quick", 5, False), ("teardown_hangs", 0, True),
                                                ("outputs_open", 7, True)])
def test_a_hanging_clean_up_is_reported_and_ends_once_nothing_is_left_to_write(case, code, warned):
    p = subprocess.run([sys.executable, "-c", _HANGING_CLEANUP, case], capture_output=True, text=True, timeout=60)
    assert p.returncode == code, p.stderr
    assert ("warning: the clean-up has taken 0.5 s" in p.stderr) == warned, p.stderr
    if warned:  # where it hangs: the main thread's stack, in the log
        assert "Current thread" in p.stderr or "Thread 0x" in p.stderr, p.stderr
    # exited without the teardown only when the outputs were closed
    assert ("exiting without the middleware's teardown" in p.stderr) == (case == "teardown_hangs"), p.stderr


def test_a_run_stopped_while_its_nodes_start_is_quiet(tmp_path):
    from turnout_twin.rosenv import claim_domain

    with claim_domain() as c:  # not the test session's own domain, which this process holds
        env = {**os.environ, "ROS_DOMAIN_ID": str(c.domain_id)}
    err = tmp_path / "err"
    p = subprocess.Popen(CLI + ["run"], env=env, stderr=open(err, "w"), stdout=subprocess.DEVNULL)  # noqa: SIM115
    try:
        assert wait_for(lambda: "nodes in /turnout" in err.read_text() or p.poll() is not None, 60), err.read_text()
        kids = psutil.Process(p.pid).children()
        p.send_signal(signal.SIGINT)  # Ctrl-C at once: the nodes are still importing
        assert p.wait(60) == 0
    finally:
        if p.poll() is None:
            p.kill()
    assert wait_for(lambda: all(gone(k.pid) for k in kids), 30)
    text = err.read_text()
    assert "Traceback" not in text and "KeyboardInterrupt" not in text, text


def test_a_bag_whose_blocks_do_not_name_their_turnout_takes_the_one_given(tmp_path):
    import numpy as np

    from turnout_twin.bags import BagError, BagWriter, sensor_block, turnout_for_bag

    with BagWriter(tmp_path / "b") as w:
        for k in range(60):
            w.write("geophone/raw", sensor_block(stamp_ns=10**18 + k, turnout_id="", sensor_kind="geophone",
                                                 channel_ids=["B001-cess"], sample_rate_hz=500.0,
                                                 data=np.zeros((1, 4), np.float32)), 10**18 + k)
    assert turnout_for_bag(tmp_path / "b", "uk_56e1_1in13_usp") == "uk_56e1_1in13_usp"
    with pytest.raises(BagError, match="pass --turnout"):
        turnout_for_bag(tmp_path / "b", None)
