"""``rths_damper damper_plant``: the simulated actuators + MR dampers, step by step.

From ``InterfaceCommand k`` and ``DamperCommand k``, advances :class:`rths_damper.plant.Plant`
(the object the off-line closed loop steps) by one ``dt`` and publishes ``DamperMeasurement k``.
A real DAQ node replaces this one by honouring the same topics (src/rths_interfaces/README.md).

Parameters: ``scenario`` (resolved scenario YAML; its ``plant`` section), ``n_dampers``, ``dt``,
``mode`` (lockstep | realtime).  Lockstep: step k waits for both commands of k.  Realtime: the
step runs when the damper command of k arrives, with the latest interface command.
"""

from __future__ import annotations

import sys
import time

import numpy as np
import yaml

import rths_interfaces.msg as M
from rths_common import topics
from rths_common.cdr import layout
from rths_common.node import RthsNode, main_single
from rths_damper.config import PlantConfig
from rths_damper.plant import Plant


class DamperPlantNode(RthsNode):
    def __init__(self, **kw):
        super().__init__("damper_plant", **kw)
        scenario = self.declare_parameter("scenario", "").value
        n = int(self.declare_parameter("n_dampers", 1).value)
        dt = float(self.declare_parameter("dt", 1.0 / 1024.0).value)
        section = None
        if scenario:
            with open(scenario) as fh:
                section = (yaml.safe_load(fh) or {}).get("plant")
        self.plant = Plant(PlantConfig.from_dict(section, "plant"), n, dt)
        self.iface = {}
        self.cmds = {}
        self.latest_iface = None
        self.last_cmd = (np.zeros(n), None)
        self.lost_commands = 0
        self.k_done = -1
        self.ic_codec = layout("InterfaceCommand")
        self.dc_codec = layout("DamperCommand")
        self.dm_codec = layout("DamperMeasurement")
        self.pub = self.create_publisher(M.DamperMeasurement, topics.DAMPER_MEASUREMENT, self.qos)
        s1 = self.create_subscription(M.InterfaceCommand, topics.INTERFACE_COMMAND, self.on_interface, self.qos, raw=True)
        s2 = self.create_subscription(M.DamperCommand, topics.DAMPER_COMMAND, self.on_command, self.qos, raw=True)
        self.require_matched(publishers=[self.pub], subscriptions=[s1, s2])

    def on_interface(self, raw):
        self.started = True
        d = self.ic_codec.decode(raw)
        k = d["k"]
        rec = (d["displacement"].copy(), d["velocity"].copy())
        self.iface[k] = rec
        self.latest_iface = rec
        self.process()

    def on_command(self, raw):
        d = self.dc_codec.decode(raw)
        k = d["k"]
        if k <= self.k_done:
            return  # a repeated command (e.g. the controller's 0 A on a fault): already stepped
        if d["mode"] == M.DamperCommand.MODE_VOLTAGE:
            self.cmds[k] = (None, d["voltage"].copy())
        else:
            self.cmds[k] = (d["current"].copy(), None)
        self.process()

    def process(self):
        if self.mode == "lockstep":
            while True:
                k = self.k_done + 1
                cmd = self.cmds.get(k)
                rec = self.iface.get(k)
                if cmd is None or rec is None:
                    return
                del self.cmds[k], self.iface[k]
                self.step(k, rec, cmd)
        # realtime: step when the damper command of k arrives, with the latest interface command;
        # a command lost on the way is replaced by the one before (counted)
        if not self.cmds or self.latest_iface is None:
            return
        k_last = max(self.cmds)
        cmd = None
        for k in range(self.k_done + 1, k_last + 1):
            got = self.cmds.pop(k, None)
            if got is None:
                self.lost_commands += 1
                self.stale_steps += 1
                got = cmd if cmd is not None else self.last_cmd
            cmd = got
            rec = self.iface.pop(k, None)
            if rec is None:
                rec = self.latest_iface
                self.stale_steps += 1
            self.step(k, rec, cmd)
        self.last_cmd = cmd
        for k in [k for k in self.iface if k <= self.k_done]:
            del self.iface[k]

    def step(self, k, rec, cmd):
        t0 = time.perf_counter()
        m = self.plant.step(k, rec[0], rec[1], current_cmd=cmd[0], voltage_cmd=cmd[1])
        self.pub.publish(self.dm_codec.encode(time.time_ns(), k, force=m.force, displacement=m.displacement,
                                              current=m.current, status=m.status.codes))
        self.k_done = k
        if k % 256 == 0:
            self.heartbeat(k, compute_time=time.perf_counter() - t0)


def main(args=None):
    sys.exit(main_single(DamperPlantNode, args, "damper_plant"))


if __name__ == "__main__":
    main()
