"""forecast node: StiffnessEstimate + CrossingGeometry -> Forecast (docs/physics.md#forecast-loop).

Adapter over turnout_twin.forecast: the damage forecast is re-run in a worker thread
when the stiffness estimate has changed by more than `rerun_change` (relative, any
observed bearer end) since the last run, when the crossing geometry arrives, or every
`period_s`; callbacks only record the newest state. Published reliable + transient local.

After each forecast the node runs the maintenance plan (turnout_twin.plan: the regime's
interventions over `plan_years` from the current state, limits from config/limits) and
publishes it on `plan` (turnout_twin_msgs/Plan: the next intervention with its band, and the
whole `plan --json` document), also reliable + transient local; `plan_years` 0 turns it off.
The Forecast says whether a plan follows (`plan_follows`), the Plan which forecast it follows
(`forecast_stamp`); the node counts as busy on the flow topic until that plan is out, so a
replay ends with the plan of its final state.

With `state_dir` set, the newest inputs (stiffness, its source and traffic, the crossing
change) are saved atomically on every change (turnout_twin.forecast.state.ForecastInputs); a restarted node
starts from them instead of the config, so its first forecast already reflects the twin.
"""
from __future__ import annotations

import datetime as dt
import json
import sys
import threading
import time
from pathlib import Path

import numpy as np
from diagnostic_msgs.msg import DiagnosticStatus
from turnout_twin_msgs.msg import CrossingGeometry, Forecast, Plan, RailProfileDamage, StiffnessEstimate

from turnout_twin.bags.messages import stamp_ns
from turnout_twin.config import SIDES, load_traffic, load_turnout
from turnout_twin.forecast.loop import ForecastCancelled, forecast
from turnout_twin.forecast.state import ForecastInputs, initial_state
from turnout_twin.interfaces import CROSSING_GEOMETRY, FORECAST, PLAN, RAIL_PROFILE_DAMAGE, STIFFNESS
from turnout_twin.nodes.common import QOS_STATE, TwinNode, run_node
from turnout_twin.nodes.convert import rail_profile_damage_fields
from turnout_twin.persist import move_aside


class ForecastNode(TwinNode):
    def __init__(self, **kwargs) -> None:
        super().__init__("forecast", **kwargs)
        self.turnout = load_turnout(self.param("turnout", "uk_56e1_1in13_usp", "turnout config (config/turnouts)"))
        self.traffic = load_traffic(self.param("traffic", "uk_mixed", "traffic mix (config/traffic)"))
        self.horizon = self.param("horizon_mgt", 5.0, "forecast horizon beyond the traffic carried, MGT",
                                  min_value=0.01, max_value=1000.0)
        self.samples = self.param("samples", 1, "Monte-Carlo samples behind the bands (1: none)", min_value=1,
                                  max_value=200)
        self.rerun_change = self.param("rerun_change", 0.05, "re-run when a bearer end's stiffness moved by more "
                                                            "than this fraction since the last run, -",
                                       min_value=0.0, max_value=10.0)
        period = self.param("period_s", 3600.0, "re-run at least this often, s", min_value=1.0, max_value=1e7)
        self.debounce_s = self.param("debounce_s", 1.5, "start a run only once its inputs have been quiet this long "
                                     "(wall time; at most 10x this in all): a burst of estimates, as in a replay, "
                                     "costs one forecast, not one per estimate, s", min_value=0.0, max_value=60.0)
        self.wait_for_stiffness = self.param("wait_for_stiffness", False, "no forecast before the first "
                                             "StiffnessEstimate (a replay turns this on: the config stiffness "
                                             "forecast would only compete with the calibration)")
        run_on_start = self.param("run_on_start", True, "forecast from the config stiffness at start, before any "
                                                        "estimate arrives (a replay turns this off)")
        self.threads = self.param("threads", 2, "forecast samples side by side in this many threads (the VTI "
                                  "releases the GIL; 1: one after the other)", min_value=1, max_value=4)
        self.plan_years = self.param("plan_years", 1.0, "horizon of the maintenance plan published on 'plan', years "
                                     "(0: no plan)", min_value=0.0, max_value=50.0)
        self.plan_samples = self.param("plan_samples", 1, "Monte-Carlo samples behind the plan's bands", min_value=1,
                                       max_value=50)
        self.plan_dip_groups = self.param("plan_dip_groups", 1, "the traffic's dips merged into this many groups in "
                                          "the plan (speed)", min_value=1, max_value=100)
        regime = self.param("regime", "condition_based", "maintenance regime of the plan (config/regimes)")
        limits = self.param("limits", "default", "limits of the plan (config/limits)")
        state_dir = self.param("state_dir", "", "directory of the node's state file (empty: no persistence)")
        self.state_path = Path(state_dir) / f"forecast_{self.turnout.name}.json" if state_dir else None
        self.pub = self.create_publisher(Forecast, FORECAST, QOS_STATE)
        self.plan_pub = self.create_publisher(Plan, PLAN, QOS_STATE)
        # the forecast's rail profile damage, when its forecast has the block
        self.damage_pub = self.create_publisher(RailProfileDamage, RAIL_PROFILE_DAMAGE, QOS_STATE)
        # checked at start: a bad limits or regime file stops the node with one line, not every plan run
        from turnout_twin.plan import line_speed_kmh, load_limits, load_regime
        self.limits = load_limits(limits, speed_kmh=line_speed_kmh(self.traffic))
        self.regime = load_regime(regime, known_limits=tuple(self.limits.names()),
                                  profile_limits=self.limits.profile_limit_map())
        for topic in (STIFFNESS, CROSSING_GEOMETRY):
            self.flow_input(topic, FORECAST)
        self.create_subscription(StiffnessEstimate, STIFFNESS, self.on_stiffness, QOS_STATE)
        self.create_subscription(CrossingGeometry, CROSSING_GEOMETRY, self.on_crossing, QOS_STATE)
        self.create_timer(period, self.request)
        self._lock = threading.Lock()
        self._wake = threading.Event()
        self._stop = False
        self._cancel = threading.Event()
        self.k = np.array(self.turnout.trackbed_stiffness_n_per_m, float)
        self.k_std: np.ndarray | None = None
        self.k_last_run: np.ndarray | None = None
        self.source = "config"
        self.mgt = 0.0
        self.crossing_change_m = 0.0
        self._restore()
        self._plan_wake = threading.Event()
        self._plan_inputs: tuple | None = None
        # the node is busy (flow) while a forecast runs or a plan is due: a replay ends with both
        self._forecasting = False
        self._planning = False
        self._worker = self.start_worker(self._work, "forecast-worker")
        if self.plan_years > 0:
            self._plan_worker = self.start_worker(self._plan_work, "plan-worker")
        if run_on_start:
            self.request()

    def on_stiffness(self, msg: StiffnessEstimate) -> None:
        self.flow_received(STIFFNESS)
        try:
            self._on_stiffness(msg)
        finally:
            self.flow_done(STIFFNESS, stamp_ns(msg.header.stamp))

    def _on_stiffness(self, msg: StiffnessEstimate) -> None:
        self.count("stiffness_received")
        k, sd = self.k.copy(), np.zeros_like(self.k)
        known = 0
        for bid, side, kk, ss, _observed in zip(msg.bearer_ids, msg.sides, msg.trackbed_stiffness_n_per_m,
                                          msg.trackbed_stiffness_std_n_per_m, msg.observed):
            if bid not in self.turnout.bearer_ids or side not in SIDES or not np.isfinite(kk) or kk <= 0:
                continue
            b, s = self.turnout.bearer_ids.index(bid), SIDES.index(side)
            k[b, s], sd[b, s] = kk, ss
            known += 1
        if known == 0:
            self.report_bad_input("stiffness", f"no bearer of {self.turnout.name} in estimate {msg.last_passage_id!r}")
            return
        with self._lock:
            self.k, self.k_std, self.source, self.mgt = k, sd, msg.last_passage_id or "estimate", float(msg.traffic_mgt)
            changed = self.k_last_run is None or np.max(np.abs(k / self.k_last_run - 1)) > self.rerun_change
            self._save()
        if changed:
            self.request()

    def on_crossing(self, msg: CrossingGeometry) -> None:
        self.flow_received(CROSSING_GEOMETRY)
        self.count("crossing_received")
        with self._lock:
            self.crossing_change_m = max(0.0, -float(msg.max_vertical_change_m))
            self._save()
        self.request()
        self.flow_done(CROSSING_GEOMETRY, stamp_ns(msg.header.stamp))

    def request(self) -> None:
        if self.wait_for_stiffness and self.source == "config":
            return
        self.flow_busy(True, then=self._wake.set)

    def _work(self) -> None:
        while not self._stop:
            self._wake.wait()
            self._forecasting = True   # before the clear: one of the two is always seen by _plan_work
            self._wake.clear()
            # newer inputs within the debounce time: wait for the burst to end (bounded)
            end = time.monotonic() + 10 * self.debounce_s
            while (not self._stop and self.debounce_s > 0 and time.monotonic() < end
                   and self._wake.wait(self.debounce_s)):
                self._wake.clear()
            if self._stop:
                return
            try:
                self._run()
            except Exception as exc:  # noqa: BLE001 - a failed run is reported, the node goes on
                self.report_bad_input("forecast_run", exc)
            self._forecasting = False
            self.flow_busy(False, unless=lambda: self._wake.is_set() or self._planning
                           or self._plan_inputs is not None)

    def _run(self) -> None:
        with self._lock:
            k, sd, source, mgt, dc = self.k.copy(), self.k_std, self.source, self.mgt, self.crossing_change_m
        state = initial_state(self.turnout, trackbed_stiffness_n_per_m=k, trackbed_stiffness_std_n_per_m=sd,
                              crossing_change_m=dc, mgt=mgt)
        # the samples side by side (the graph's other nodes are mostly idle by then); a stop sets
        # the cancel event, so it waits for one step of the running samples, not for the pool
        try:
            res = forecast(self.turnout, self.traffic, mgt + self.horizon, state=state, samples=self.samples,
                           progress=False, structural=True, threads=self.threads, cancel=self._cancel)
        except ForecastCancelled:
            return
        msg = Forecast()
        for key, value in res.to_message_fields(stiffness_source=source, plan_follows=self.plan_years > 0).items():
            setattr(msg, key, value.tolist() if isinstance(value, np.ndarray) else value)
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.header.frame_id = self.turnout.name
        if self.plan_years > 0:
            # the plan runs in a thread of its own, the newest inputs only: it takes longer than the
            # forecast, and the next forecast need not wait for it (the flow does: busy until it is out)
            with self._lock:
                self._plan_inputs = (k, sd, source, mgt, dc, msg.header.stamp)
        self.pub.publish(msg)
        self.flow_published(FORECAST, stamp_ns(msg.header.stamp))
        self._publish_damage(res, msg.header.stamp)
        with self._lock:
            self.k_last_run = k
        self.count("forecasts_published")
        self.get_logger().info(f"forecast from {mgt:.3f} to {mgt + self.horizon:.2f} MGT (stiffness from {source}): "
                               f"{res.steps} steps, {res.samples} samples, {res.wall_time_s:.1f} s")
        self.set_status(DiagnosticStatus.OK, f"forecast to {mgt + self.horizon:.2f} MGT in {res.steps} steps, "
                                             f"{res.wall_time_s:.1f} s (stiffness from {source})")
        if self.plan_years > 0:
            self._plan_wake.set()

    def _publish_damage(self, res, stamp) -> None:
        """The forecast's ``profile_damage`` block on rail/profile_damage (nothing when it has none)."""
        from turnout_twin.plan.profile import profile_block_of
        got = profile_block_of(res.to_json_dict())
        if got is None:
            return
        block, mgt = got
        msg = RailProfileDamage()
        for key, value in rail_profile_damage_fields({**block, "mgt": mgt}, source="forecast",
                                                     turnout_id=self.turnout.name).items():
            setattr(msg, key, value)
        msg.header.stamp = stamp
        msg.header.frame_id = self.turnout.name
        self.damage_pub.publish(msg)
        self.count("profile_damage_published")

    def _plan_work(self) -> None:
        while not self._stop:
            self._plan_wake.wait()
            self._plan_wake.clear()
            if self._stop:
                return
            with self._lock:
                self._planning = True
                inputs, self._plan_inputs = self._plan_inputs, None
            try:
                if inputs is not None:
                    self._plan(*inputs)
            except Exception as exc:  # noqa: BLE001 - a failed plan is reported, the node goes on
                self.report_bad_input("plan_run", exc)
            finally:
                self._planning = False
                self.flow_busy(False, unless=lambda: self._wake.is_set() or self._forecasting
                               or self._plan_inputs is not None)

    def _plan(self, k, sd, source: str, mgt: float, dc: float, forecast_stamp) -> None:
        from turnout_twin.plan import PlanSettings, run_plan
        from turnout_twin.plan.planner import plan_message_fields
        now_ns = self.get_clock().now().nanoseconds
        start = dt.datetime.fromtimestamp(now_ns / 1e9, dt.UTC).date()
        doc = run_plan(self.turnout, self.traffic, limits=self.limits, regime=self.regime,
                       settings=PlanSettings(years=self.plan_years, samples=self.plan_samples,
                                             dip_groups=self.plan_dip_groups, start_date=start, structural=False),
                       state_stiffness=k, stiffness_std=sd, start_mgt=mgt, crossing_change_m=dc)
        msg = Plan()
        for key, value in plan_message_fields(doc, stiffness_source=source).items():
            setattr(msg, key, value)
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.header.frame_id = self.turnout.name
        msg.forecast_stamp = forecast_stamp
        msg.document_json = json.dumps(doc, allow_nan=False)   # as `plan --json` writes it
        self.plan_pub.publish(msg)
        self.count("plans_published")
        nxt = f"{msg.next_kind} at {msg.next_mgt:.2f} MGT ({msg.next_date})" if msg.next_kind else "none"
        self.get_logger().info(f"plan over {self.plan_years:g} years: next intervention {nxt}; "
                               f"{len(msg.intervention_kinds)} interventions, {doc['wall_time_s']:.1f} s")

    def _save(self) -> None:
        """Under self._lock."""
        if self.state_path is None:
            return
        ForecastInputs(self.turnout.name, self.k, self.k_std, self.source, self.mgt, self.crossing_change_m).save(
            self.state_path)

    def _restore(self) -> None:
        if self.state_path is None:
            return
        try:
            saved = ForecastInputs.load(self.state_path, turnout=self.turnout.name, shape=self.k.shape)
        except (KeyError, TypeError, ValueError) as exc:  # StateError names the file and the key
            moved = move_aside(self.state_path)
            self.report_bad_input("state_file", f"{exc}; moved to {moved}, starting afresh")
            return
        if saved is None:
            return
        self.k, self.k_std, self.source = saved.stiffness_n_per_m, saved.stiffness_std_n_per_m, saved.source
        self.mgt, self.crossing_change_m = saved.traffic_mgt, saved.crossing_change_m
        self.count("state_restored")

    def destroy_node(self) -> None:
        self._stop = True
        self._cancel.set()
        self._wake.set()
        self._plan_wake.set()
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    return run_node(ForecastNode, args)


if __name__ == "__main__":
    sys.exit(main())
