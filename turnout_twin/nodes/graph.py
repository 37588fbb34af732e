"""The node graph: which nodes, their parameters, and how they are started.

Separate processes (as a launch file would; the default) or composed in one process
with a multi-threaded executor. Parameters come from a ROS 2 parameter file in
config/graph/ (validated by each node on start) plus command-line overrides. Every
child process gets the loopback-only DDS environment (turnout_twin.rosenv).
"""
from __future__ import annotations

import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

from turnout_twin.config.paths import config_path
from turnout_twin.interfaces import DEFAULT_NAMESPACE
from turnout_twin.rosenv import child_environ

#: node name -> module with main() and the node class
NODE_MODULES = {
    "ingest": ("turnout_twin.nodes.ingest_node", "IngestNode"),
    "profile": ("turnout_twin.nodes.profile_node", "ProfileNode"),
    "stiffness": ("turnout_twin.nodes.stiffness_node", "StiffnessNode"),
    "forecast": ("turnout_twin.nodes.forecast_node", "ForecastNode"),
    "rerun": ("turnout_twin.nodes.rerun_node", "RerunNode"),
}
DEFAULT_NODES = ("ingest", "profile", "stiffness", "forecast", "rerun")
DEFAULT_PARAMS = "default"


class GraphError(RuntimeError):
    """A node could not be started or died; the message names it and where its log is."""


def params_file(name_or_path: str) -> Path:
    """A graph parameter file: a path or a bundled name (config/graph/NAME.yaml)."""
    p = Path(name_or_path)
    if p.suffix in (".yaml", ".yml") and p.is_file():
        return p
    return config_path("graph", name_or_path)


def ros_value(v: object) -> str:
    """A parameter override value as `-p name:=value` expects it (YAML)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(ros_value(x) for x in v) + "]"
    if isinstance(v, str):
        return "'" + v.replace("'", "''") + "'"
    return repr(v)


@dataclass
class GraphSpec:
    """What to start: nodes, namespace, parameter file and overrides (applied to every node)."""

    nodes: tuple[str, ...] = DEFAULT_NODES
    namespace: str = DEFAULT_NAMESPACE
    params: str = DEFAULT_PARAMS
    overrides: dict[str, object] = field(default_factory=dict)
    node_overrides: dict[str, dict[str, object]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        unknown = [n for n in self.nodes if n not in NODE_MODULES]
        if unknown:
            raise GraphError(f"unknown node(s) {unknown}; known: {sorted(NODE_MODULES)}")
        self.params_path = params_file(self.params)

    def fqn(self, node: str) -> str:
        return f"{self.namespace.rstrip('/')}/{node}"

    def ros_args(self, node: str | None = None) -> list[str]:
        args = ["--ros-args", "-r", f"__ns:={self.namespace}", "--params-file", str(self.params_path)]
        merged = dict(self.overrides)
        if node is not None:
            merged.update(self.node_overrides.get(node, {}))
        for k, v in merged.items():
            args += ["-p", f"{k}:={ros_value(v)}"]
        return args


class GraphProcesses:
    """The graph as one child process per node; stop() is idempotent."""

    def __init__(self, spec: GraphSpec, *, log_dir: Path | None = None, env_extra: dict[str, str] | None = None):
        self.spec = spec
        self.log_dir = log_dir
        self.env = child_environ(env_extra)
        self.procs: dict[str, subprocess.Popen] = {}
        self._logs: dict[str, IO] = {}

    def start(self, only: tuple[str, ...] | None = None) -> None:
        for name in only or self.spec.nodes:
            self.start_node(name)

    def start_node(self, name: str) -> subprocess.Popen:
        module, _ = NODE_MODULES[name]
        cmd = [sys.executable, "-m", module, *self.spec.ros_args(name)]
        out: IO | None = None
        if self.log_dir is not None:
            self.log_dir.mkdir(parents=True, exist_ok=True)
            out = open(self.log_dir / f"{name}.log", "ab")  # noqa: SIM115 - closed in stop()
            self._logs[name] = out
        self.procs[name] = subprocess.Popen(cmd, env=self.env, stdout=out, stderr=subprocess.STDOUT if out else None,
                                            start_new_session=True)
        return self.procs[name]

    def log_of(self, name: str) -> str:
        return str(self.log_dir / f"{name}.log") if self.log_dir else "stderr"

    def resources(self) -> dict[str, tuple[float, int, int]]:
        """Per running node: resident memory (MB), open file descriptors, threads (soak checks)."""
        import psutil

        out = {}
        for name, p in self.procs.items():
            try:
                ps = psutil.Process(p.pid)
                with ps.oneshot():
                    out[name] = (ps.memory_info().rss / 1e6, ps.num_fds(), ps.num_threads())
            except psutil.Error:  # exited between poll and sample
                continue
        return out

    def check(self) -> None:
        """Raise GraphError if a node has exited."""
        for name, p in self.procs.items():
            if p.poll() is not None:
                raise GraphError(f"node {name} exited with code {p.returncode} (log: {self.log_of(name)})")

    def stop(self, timeout_s: float = 15.0) -> dict[str, int | None]:
        """Stop every node (all signalled at once, so this takes one timeout, not one per node)."""
        codes = self._stop(list(self.procs), timeout_s)
        for f in self._logs.values():
            f.close()
        self._logs.clear()
        return codes

    def _stop(self, names: list[str], timeout_s: float) -> dict[str, int | None]:
        procs = {n: self.procs[n] for n in names if n in self.procs}
        for sig, wait in ((signal.SIGINT, timeout_s), (signal.SIGTERM, 5.0), (signal.SIGKILL, 5.0)):
            alive = [p for p in procs.values() if p.poll() is None]
            if not alive:
                break
            for p in alive:
                try:
                    p.send_signal(sig)
                except ProcessLookupError:
                    pass
            end = time.monotonic() + wait
            for p in alive:
                try:
                    p.wait(max(0.0, end - time.monotonic()))
                except subprocess.TimeoutExpired:
                    pass
        return {n: p.poll() for n, p in procs.items()}


def run_processes(spec: GraphSpec) -> int:
    """`turnout-twin run`: start the graph, wait for SIGINT/SIGTERM, stop it. Returns the exit code."""
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    graph = GraphProcesses(spec)
    graph.start()
    print(f"turnout-twin run: {len(graph.procs)} nodes in {spec.namespace} (domain "
          f"{graph.env['ROS_DOMAIN_ID']}, loopback only); SIGINT/SIGTERM stops", file=sys.stderr, flush=True)
    code = 0
    try:
        while not stop.wait(0.5):
            try:
                graph.check()
            except GraphError as exc:
                print(f"turnout-twin run: error: {exc}", file=sys.stderr, flush=True)
                code = 1
                break
    finally:
        codes = graph.stop()
    print(f"turnout-twin run: stopped ({', '.join(f'{k}={v}' for k, v in codes.items())})", file=sys.stderr)
    return code


def run_composed(spec: GraphSpec, *, stop: threading.Event | None = None) -> int:
    """All nodes of `spec` in this process, one multi-threaded executor, until SIGINT/SIGTERM or `stop`."""
    import importlib

    import rclpy
    from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor

    stop = stop or threading.Event()
    from rclpy.signals import SignalHandlerOptions

    context = rclpy.Context()
    main = threading.current_thread() is threading.main_thread()
    rclpy.init(args=["turnout-twin", *spec.ros_args()], context=context,
               signal_handler_options=SignalHandlerOptions.ALL if main else SignalHandlerOptions.NO)
    nodes = []
    code = 0
    try:
        for name in spec.nodes:
            module, cls = NODE_MODULES[name]
            nodes.append(getattr(importlib.import_module(module), cls)(context=context))
        executor = MultiThreadedExecutor(num_threads=max(2, len(nodes)), context=context)
        for n in nodes:
            executor.add_node(n)
        print(f"turnout-twin run --composed: {len(nodes)} nodes in {spec.namespace}, one process",
              file=sys.stderr, flush=True)
        while not stop.is_set() and context.ok():
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr, flush=True)
        code = 2
    finally:
        for n in nodes:
            n.destroy_node()
        rclpy.try_shutdown(context=context)
    return code


__all__ = ["DEFAULT_NODES", "GraphError", "GraphProcesses", "GraphSpec", "NODE_MODULES", "params_file",
           "run_composed", "run_processes"]
