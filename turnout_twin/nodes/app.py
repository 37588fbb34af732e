"""`turnout-twin replay | demo | run`: the node graph as users run it.

replay: start the graph (separate processes, or composed), publish the bag with
/clock and flow control (replay_node), wait for the graph to drain, collect the
final state and write it to the output directory:

    OUT/twin.rrd          rerun recording (written by the rerun node)
    OUT/forecast.json     final Forecast (the `forecast --json` document, no wall time)
    OUT/stiffness.json    final StiffnessEstimate (the `estimate-stiffness --json` document)
    OUT/crossing.json     final CrossingGeometry
    OUT/plan.json         the maintenance plan of the final forecast (the `plan --json` document)
    OUT/replay.json       run facts: messages sent/received per topic, timings, node exit codes
    OUT/report.html       plots (turnout_twin.viz.report)
    OUT/logs/NODE.log     each node's log

Every file is written inside OUT (output paths are confined to the chosen directory).
"""
from __future__ import annotations

import functools
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from turnout_twin_msgs.msg import CrossingGeometry, Forecast, Plan, RailProfileDamage, StiffnessEstimate
from turnout_twin_msgs.msg import Passage as PassageMsg

from turnout_twin.bags import turnout_for_bag
from turnout_twin.bags.messages import stamp_ns
from turnout_twin.interfaces import (
    CROSSING_GEOMETRY,
    DIAGNOSTICS,
    FORECAST,
    PASSAGES,
    PLAN,
    RAIL_PROFILE_DAMAGE,
    STIFFNESS,
)
from turnout_twin.nodes.common import QOS_PASSAGES, QOS_STATE
from turnout_twin.nodes.convert import crossing_json, forecast_json, plan_json, rail_profile_damage_json, stiffness_json
from turnout_twin.nodes.graph import GraphError, GraphProcesses, GraphSpec, run_composed
from turnout_twin.nodes.replay_node import ReplayNode, replay
from turnout_twin.outputs import OutputError, claim_dir
from turnout_twin.replay import ReplayError, first_block_stamps
from turnout_twin.replay.outputs import confined, write_json, write_outputs
from turnout_twin.rosenv import claim_domain

DEMO_BAG = "bags/demo_uk_site"
#: the marker kind of a replay/demo output folder (turnout_twin.outputs)
OUTPUT_KIND = "replay"


class Collector(Node):
    """Keeps the newest state messages and counts passages, for the output files."""

    def __init__(self, *, namespace: str, context) -> None:
        super().__init__("replay_collector", namespace=namespace, context=context)
        self.latest: dict[str, Any] = {}
        self.passage_ids: list[str] = []
        self.diagnostics: dict[str, dict[str, int | str]] = {}
        for topic, typ in ((STIFFNESS, StiffnessEstimate), (FORECAST, Forecast), (CROSSING_GEOMETRY, CrossingGeometry),
                           (PLAN, Plan)):
            self.create_subscription(typ, topic, functools.partial(self.latest.__setitem__, topic), QOS_STATE)
        # measured (profile node) and forecast (forecast node): the newest of each
        self.create_subscription(RailProfileDamage, RAIL_PROFILE_DAMAGE, self.on_damage, QOS_STATE)
        self.create_subscription(PassageMsg, PASSAGES, self.on_passage, QOS_PASSAGES)
        self.create_subscription(DiagnosticArray, DIAGNOSTICS, self.on_diag, 50)

    def on_passage(self, msg: PassageMsg) -> None:
        self.passage_ids.append(msg.passage_id)

    def on_damage(self, msg) -> None:
        self.latest[f"{RAIL_PROFILE_DAMAGE}:{msg.source}"] = msg

    def on_diag(self, msg: DiagnosticArray) -> None:
        for s in msg.status:
            level = int.from_bytes(s.level, "little") if isinstance(s.level, bytes) else int(s.level)
            self.diagnostics[s.name] = {"level": level, "message": s.message,
                                        **{kv.key: kv.value for kv in s.values}}


def replay_bag(bag: str, out_dir: str | Path, *, turnout: str | None = None, params: str = "default",
               rate: float | None = None, composed: bool = False, view: bool = False,
               overrides: dict[str, object] | None = None, title: str | None = None,
               nodes: tuple[str, ...] | None = None, drain_timeout_s: float = 900.0,
               report: bool = True, hook: Callable[[GraphProcesses | None, dict], None] | None = None,
               ) -> dict[str, Any]:
    """Replay `bag` through the node graph into `out_dir`; returns the replay.json document.

    The stiffness and forecast nodes keep their state in `out_dir/state` (emptied first:
    a replay starts from the config), so a node that dies mid-replay and is restarted
    resumes. `hook(graph, reports)` is called every 50 ms while the replay runs, with the
    newest Progress reports (fault injection in tests: kill and restart nodes).
    """
    out = Path(out_dir)
    if not Path(bag).exists():
        from turnout_twin.bags import BagError
        raise BagError(f"{bag}: no such bag")
    if out.resolve() == Path(bag).resolve() or Path(bag).resolve() in out.resolve().parents:
        raise OutputError(f"{out}: inside the bag {bag}; choose an output folder outside it")
    # the bag's turnout (truth.json or frame_id, a name, never a path) must be the one asked for
    turnout = turnout_for_bag(bag, turnout)
    rrd = confined(out, "twin.rrd")
    state_dir = confined(out, "state")
    ov: dict[str, object] = {"use_sim_time": True, "sensor_qos": "replay", "turnout": turnout,
                             "rrd_path": str(rrd), "serve": bool(view), "state_dir": str(state_dir),
                             # replay: the final forecast must use the final state, whatever the timing
                             "rerun_change": 0.0, "run_on_start": False,
                             # and the final stiffness is the recalibration on every passage (no train waits)
                             "recalibration_quiet_s": 0.0,
                             "wait_for_stiffness": True,
                             # a restarted ingest recognises the resend from the bag start by these
                             "replay_first_block_ns": first_block_stamps(bag)}
    ov.update(overrides or {})
    spec = GraphSpec(params=params, overrides=ov) if not nodes else GraphSpec(params=params, overrides=ov,
                                                                               nodes=tuple(nodes))
    # everything checked: now the folder. New or empty, or one of an earlier replay: its results (and
    # state) are removed, so nothing of that run is left beside the new one; anything else is refused
    stale = claim_dir(out, OUTPUT_KIND, what="replay output folder")
    if stale:
        print(f"replay: removed {len(stale)} file(s) of an earlier replay in {out}", file=sys.stderr, flush=True)
    expected = [spec.fqn(n) for n in spec.nodes]
    t0 = time.monotonic()
    graph = None
    stop_composed = threading.Event()
    composed_thread = None
    composed_failure: list[str] = []
    # a DDS domain of its own for the whole run: two replays at once never meet (each would take
    # the other's nodes for its own); the nodes inherit the lock, so it is free only once all are gone
    claim = claim_domain()
    context = rclpy.Context()
    node = collector = None
    doc: dict[str, Any] = {}
    try:
        if composed:
            composed_thread = threading.Thread(target=run_composed, args=(spec,),
                                               kwargs={"stop": stop_composed, "domain_id": claim.domain_id,
                                                       "failure": composed_failure},
                                               name="composed-graph", daemon=True)
            composed_thread.start()
        else:
            graph = GraphProcesses(spec, log_dir=confined(out, "logs"),
                                   env_extra={"ROS_DOMAIN_ID": str(claim.domain_id)}, keep_fds=(claim.fd,))
            graph.start()
        rclpy.init(context=context, args=["--ros-args", "-p", "use_sim_time:=false"], domain_id=claim.domain_id)
        node = ReplayNode(namespace=spec.namespace, context=context)
        collector = Collector(namespace=spec.namespace, context=context)
        if hook is not None:
            node.create_timer(0.05, lambda: hook(graph, node.reports))
        if graph is not None:
            # a node that dies mid-replay ends the replay at once, naming it and its log (a
            # GraphError raised in this timer leaves executor.spin_once); otherwise the replayer
            # would wait on its last report until the stall timeout
            node.create_timer(0.5, graph.check)
        else:
            def composed_alive() -> None:
                if composed_thread is not None and not composed_thread.is_alive():
                    raise GraphError(f"the composed graph stopped: {composed_failure[0] if composed_failure else 'a node failed'}")
            node.create_timer(0.5, composed_alive)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        executor.add_node(collector)
        try:
            summary = replay(node, executor, bag, rate=rate, expected_nodes=expected, drain_timeout_s=drain_timeout_s)
        except ReplayError:
            if graph is not None:
                graph.check()  # a dead node is the better error
            raise
        _spin_for_state(executor, node, collector)
        doc = summary.to_json_dict()
        doc.update(turnout=turnout, params=str(spec.params_path), composed=composed, domain_id=claim.domain_id,
                   passages=len(collector.passage_ids), passages_unique=len(set(collector.passage_ids)),
                   received={f"{r.node} {r.input_topic}": r.received for r in node.reports.values()},
                   diagnostics=collector.diagnostics)
        state = dict(collector.latest)
    finally:
        for n in (node, collector):
            if n is not None:
                n.destroy_node()
        rclpy.try_shutdown(context=context)
        if graph is not None:
            doc["exit_codes"] = graph.stop()
        if composed_thread is not None:
            stop_composed.set()
            composed_thread.join(30)
        claim.release()
    files = write_outputs(out, _state_docs(state), doc, bag=bag, turnout=turnout, report=report,
                          title=title or f"turnout-twin replay of {bag}")
    doc["wall_time_total_s"] = round(time.monotonic() - t0, 2)
    doc["files"] = files
    write_json(confined(out, "replay.json"), doc)
    return doc


def _spin_for_state(executor, node: ReplayNode, collector: Collector, timeout_s: float = 30.0) -> None:
    """Until the collector holds each stage's newest output (it is a late-joining, transient-local reader)."""
    newest: dict[str, int] = {}
    for r in node.reports.values():
        if r.output_topic in (STIFFNESS, FORECAST, CROSSING_GEOMETRY) and r.published:
            newest[r.output_topic] = max(newest.get(r.output_topic, 0), r.last_output_stamp_ns)

    def plan_of_final_forecast() -> bool:
        fc, plan = collector.latest.get(FORECAST), collector.latest.get(PLAN)
        if fc is None or not fc.plan_follows:
            return True
        return plan is not None and stamp_ns(plan.forecast_stamp) == stamp_ns(fc.header.stamp)

    def have_all() -> bool:
        return (all(t in collector.latest and stamp_ns(collector.latest[t].header.stamp) == s
                    for t, s in newest.items()) and plan_of_final_forecast())

    end = time.monotonic() + timeout_s
    while not have_all() and time.monotonic() < end:
        executor.spin_once(timeout_sec=0.05)
    if not have_all():
        raise ReplayError(f"the final state did not reach the collector within {timeout_s:.0f} s")


def _state_docs(state: dict[str, Any]) -> dict[str, dict]:
    """The JSON documents of the final state messages (turnout_twin.replay.outputs writes them); the
    plan only if it is the plan of the final forecast."""
    docs = {}
    if STIFFNESS in state:
        docs["stiffness"] = stiffness_json(state[STIFFNESS])
    if FORECAST in state:
        docs["forecast"] = forecast_json(state[FORECAST])
    if CROSSING_GEOMETRY in state:
        docs["crossing"] = crossing_json(state[CROSSING_GEOMETRY])
    for source in ("measured", "forecast"):
        if f"{RAIL_PROFILE_DAMAGE}:{source}" in state:
            docs[f"profile_damage_{source}"] = rail_profile_damage_json(state[f"{RAIL_PROFILE_DAMAGE}:{source}"])
    plan = state.get(PLAN)
    if plan is not None and FORECAST in state and stamp_ns(plan.forecast_stamp) == stamp_ns(state[FORECAST].header.stamp):
        docs["plan"] = plan_json(plan)
    return docs


def _demo_bag() -> Path:
    """The bundled demo bag: in the checkout, or where setup.py installed it (share/turnout_twin/bags)."""
    from turnout_twin.config.paths import data_dirs
    name = Path(DEMO_BAG).name
    for d in data_dirs("bags"):
        if (d / name).is_dir():
            return d / name
    from turnout_twin.bags import BagError
    raise BagError(f"{name}: the bundled demo bag is missing (looked in: "
                   f"{', '.join(map(str, data_dirs('bags'))) or 'no bags folder found'})")
