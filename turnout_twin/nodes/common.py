"""What every turnout-twin node shares: QoS, validated parameters, diagnostics, main().

Importing this module (via turnout_twin.nodes) has already configured DDS on loopback.
"""
from __future__ import annotations

import math
import time
from collections import Counter
from collections.abc import Callable, Sequence
from typing import Any

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from turnout_twin.interfaces import DEFAULT_NAMESPACE, DIAGNOSTICS

#: state topics (stiffness, crossing/geometry, forecast): a late subscriber gets the latest
QOS_STATE = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: passages: events, but a restarted consumer should get the recent ones (idempotent by id)
QOS_PASSAGES = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=200, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: raw sensor streams from live drivers: SensorDataQoS-like
QOS_SENSOR_LIVE = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=50, reliability=ReliabilityPolicy.BEST_EFFORT,
                             durability=DurabilityPolicy.VOLATILE)
#: raw sensor streams from a replay: nothing may be lost
QOS_SENSOR_REPLAY = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=2000, reliability=ReliabilityPolicy.RELIABLE,
                               durability=DurabilityPolicy.VOLATILE)


def sensor_qos(mode: str) -> QoSProfile:
    """QoS of raw sensor topics: "live" (best effort) or "replay" (reliable)."""
    if mode not in ("live", "replay"):
        raise ValueError(f"parameter sensor_qos: expected 'live' or 'replay', got {mode!r}")
    return QOS_SENSOR_LIVE if mode == "live" else QOS_SENSOR_REPLAY


class TwinNode(Node):
    """A node with declared, validated parameters and /diagnostics (health + counters)."""

    def __init__(self, name: str, *, namespace: str = DEFAULT_NAMESPACE, diagnostics_period_s: float = 1.0,
                 **kwargs: Any) -> None:
        super().__init__(name, namespace=namespace, **kwargs)
        self.counters: Counter[str] = Counter()
        self._status: tuple[bytes, str] = (DiagnosticStatus.OK, "running")
        self._last_warn: dict[str, float] = {}
        self._diag_pub = self.create_publisher(DiagnosticArray, DIAGNOSTICS, 10)
        self.create_timer(diagnostics_period_s, self.publish_diagnostics)

    # parameters ------------------------------------------------------------------------------
    def param(self, name: str, default: Any, description: str, *, min_value: float | None = None,
              max_value: float | None = None, choices: Sequence[str] | None = None) -> Any:
        """Declare a parameter with its description and range and return its validated value.

        Raises:
            ValueError: the value is out of range / not a choice (names the parameter).
        """
        desc = ParameterDescriptor(description=description)
        if isinstance(default, bool):
            pass
        elif isinstance(default, int) and (min_value is not None or max_value is not None):
            desc.integer_range = [IntegerRange(from_value=int(min_value if min_value is not None else -2**31),
                                               to_value=int(max_value if max_value is not None else 2**31 - 1), step=0)]
        elif isinstance(default, float) and (min_value is not None or max_value is not None):
            desc.floating_point_range = [FloatingPointRange(
                from_value=float(min_value if min_value is not None else -math.inf),
                to_value=float(max_value if max_value is not None else math.inf), step=0.0)]
        if choices:
            desc.additional_constraints = "one of: " + ", ".join(choices)
        value = self.declare_parameter(name, default, desc).value
        if choices and value not in choices:
            raise ValueError(f"parameter {name}: expected one of {list(choices)}, got {value!r}")
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            if (min_value is not None and value < min_value) or (max_value is not None and value > max_value):
                raise ValueError(f"parameter {name}: expected a value in [{min_value}, {max_value}], got {value}")
        return value

    # health ----------------------------------------------------------------------------------
    def count(self, key: str, n: int = 1) -> None:
        self.counters[key] += n

    def report_bad_input(self, what: str, error: Exception | str) -> None:
        """Count a rejected input and log it (at most once per second per kind): the node goes on."""
        self.counters[f"bad_{what}"] += 1
        now = time.monotonic()
        if now - self._last_warn.get(what, -1e9) >= 1.0:
            self._last_warn[what] = now
            self.get_logger().warning(f"rejected {what} (total {self.counters[f'bad_{what}']}): {error}")

    def set_status(self, level: bytes, message: str) -> None:
        self._status = (level, message)

    def publish_diagnostics(self) -> None:
        level, message = self._status
        status = DiagnosticStatus(level=level, name=self.get_fully_qualified_name(), message=message,
                                  hardware_id=self.get_namespace())
        status.values = [KeyValue(key=k, value=str(v)) for k, v in sorted(self.counters.items())]
        arr = DiagnosticArray(status=[status])
        arr.header.stamp = self.get_clock().now().to_msg()
        self._diag_pub.publish(arr)


def run_node(factory: Callable[[], Node], args: list[str] | None = None) -> int:
    """Standard main: init, spin until SIGINT/SIGTERM, destroy, shut down. Returns the exit code."""
    rclpy.init(args=args)
    node = None
    try:
        node = factory()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ValueError as exc:  # bad parameter: one clear line, non-zero exit
        print(f"error: {exc}", flush=True)
        return 2
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
