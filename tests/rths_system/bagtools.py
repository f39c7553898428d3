"""Test helper: write rths run bags with rosbags directly (no ROS process), messages of the project's types."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import yaml

from rths_common import topics as T
from rths_common.msgtypes import rths_typestore

DT_NS = 976_562  # ~1/1024 s in ns (wall-clock spacing of the synthetic stamps)
T0_NS = 1_700_000_000_000_000_000


class BagWriter:
    """Writes messages of the rths topics, recv time = stamp + a given latency."""

    def __init__(self, path):
        from rosbags.rosbag2 import StoragePlugin, Writer

        self.path = Path(path)
        self.store = rths_typestore()
        self.w = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        self.w.open()
        self.conns = {tp: self.w.add_connection(tp, ty, typestore=self.store) for tp, ty in T.RTHS_TOPICS.items()}
        self.S = self.store.types
        self.count = 0

    def header(self, stamp_ns):
        Time = self.S["builtin_interfaces/msg/Time"]
        return self.S["std_msgs/msg/Header"](stamp=Time(sec=int(stamp_ns // 10**9), nanosec=int(stamp_ns % 10**9)), frame_id="")

    def write(self, topic, recv_ns, **fields):
        cls = self.S[T.RTHS_TOPICS[topic]]
        stamp = fields.pop("stamp_ns")
        msg = cls(header=self.header(stamp), **fields)
        self.w.write(self.conns[topic], int(recv_ns), self.store.serialize_cdr(msg, T.RTHS_TOPICS[topic]))
        self.count += 1

    def heartbeat(self, k, node, state, stamp_ns):
        self.write(T.HEARTBEAT, stamp_ns + 1000, stamp_ns=stamp_ns, k=k, node=node, state=state, compute_time=1e-5,
                   stale_steps=0)

    def close(self):
        self.w.close()


def f64(a):
    return np.ascontiguousarray(a, dtype=np.float64)


def write_step(bw: BagWriter, k, y_t_parts, cmd_disp, cmd_vel, strain, current, force, meas_disp, meas_current,
               status, loop_latency_ns=300_000, skip_measurement=False):
    """The five step messages of step k, stamps on a 1024 Hz wall clock; DamperMeasurement k is
    received ``loop_latency_ns`` after InterfaceCommand k's stamp."""
    base = T0_NS + k * DT_NS
    d, v, s, e = y_t_parts
    bw.write(T.TRUCK_RESPONSE, base + 10_000, stamp_ns=base, k=k, last=False, displacement=f64(d), velocity=f64(v),
             strain=f64(s), extra=f64(e))
    t_ic = base + 20_000
    bw.write(T.INTERFACE_COMMAND, t_ic + 5_000, stamp_ns=t_ic, k=k, displacement=f64(cmd_disp), velocity=f64(cmd_vel))
    bw.write(T.SENSORS, t_ic + 6_000, stamp_ns=t_ic + 1_000, k=k, strain=f64(strain))
    bw.write(T.DAMPER_COMMAND, t_ic + 50_000, stamp_ns=t_ic + 40_000, k=k, mode=0, current=f64(current),
             voltage=f64(np.zeros(0)))
    if not skip_measurement:
        bw.write(T.DAMPER_MEASUREMENT, t_ic + loop_latency_ns, stamp_ns=t_ic + loop_latency_ns - 10_000, k=k,
                 force=f64(force), displacement=f64(meas_disp), current=f64(meas_current),
                 status=np.ascontiguousarray(status, dtype=np.uint8))


def write_side_files(path, scenario_mapping=None, meta=None, monitor=None):
    path = Path(path)
    if scenario_mapping is not None:
        (path / "scenario.yaml").write_text(yaml.safe_dump(scenario_mapping))
    if meta is not None:
        (path / "rths_meta.json").write_text(json.dumps(meta))
    if monitor is not None:
        (path / "monitor.json").write_text(json.dumps(monitor))


def write_random_bag(path, n_steps, n_d=2, n_strain=3, seed=0, drop=(), duplicate=(), fault_at=None,
                     latency_ns=None):
    """A bag of random step data (no bridge model): returns the arrays written, by k."""
    rng = np.random.default_rng(seed)
    data = {
        "force": rng.normal(size=(n_steps, n_d)) * 1e4,
        "cmd_disp": rng.normal(size=(n_steps, n_d)) * 1e-3,
        "cmd_vel": rng.normal(size=(n_steps, n_d)) * 1e-2,
        "strain": rng.normal(size=(n_steps, n_strain)) * 1e-5,
        "current": rng.uniform(0, 7.5, size=(n_steps, n_d)),
        "meas_disp": rng.normal(size=(n_steps, n_d)) * 1e-3,
        "meas_current": rng.uniform(0, 7.5, size=(n_steps, n_d)),
        "status": rng.integers(0, 2, size=(n_steps, n_d)),
        "y_t": rng.normal(size=(n_steps, 2 * n_d + n_strain + 1)),
        "latency_ns": (rng.integers(100_000, 2_000_000, size=n_steps) if latency_ns is None
                       else np.full(n_steps, latency_ns)),
    }
    bw = BagWriter(path)
    for node in ("truck_response", "convolution", "controller", "damper_plant"):
        bw.heartbeat(0, node, 3, T0_NS - 10**6)
    last = n_steps if fault_at is None else fault_at + 1
    for k in range(last):
        yt = data["y_t"][k]
        parts = (yt[:n_d], yt[n_d:2 * n_d], yt[2 * n_d:2 * n_d + n_strain], yt[2 * n_d + n_strain:])
        reps = 2 if k in duplicate else 1
        for _ in range(reps):
            write_step(bw, k, parts, data["cmd_disp"][k], data["cmd_vel"][k], data["strain"][k], data["current"][k],
                       data["force"][k], data["meas_disp"][k], data["meas_current"][k], data["status"][k],
                       loop_latency_ns=int(data["latency_ns"][k]), skip_measurement=k in drop)
    if fault_at is not None:
        bw.heartbeat(fault_at, "convolution", 2, T0_NS + (fault_at + 5) * DT_NS)
    else:
        bw.heartbeat(n_steps - 1, "truck_response", 1, T0_NS + n_steps * DT_NS)
    bw.close()
    return data
