"""``rths_controller controller``: LQG + clipped-optimal damper commands, step by step.

From ``SensorOutputs k`` (strains) and ``DamperMeasurement k-1`` (forces, coil currents),
publishes ``DamperCommand k`` (currents, MODE_CURRENT).  The numerics are the controller object of
:func:`rths_controller.modes.make_controller`, the one the off-line closed loop steps.

Parameters: ``scenario`` (resolved scenario YAML; its ``controller`` section), ``control``
(uncontrolled | passive-off | passive-on | semiactive), ``bridge_model`` (.npz of the design
ModalModel, written by the launcher), ``n_dampers``, ``dt``, ``mode`` (lockstep | realtime),
``fault_steps``.  Lockstep: step k waits for measurement k-1.  Realtime: the latest measurement
is used; when measurements stop for ``fault_steps`` steps the controller commands 0 A on every
damper, reports FAULT and stops.
"""

from __future__ import annotations

import sys
import time

import numpy as np
import yaml

import rths_interfaces.msg as M
from rths_bridge.modal import ModalModel
from rths_common import topics
from rths_common.cdr import layout
from rths_common.node import RthsNode, main_single
from rths_controller.config import ControllerConfig
from rths_controller.modes import make_controller


def load_section(path: str, section: str) -> dict | None:
    if not path:
        return None
    with open(path) as fh:
        data = yaml.safe_load(fh) or {}
    return data.get(section)


class ControllerNode(RthsNode):
    def __init__(self, **kw):
        super().__init__("controller", **kw)
        scenario = self.declare_parameter("scenario", "").value
        control = self.declare_parameter("control", "semiactive").value
        model_path = self.declare_parameter("bridge_model", "").value
        self.n = int(self.declare_parameter("n_dampers", 0).value)
        dt = float(self.declare_parameter("dt", 1.0 / 1024.0).value)
        cfg = ControllerConfig.from_dict(load_section(scenario, "controller"), "controller")
        model = ModalModel.load(model_path) if model_path else None
        self.ctrl = make_controller(control, cfg, model, self.n, dt)
        self.meas = {}  # k -> (force, current)
        self.latest = (-1, np.zeros(self.n), np.zeros(self.n))
        self.pending = []
        self.k_next = 0
        self.lost_steps = 0
        self.zero = np.zeros(self.n)
        self.so_codec = layout("SensorOutputs")
        self.dm_codec = layout("DamperMeasurement")
        self.dc_codec = layout("DamperCommand")
        self.pub = self.create_publisher(M.DamperCommand, topics.DAMPER_COMMAND, self.qos)
        s1 = self.create_subscription(M.SensorOutputs, topics.SENSORS, self.on_sensors, self.qos, raw=True)
        s2 = self.create_subscription(M.DamperMeasurement, topics.DAMPER_MEASUREMENT, self.on_measurement, self.qos, raw=True)
        self.require_matched(publishers=[self.pub], subscriptions=[s1, s2])

    def on_measurement(self, raw):
        d = self.dm_codec.decode(raw)
        k = d["k"]
        rec = (d["force"].copy(), d["current"].copy())
        self.meas[k] = rec
        self.meas.pop(k - 3, None)
        if k > self.latest[0]:
            self.latest = (k, *rec)
        self.process()

    def on_sensors(self, raw):
        self.started = True
        d = self.so_codec.decode(raw)
        self.pending.append((d["k"], d["strain"].copy()))
        self.process()

    def process(self):
        while self.pending and not self.finished:
            k, strains = self.pending[0]
            if k == 0:
                f_prev, i_prev = self.zero, self.zero
            elif (k - 1) in self.meas:
                f_prev, i_prev = self.meas[k - 1]
            elif self.mode == "lockstep":
                return
            else:
                k_last, f_prev, i_prev = self.latest
                if k - k_last > self.fault_steps:
                    self.fault(k, k_last)
                    return
                self.stale_steps += 1
            self.pending.pop(0)
            t0 = time.perf_counter()
            if k < self.k_next:
                continue  # a duplicate
            if k > self.k_next:
                if self.mode == "lockstep":
                    self.get_logger().error(f"sensor steps {self.k_next}..{k - 1} never arrived: FAULT")
                    self.fault(k, self.latest[0])
                    return
                while self.k_next < k:  # realtime: lost sensor samples, the estimator runs on
                    self.ctrl.step(self.k_next, strains, f_prev, i_prev)
                    self.k_next += 1
                    self.lost_steps += 1
                    self.stale_steps += 1
            currents = self.ctrl.step(k, strains, f_prev, i_prev)
            self.k_next = k + 1
            self.publish(k, currents)
            if k % 256 == 0:
                self.heartbeat(k, compute_time=time.perf_counter() - t0)

    def publish(self, k, currents):
        self.pub.publish(self.dc_codec.encode(time.time_ns(), int(k), mode=M.DamperCommand.MODE_CURRENT, current=currents))

    def fault(self, k, k_last):
        self.get_logger().error(f"no damper measurement since step {k_last} (now {k}): commanding 0 A, FAULT")
        self.publish(k, self.zero)
        self.finish(M.StepHeartbeat.STATE_FAULT, k)

    def on_stop(self, fault, source):
        if fault and self.n:
            self.publish(self.k_next, self.zero)
        super().on_stop(fault, source)


def main(args=None):
    sys.exit(main_single(ControllerNode, args, "controller"))


if __name__ == "__main__":
    main()
