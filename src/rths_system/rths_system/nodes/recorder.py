"""Recorder node: every rths topic, raw CDR, into a rosbag2 bag (mcap) written with rosbags.

Parameters: ``bag_path`` (the bag directory to create; must not exist), ``storage`` (mcap|sqlite3),
``scenario_file`` (copied into the bag directory as scenario.yaml), ``meta_json`` (JSON text
written as rths_meta.json: artifact hash, mode, layout, ...), ``drain_s``.  The latency monitor
writes monitor.json into the same directory.  The bag is closed (and so readable) when the run
ends, by DONE, by a FAULT of any node, or by SIGINT/SIGTERM.
"""

from __future__ import annotations

import collections
import json
import pathlib
import shutil
import sys
import threading
import time

from rclpy.qos import QoSProfile

import rths_interfaces.msg as M
from diagnostic_msgs.msg import DiagnosticArray
from rths_common import topics
from rths_common.msgtypes import rths_typestore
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
        from rosbags.rosbag2 import StoragePlugin, Writer

        self.bag_path = pathlib.Path(self.declare_parameter("bag_path", "").value)
        if not str(self.bag_path) or str(self.bag_path) == ".":
            raise ValueError("parameter bag_path: required")
        storage = self.declare_parameter("storage", "mcap").value
        scenario_file = self.declare_parameter("scenario_file", "").value
        meta_json = self.declare_parameter("meta_json", "{}").value
        self.drain_s = float(self.declare_parameter("drain_s", 0.5).value)
        plugin = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}[storage]
        self.bag_path.parent.mkdir(parents=True, exist_ok=True)
        store = rths_typestore()
        self.writer = Writer(self.bag_path, version=9, storage_plugin=plugin)
        self.writer.open()
        self._queue = collections.deque()
        self._stop_writer = threading.Event()
        self._writer_thread = threading.Thread(target=self._write_loop, name="bag-writer", daemon=True)
        # The writer thread holds the GIL while rosbags assembles mcap chunks; a short switch
        # interval bounds how long the 1024 Hz loop (same process, composed layout) waits for it.
        sys.setswitchinterval(float(self.declare_parameter("gil_switch_interval_s", 0.0002).value))
        self.counts = {}
        subs = []
        for topic, cls in _CLASSES.items():
            conn = self.writer.add_connection(topic, topics.RTHS_TOPICS[topic], typestore=store)
            subs.append(self.create_subscription(cls, topic, self._make_cb(topic, conn), self.qos, raw=True))
        dconn = self.writer.add_connection(topics.DIAGNOSTICS, "diagnostic_msgs/msg/DiagnosticArray", typestore=store)
        self.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, self._make_cb(topics.DIAGNOSTICS, dconn), QoSProfile(depth=10), raw=True)
        self.require_matched(subscriptions=subs[:-1])  # heartbeat publishers exist once anyone is up
        if scenario_file:
            shutil.copyfile(scenario_file, self.bag_path / "scenario.yaml")
        (self.bag_path / "rths_meta.json").write_text(json.dumps(json.loads(meta_json), indent=1))
        self._closed = False
        self._writer_thread.start()

    def _make_cb(self, topic, conn):
        q = self._queue
        counts = self.counts
        counts[topic] = 0

        def cb(raw: bytes):
            # The executor thread only queues (a few us); the writer thread does the mcap work.
            q.append((conn, time.time_ns(), raw))
            counts[topic] += 1

        return cb

    def _write_loop(self):
        q, w = self._queue, self.writer
        while True:
            while q:
                conn, t, raw = q.popleft()
                w.write(conn, t, raw)
            if self._stop_writer.wait(0.01) and not q:
                return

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
        if not self._closed:
            self._closed = True
            self._stop_writer.set()
            self._writer_thread.join(30)
            self.writer.close()
            self.get_logger().info(f"bag {self.bag_path} closed: {sum(self.counts.values())} messages")


def main(args=None):
    sys.exit(main_single(RecorderNode, args, "recorder"))


if __name__ == "__main__":
    main()
