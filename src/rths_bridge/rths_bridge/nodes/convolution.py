"""``rths_bridge convolution``: the on-line convolution integral of the CI method (report eq. 20).

From ``TruckResponse k`` (y_t[k]) and the damper forces up to ``DamperMeasurement k-1``, publishes
``InterfaceCommand k`` (damper elongation and rate, less the brace elongation) and
``SensorOutputs k`` (controller strains).  The numerics are :class:`ConvolutionEngine` and
:class:`InterfaceMap`, the very objects the off-line closed loop steps.

Parameters: ``artifact`` (.npz), ``mode`` (lockstep | realtime).  Lockstep: step k waits for
measurement k-1.  Realtime: step k uses the latest measurement received; if that is not k-1 the
step counts as stale (reported in the heartbeat log and the final summary).
"""

from __future__ import annotations

import sys
import time

import numpy as np

import rths_interfaces.msg as M
from rths_bridge.artifact import Artifact
from rths_bridge.convolution import ConvolutionEngine, InterfaceMap
from rths_bridge.online import OnlineLayout
from rths_common import topics
from rths_common.cdr import layout
from rths_common.node import RthsNode, main_single


class ConvolutionNode(RthsNode):
    def __init__(self, **kw):
        super().__init__("convolution", **kw)
        art = Artifact.load(self.declare_parameter("artifact", "").value)
        online = list(art.online_outputs)
        self.engine = ConvolutionEngine(art, outputs=online)
        n_in = len(art.input_names)
        k_brace = art.meta["model"].get("k_brace_N_per_m", [None] * n_in)
        self.imap = InterfaceMap(online, k_brace, art.dt)
        self.layout = OnlineLayout(online)
        self.n_in = n_in
        self.forces = {}  # k -> f[k] (kept for two steps)
        self.latest_k = -1
        self.latest_f = np.zeros(n_in)
        self.pending = []  # truck responses waiting for their measurement (lockstep)
        self.stale_steps = 0
        self.lost_steps = 0
        self.y_t = np.zeros(self.layout.n)
        self.zero = np.zeros(n_in)
        self.tr_codec = layout("TruckResponse")
        self.dm_codec = layout("DamperMeasurement")
        self.ic_codec = layout("InterfaceCommand")
        self.so_codec = layout("SensorOutputs")
        self.cmd_pub = self.create_publisher(M.InterfaceCommand, topics.INTERFACE_COMMAND, self.qos)
        self.sens_pub = self.create_publisher(M.SensorOutputs, topics.SENSORS, self.qos)
        s1 = self.create_subscription(M.TruckResponse, topics.TRUCK_RESPONSE, self.on_truck, self.qos, raw=True)
        s2 = self.create_subscription(M.DamperMeasurement, topics.DAMPER_MEASUREMENT, self.on_measurement, self.qos, raw=True)
        self.require_matched(publishers=[self.cmd_pub, self.sens_pub], subscriptions=[s1, s2])

    def force(self, k: int):
        """f[k] for the step being computed (zeros before the run); realtime: latest if missing."""
        if k < 0:
            return self.zero
        f = self.forces.get(k)
        if f is not None:
            return f
        return None

    def on_measurement(self, raw):
        d = self.dm_codec.decode(raw)
        k = d["k"]
        self.forces[k] = d["force"].copy()
        if k > self.latest_k:
            self.latest_k = k
            self.latest_f = self.forces[k]
        self.forces.pop(k - 3, None)
        self.process()

    def on_truck(self, raw):
        self.started = True
        self.pending.append(self.tr_codec.decode(raw))
        self.process()

    def process(self):
        while self.pending:
            msg = self.pending[0]
            k = msg["k"]
            f1 = self.force(k - 1)
            f2 = self.force(k - 2)
            if self.mode == "lockstep":
                if f1 is None or f2 is None:
                    return  # wait for the measurement of k-1
            else:
                if f1 is None:
                    self.stale_steps += 1
                    f1 = self.latest_f
                if f2 is None:
                    f2 = f1
            self.pending.pop(0)
            if k < self.engine.next_k:
                continue  # a duplicate of a step already done
            if k > self.engine.next_k:
                if self.mode == "lockstep":
                    self.get_logger().error(f"truck response steps {self.engine.next_k}..{k - 1} never arrived: FAULT")
                    self.finish(M.StepHeartbeat.STATE_FAULT, k)
                    return
                # realtime: advance the convolution through the lost steps with the latest force
                while self.engine.next_k < k:
                    self.engine.step(self.engine.next_k, self.latest_f)
                    self.lost_steps += 1
                    self.stale_steps += 1
            try:
                self.step(msg, k, f1, f2)
            except ValueError as exc:
                self.get_logger().error(f"step {k}: {exc}: FAULT")
                self.finish(M.StepHeartbeat.STATE_FAULT, k)
                return

    def step(self, msg, k, f_prev, f_prev2):
        t0 = time.perf_counter()
        lay = self.layout
        y_t = lay.join(msg["displacement"], msg["velocity"], msg["strain"], msg["extra"], out=self.y_t)
        y = self.engine.step(k, f_prev, y_truck=y_t)
        disp, vel = self.imap.compute(y, f_prev, f_prev2)
        self.cmd_pub.publish(self.ic_codec.encode(time.time_ns(), k, displacement=disp, velocity=vel))
        self.sens_pub.publish(self.so_codec.encode(time.time_ns(), k, strain=y[lay.i_strain]))
        if k % 256 == 0:
            self.heartbeat(k, compute_time=time.perf_counter() - t0)

    def on_stop(self, fault, source):
        if self.stale_steps or self.lost_steps:
            self.get_logger().warn(f"{self.stale_steps} steps used a stale damper measurement, "
                                   f"{self.lost_steps} truck-response steps were lost")
        super().on_stop(fault, source)


def main(args=None):
    sys.exit(main_single(ConvolutionNode, args, "convolution"))


if __name__ == "__main__":
    main()
