"""``rths_bridge truck_response``: publishes the precomputed truck response y_t[k], step by step.

Parameters (``--ros-args -p name:=value`` or ``--params-file``):
  artifact (str)        the precomputed artifact (.npz) of the bridge model (``./rths precompute``)
  mode (str)            lockstep | realtime
  n_steps (int)         steps to run (0 = the whole artifact)
  wait_for (str[])      nodes whose READY heartbeat starts the run
  start_timeout_s       give up (FAULT) if they are not all ready by then
  fault_timeout_s       lockstep: no measurement for this long = fault
  fault_steps           realtime: measurements this many steps behind = fault
  grace_s               realtime: how long a due step waits for the previous measurement (-1: dt/2)
  clock_every           publish /clock every this many steps (default 8)

Lockstep: step k+1 is sent when DamperMeasurement k has arrived.  Realtime: step k is due at
wall-clock t0 + k dt and is sent as soon as it is due and DamperMeasurement k-1 is in, but no later
than ``grace_s`` after it is due (default half a step): then the convolution goes on with the last
measurement it has (a stale step, counted).  A pacer timer ticks once per step, in phase; steps that
have fallen behind go out in order, back to back.
Also publishes ``/clock`` (t_k) every ``clock_every`` steps (default 8: sim time at 128 Hz; the
step index k in every message is the simulation's own clock) and ends the run with a DONE heartbeat.
"""

from __future__ import annotations

import sys
import time

import numpy as np
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

import rths_interfaces.msg as M
from rths_bridge.artifact import Artifact
from rths_bridge.online import OnlineLayout
from rths_common import topics
from rths_common.cdr import layout
from rths_common.node import RthsNode, main_single

STATE = M.StepHeartbeat
EARLY_NS = 100_000  # a pacer tick this close before a step's time sends it


class TruckResponseNode(RthsNode):
    def __init__(self, **kw):
        super().__init__("truck_response", **kw)
        art = Artifact.load(self.declare_parameter("artifact", "").value)
        n = int(self.declare_parameter("n_steps", 0).value)
        self.wait_for = set(self.declare_parameter("wait_for", ["convolution", "controller", "damper_plant"]).value)
        self.start_timeout_s = float(self.declare_parameter("start_timeout_s", 60.0).value)
        grace = float(self.declare_parameter("grace_s", -1.0).value)
        self.clock_every = max(1, int(self.declare_parameter("clock_every", 8).value))
        self.layout = OnlineLayout(art.online_outputs)
        yt = art.y_truck[:, art.output_index(art.online_outputs)]
        self.n_steps = yt.shape[0] if n <= 0 else min(n, yt.shape[0])
        self.dt = art.dt
        self.dt_ns = int(round(self.dt * 1e9))
        self.grace_ns = int(round((0.5 * self.dt if grace < 0 else grace) * 1e9))
        self.parts = self.layout.split_rows(yt[: self.n_steps])  # (disp, vel, strain, extra) arrays
        self.pub = self.create_publisher(M.TruckResponse, topics.TRUCK_RESPONSE, self.qos)
        self.clock_pub = self.create_publisher(Clock, topics.CLOCK, QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))
        # Lockstep paces on the measurements; realtime paces on the clock and watches them for faults.
        self.meas_sub = self.create_subscription(M.DamperMeasurement, topics.DAMPER_MEASUREMENT, self.on_measurement, self.qos, raw=True)
        self.require_matched(publishers=[self.pub], subscriptions=[self.meas_sub])
        self.ready = set()
        self.k_next = 0  # next step to send
        self.k_meas = -1  # last measurement received
        self.t_created = time.monotonic()
        self.t_progress = None
        self.t0_ns = None
        self.codec = layout("TruckResponse")
        self.clock = Clock()
        self.watchdog = self.create_timer(0.05, self.on_watchdog)
        self.pacer = None

    # -- start ------------------------------------------------------------------------------
    def on_heartbeat(self, msg):
        if msg.state == STATE.STATE_READY:
            self.ready.add(msg.node)
            if not self.started and self.wait_for <= self.ready and self.matched():
                self.start()

    def start(self):
        self.started = True
        self.get_logger().info(f"all of {sorted(self.wait_for)} ready: starting {self.n_steps} steps ({self.mode})")
        self.t_progress = time.monotonic()
        if self.mode == "lockstep":
            self.send(0)
        else:
            self.t0_ns = time.time_ns()
            # One tick per step, in phase with the steps (the executor's timer runs on the steady
            # clock, the steps on the wall clock: a step counts as due within EARLY_NS of its time).
            self.pacer = self.create_timer(self.dt, self.on_pace)
            self.on_pace()

    # -- stepping ---------------------------------------------------------------------------
    def send(self, k: int) -> None:
        disp, vel, strain, extra = self.parts
        self.pub.publish(self.codec.encode(time.time_ns(), k, last=k == self.n_steps - 1, displacement=disp[k],
                                           velocity=vel[k], strain=strain[k], extra=extra[k]))
        if k % self.clock_every == 0:
            t = k * self.dt
            self.clock.clock.sec = int(t)
            self.clock.clock.nanosec = int(round((t - int(t)) * 1e9))
            self.clock_pub.publish(self.clock)
        self.k_next = k + 1

    def on_pace(self):
        if self.finished or self.t0_ns is None:
            return
        now = time.time_ns() + EARLY_NS
        while self.k_next < self.n_steps:
            due = self.t0_ns + self.k_next * self.dt_ns
            if now < due:
                break
            if self.k_meas < self.k_next - 1 and now < due + self.grace_ns:
                break  # the measurement of the step before is not in yet: wait a little
            self.send(self.k_next)
        if self.k_next >= self.n_steps and self.pacer is not None:
            self.pacer.cancel()

    def on_measurement(self, raw):
        k = topics.peek_header_k(raw)[1]
        if k > self.k_meas:
            self.k_meas = k
            self.t_progress = time.monotonic()
        if self.finished or not self.started:
            return
        if k % 256 == 0:
            self.heartbeat(k)
        if self.k_meas >= self.n_steps - 1:
            self.finish(STATE.STATE_DONE, self.k_meas)
        elif self.mode == "lockstep":
            if k == self.k_next - 1:
                self.send(self.k_next)
        elif k == self.k_next - 1:
            self.on_pace()  # realtime: the next step goes out now if it is due

    def on_watchdog(self):
        if self.finished:
            return
        now = time.monotonic()
        if not self.started:
            if now - self.t_created > self.start_timeout_s:
                self.get_logger().error(f"not all of {sorted(self.wait_for)} ready after {self.start_timeout_s} s (ready: {sorted(self.ready)})")
                self.finish(STATE.STATE_FAULT, 0)
            return
        if self.mode == "lockstep":
            stalled = now - self.t_progress > self.fault_timeout_s
        else:
            behind = (self.k_next - 1) - self.k_meas
            stalled = behind > self.fault_steps or (self.k_next >= self.n_steps and now - self.t_progress > self.fault_timeout_s)
        if stalled:
            self.get_logger().error(f"damper measurements missing: last k={self.k_meas}, sent up to {self.k_next - 1}: FAULT")
            self.finish(STATE.STATE_FAULT, max(self.k_meas, 0))


def main(args=None):
    sys.exit(main_single(TruckResponseNode, args, "truck_response"))


if __name__ == "__main__":
    main()
