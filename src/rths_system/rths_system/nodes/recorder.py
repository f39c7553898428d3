"""Recorder node: every rths topic, raw CDR, into a rosbag2 bag (mcap) written with rosbags.

The writing itself happens in a writer process (:mod:`rths_system.bagwriter`), so that the
graph's 1024 Hz loop never waits for mcap work.
Parameters: ``bag_path`` (the bag directory to create; must not exist), ``storage`` (mcap|sqlite3),
``scenario_file`` (copied into the bag directory as scenario.yaml), ``meta_json`` (JSON text
written as rths_meta.json: artifact hash, mode, layout, ...), ``drain_s``.  The latency monitor
writes monitor.json into the same directory.  The bag is closed (and so readable) when the run
ends, by DONE, by a FAULT of any node, or by SIGINT/SIGTERM.
"""

from __future__ import annotations

import json
import pathlib
import shutil
import sys
import time

from rclpy.qos import QoSProfile

import rths_interfaces.msg as M
from diagnostic_msgs.msg import DiagnosticArray
from rths_common import topics
from rths_common.node import RthsNode, main_single

_CLASSES = {
    topics.TRUCK_RESPONSE: M.TruckResponse,
    topics.INTERFACE_COMMAND: M.InterfaceCommand,
    topics.SENSORS: M.SensorOutputs,
    topics.DAMPER_COMMAND: M.DamperCommand,
    topics.DAMPER_MEASUREMENT: M.DamperMeasurement,
    topics.HEARTBEAT: M.StepHeartbeat,
}


class RecorderNode(RthsNode):
    def __init__(self):
        super().__init__("recorder")
        from rths_system.bagwriter import BagWriterProcess

        self.bag_path = pathlib.Path(self.declare_parameter("bag_path", "").value)
        if not str(self.bag_path) or str(self.bag_path) == ".":
            raise ValueError("parameter bag_path: required")
        storage = self.declare_parameter("storage", "mcap").value
        scenario_file = self.declare_parameter("scenario_file", "").value
        meta_json = self.declare_parameter("meta_json", "{}").value
        self.drain_s = float(self.declare_parameter("drain_s", 0.5).value)
        self.bag_path.parent.mkdir(parents=True, exist_ok=True)
        topic_list = [(t, topics.RTHS_TOPICS[t]) for t in _CLASSES] + [
            (topics.DIAGNOSTICS, "diagnostic_msgs/msg/DiagnosticArray")]
        # The mcap work runs in a writer process of its own (rths_system.bagwriter), not in the
        # graph's process: a callback here is one pipe write.
        self.writer = BagWriterProcess(self.bag_path, topic_list, storage)
        self.counts = {}
        self._closed = False
        subs = []
        for cid, topic in enumerate(_CLASSES):
            subs.append(self.create_subscription(_CLASSES[topic], topic, self._make_cb(topic, cid), self.qos, raw=True))
        self.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, self._make_cb(topics.DIAGNOSTICS, len(_CLASSES)),
                                 QoSProfile(depth=10), raw=True)
        self.require_matched(subscriptions=subs[:-1])  # heartbeat publishers exist once anyone is up
        if scenario_file:
            shutil.copyfile(scenario_file, self.bag_path / "scenario.yaml")
        (self.bag_path / "rths_meta.json").write_text(json.dumps(json.loads(meta_json), indent=1))

    def _make_cb(self, topic, cid):
        write = self.writer.write
        counts = self.counts
        counts[topic] = 0

        def cb(raw: bytes):
            if self._closed:
                return
            try:
                write(cid, time.time_ns(), raw)
                counts[topic] += 1
            except OSError as exc:  # the writer process is gone: say so once, keep the loop alive
                self.get_logger().error(f"bag writer lost ({exc}); recording stopped")
                self._closed = True

        return cb

    def on_stop(self, fault, source):
        if getattr(self, "_stopping", False):
            return
        self._stopping = True
        self._drain = self.create_timer(self.drain_s, self._end)

    def _end(self):
        self._drain.cancel()
        self.close()
        self.finish(self.final_state or 0, announce=False)

    def close(self):
        if not self._closed or not self.writer.closed:
            self._closed = True
            n = self.writer.close()
            self.get_logger().info(f"bag {self.bag_path} closed: {n} messages written "
                                   f"({sum(self.counts.values())} received)")


def main(args=None):
    sys.exit(main_single(RecorderNode, args, "recorder"))


if __name__ == "__main__":
    main()
