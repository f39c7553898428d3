"""Latency monitor node: watches the timing of every rths topic (core: rths_system.monitor).

Parameters: ``dt`` (s, default 1/1024), ``summary_path`` (JSON written at the end, '' = none),
``diagnostics_period_s`` (default 1.0).  Publishes ``diagnostic_msgs/DiagnosticArray`` on
``/diagnostics``: one status per topic (rate, jitter, latency, dropped/duplicated/out-of-order)
and one for the loop (loop latency p50/p99/max, deadline misses).
"""

from __future__ import annotations

import json
import pathlib
import sys
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

import rths_interfaces.msg as M
from rths_common import topics
from rths_common.node import RthsNode, main_single, stamp
from rths_system.monitor import LatencyMonitor

_TYPES = {
    topics.TRUCK_RESPONSE: M.TruckResponse,
    topics.INTERFACE_COMMAND: M.InterfaceCommand,
    topics.SENSORS: M.SensorOutputs,
    topics.DAMPER_COMMAND: M.DamperCommand,
    topics.DAMPER_MEASUREMENT: M.DamperMeasurement,
}


def _kv(d: dict, prefix: str = "") -> list:
    out = []
    for key, v in d.items():
        if isinstance(v, dict):
            out.extend(_kv(v, f"{prefix}{key}."))
        else:
            out.append(KeyValue(key=f"{prefix}{key}", value="" if v is None else (f"{v:.6g}" if isinstance(v, float) else str(v))))
    return out


class LatencyMonitorNode(RthsNode):
    def __init__(self):
        super().__init__("latency_monitor")
        self.core = LatencyMonitor(float(self.declare_parameter("dt", 1.0 / 1024.0).value))
        self.summary_path = self.declare_parameter("summary_path", "").value
        period = float(self.declare_parameter("diagnostics_period_s", 1.0).value)
        self.drain_s = float(self.declare_parameter("drain_s", 0.3).value)
        self.diag_pub = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, 10)
        subs = []
        for topic, cls in _TYPES.items():
            subs.append(self.create_subscription(cls, topic, self._make_cb(topic, topics.RTHS_TOPICS[topic]), self.qos, raw=True))
        self.create_subscription(M.StepHeartbeat, topics.HEARTBEAT, self._make_cb(topics.HEARTBEAT, topics.RTHS_TOPICS[topics.HEARTBEAT]), self.qos, raw=True)
        self.require_matched(subscriptions=subs)
        self.node_states = {}
        self.node_stale = {}
        self.create_timer(period, self.publish_diagnostics)

    def _make_cb(self, topic, typename):
        core = self.core

        peek = topics.peek_header_k

        def cb(raw):  # raw CDR: the monitor needs only the stamp and k (no deserialisation)
            recv = time.time_ns()
            st, k = peek(raw)
            core.on_message(topic, k, st, recv, typename)

        return cb

    def on_heartbeat(self, msg):
        self.node_states[msg.node] = int(msg.state)
        self.node_stale[msg.node] = max(self.node_stale.get(msg.node, 0), int(msg.stale_steps))

    def publish_diagnostics(self) -> None:
        """Every period: the window since the last one (cheap: the loop shares this executor)."""
        s = self.core.window_summary()
        arr = DiagnosticArray()
        stamp(arr.header)
        loop = DiagnosticStatus(name="rths: loop", hardware_id="rths")
        miss = s["deadline_misses"] / s["steps"] if s["steps"] else 0.0
        loop.level = DiagnosticStatus.OK if miss < 1e-3 else DiagnosticStatus.WARN
        loop.message = f"{s['steps']} steps in the last period, {s['deadline_misses']} deadline misses"
        loop.values = _kv({k: v for k, v in s.items() if k != "topics"})
        arr.status.append(loop)
        for name, t in s["topics"].items():
            st = DiagnosticStatus(name=f"rths: {name}", hardware_id="rths", level=DiagnosticStatus.OK)
            st.message = f"{t['count']} messages, {t.get('rate_hz') or 0:.1f} Hz"
            st.values = _kv(t)
            arr.status.append(st)
        self.diag_pub.publish(arr)

    def publish_final(self, s: dict) -> None:
        """At the end: the full summary (rates, jitter, latency percentiles, step bookkeeping)."""
        arr = DiagnosticArray()
        stamp(arr.header)
        loop = DiagnosticStatus(name="rths: loop (run)", hardware_id="rths")
        miss = s.get("missed_fraction") or 0.0
        loop.level = DiagnosticStatus.OK if miss < 1e-3 else DiagnosticStatus.WARN
        loop.message = f"{s['steps']} steps, {s['deadline_misses']} deadline misses"
        loop.values = _kv({k: v for k, v in s.items() if k != "topics"})
        arr.status.append(loop)
        for name, t in s["topics"].items():
            st = DiagnosticStatus(name=f"rths: {name} (run)", hardware_id="rths")
            bad = t["dropped"] or t["duplicated"] or t["out_of_order"]
            st.level = DiagnosticStatus.WARN if bad else DiagnosticStatus.OK
            st.message = f"{t['count']} messages, {t['rate_hz'] or 0:.1f} Hz"
            st.values = _kv(t)
            arr.status.append(st)
        self.diag_pub.publish(arr)

    def on_stop(self, fault, source):
        # Drain: the last measurements may still be on their way when DONE/FAULT arrives.
        if getattr(self, "_stopping", False):
            return
        self._stopping = True
        self._drain = self.create_timer(self.drain_s, lambda: self._end(fault, source))

    def _end(self, fault, source):
        self._drain.cancel()
        self.publish_final(self.write_summary(fault=fault, source=source))
        self.finish(self.final_state or 0, announce=False)

    def write_summary(self, fault=False, source="") -> dict:
        s = self.core.summary()
        s["ended_by"] = {"node": source, "fault": bool(fault)}
        s["node_states"] = dict(self.node_states)
        s["stale_steps"] = dict(self.node_stale)  # realtime: late inputs each node replaced by the last one
        if self.summary_path:
            p = pathlib.Path(self.summary_path)
            p.parent.mkdir(parents=True, exist_ok=True)
            p.write_text(json.dumps(s, indent=1))
        return s


def main(args=None):
    sys.exit(main_single(LatencyMonitorNode, args, "latency_monitor"))


if __name__ == "__main__":
    main()
