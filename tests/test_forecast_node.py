"""forecast node: a StiffnessEstimate message in, a Forecast out that uses it."""
from __future__ import annotations

import numpy as np
import pytest

from rosutil import spin_until

pytestmark = [pytest.mark.ros, pytest.mark.timeout(180)]


def test_stiffness_estimate_drives_a_forecast(ros_context, executor):
    from rclpy.node import Node
    from rclpy.parameter import Parameter
    from turnout_twin.config import SIDES, load_turnout
    from turnout_twin.nodes.common import QOS_STATE
    from turnout_twin.nodes.forecast_node import ForecastNode
    from turnout_twin_msgs.msg import Forecast, StiffnessEstimate

    t = load_turnout("at_60e1_500_1in12")
    node = ForecastNode(context=ros_context, parameter_overrides=[
        Parameter("turnout", value=t.name), Parameter("traffic", value="er20_vienna"),
        Parameter("horizon_mgt", value=1.0)])
    probe = Node("probe", namespace="/turnout", context=ros_context)
    executor.add_node(node)
    executor.add_node(probe)
    got: list[Forecast] = []
    probe.create_subscription(Forecast, "forecast", got.append, QOS_STATE)
    # the first run (config stiffness) happens on start
    assert spin_until(executor, lambda: any(f.stiffness_source == "config" for f in got), 120), node.counters
    est = StiffnessEstimate(turnout_id=t.name, last_passage_id="p-42", traffic_mgt=3.0, passages_used=5)
    for b, bid in enumerate(t.bearer_ids):
        for s, side in enumerate(SIDES):
            est.bearer_ids.append(bid)
            est.sides.append(side)
            est.trackbed_stiffness_n_per_m.append(float(t.trackbed_stiffness_n_per_m[b, s]) * 0.5)
            est.trackbed_stiffness_std_n_per_m.append(0.0)
            est.observed.append(True)
    pub = probe.create_publisher(StiffnessEstimate, "stiffness", QOS_STATE)
    pub.publish(est)
    assert spin_until(executor, lambda: any(f.stiffness_source == "p-42" for f in got), 120), node.counters
    base = next(f for f in got if f.stiffness_source == "config")
    soft = next(f for f in got if f.stiffness_source == "p-42")
    assert soft.start_mgt == pytest.approx(3.0) and soft.mgt[-1] == pytest.approx(4.0)
    assert base.mgt[-1] == pytest.approx(1.0)
    S, B = soft.steps, len(soft.bearer_ids)
    assert len(soft.settlement_m) == S * B and len(soft.crossing_change_m) == S
    # half the trackbed stiffness spreads the load over more bearers: lower ballast pressure,
    # and with the Sato threshold (seed 003) less settlement than the config's stiffness gives
    final_soft = np.asarray(soft.settlement_m).reshape(B, S)[:, -1]   # bearer-major: b * steps + s
    final_base = np.asarray(base.settlement_m).reshape(len(base.bearer_ids), base.steps)[:, -1]
    assert final_base.max() > final_soft.max()
