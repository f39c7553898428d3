"""Timing statistics of the RTHS graph (plain Python: the latency monitor node and ./rths inspect use it).

Per topic: message count, rate, inter-arrival jitter, stamp-to-receive latency, and the step
bookkeeping of ``k`` (dropped, duplicated, out-of-order).  Per step: loop latency, the time from
``InterfaceCommand k`` (its header stamp) to the reception of ``DamperMeasurement k``, and deadline
misses: loop latencies over the step ``dt`` (1/1024 s), i.e. measurements that were not back in
time for the next step.  All times are wall-clock nanoseconds (``time.time_ns`` / header stamps).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

INTERFACE_TOPIC = "/rths/interface_command"
MEASUREMENT_TOPIC = "/rths/damper_measurement"


def _pcts(values_ns, scale=1e-3) -> dict:
    """p50/p99/max/mean of nanosecond values, in microseconds."""
    if len(values_ns) == 0:
        return {"p50_us": None, "p99_us": None, "max_us": None, "mean_us": None}
    a = np.asarray(values_ns, dtype=float) * scale
    return {
        "p50_us": float(np.percentile(a, 50)),
        "p99_us": float(np.percentile(a, 99)),
        "max_us": float(a.max()),
        "mean_us": float(a.mean()),
    }


@dataclass
class TopicStats:
    """Arrival statistics of one topic."""

    name: str
    msgtype: str = ""
    recv_ns: list = field(default_factory=list)
    latency_ns: list = field(default_factory=list)
    ks: list = field(default_factory=list)

    def add(self, k: int, stamp_ns: int, recv_ns: int) -> None:
        self.ks.append(k)
        self.recv_ns.append(recv_ns)
        self.latency_ns.append(recv_ns - stamp_ns)

    def step_bookkeeping(self, first_k: int | None = None, last_k: int | None = None) -> dict:
        """Dropped / duplicated / out-of-order step indices seen on this topic."""
        ks = np.asarray(self.ks, dtype=np.int64)
        if ks.size == 0:
            return {"dropped": 0, "duplicated": 0, "out_of_order": 0, "first_k": None, "last_k": None}
        lo = int(ks.min()) if first_k is None else first_k
        hi = int(ks.max()) if last_k is None else last_k
        uniq = np.unique(ks)
        inside = uniq[(uniq >= lo) & (uniq <= hi)]
        running_max = np.maximum.accumulate(ks)
        return {
            "dropped": int((hi - lo + 1) - inside.size),
            "duplicated": int(ks.size - uniq.size),
            "out_of_order": int(np.count_nonzero(ks[1:] < running_max[:-1])),
            "first_k": int(ks.min()),
            "last_k": int(ks.max()),
        }

    def summary(self, first_k=None, last_k=None) -> dict:
        recv = np.asarray(self.recv_ns, dtype=np.int64)
        out = {"type": self.msgtype, "count": len(self.ks)}
        if recv.size >= 2:
            span = (recv[-1] - recv[0]) * 1e-9
            inter = np.diff(recv)
            out["rate_hz"] = float((recv.size - 1) / span) if span > 0 else None
            out["interarrival"] = _pcts(inter)
            out["jitter_us"] = float(np.std(inter) * 1e-3)
        else:
            out["rate_hz"] = None
            out["interarrival"] = _pcts([])
            out["jitter_us"] = None
        out["latency"] = _pcts(self.latency_ns)
        out.update(self.step_bookkeeping(first_k, last_k))
        return out


class LatencyMonitor:
    """Collects arrivals of every rths topic and computes the graph's timing summary."""

    def __init__(self, dt: float = 1.0 / 1024.0):
        if not dt > 0:
            raise ValueError(f"dt: must be > 0, got {dt}")
        self.dt = float(dt)
        self.topics: dict[str, TopicStats] = {}
        self._iface_stamp: dict[int, int] = {}
        self.loop_ns: dict[int, int] = {}
        self._loop_seq: list[int] = []  # loop latencies in arrival order (for windows)
        self._window_start = {"loop": 0}

    def on_message(self, topic: str, k: int, stamp_ns: int, recv_ns: int, msgtype: str = "") -> None:
        """One arrival (ints: step index, header stamp and receive time in ns); cheap, per message."""
        st = self.topics.get(topic)
        if st is None:
            st = self.topics[topic] = TopicStats(topic, msgtype)
        st.ks.append(k)
        st.recv_ns.append(recv_ns)
        st.latency_ns.append(recv_ns - stamp_ns)
        if topic == INTERFACE_TOPIC:
            if k not in self._iface_stamp:
                self._iface_stamp[k] = stamp_ns
        elif topic == MEASUREMENT_TOPIC:
            t0 = self._iface_stamp.get(k)
            if t0 is not None and k not in self.loop_ns:
                self.loop_ns[k] = recv_ns - t0
                self._loop_seq.append(recv_ns - t0)

    def loop_summary(self) -> dict:
        lat = np.fromiter(self.loop_ns.values(), dtype=np.int64, count=len(self.loop_ns))
        steps = len(self._iface_stamp)
        deadline_ns = self.dt * 1e9
        misses = int(np.count_nonzero(lat > deadline_ns))
        unanswered = steps - lat.size  # interface commands that never got their measurement
        p = _pcts(lat)
        return {
            "steps": steps,
            "loop_latency_p50_us": p["p50_us"],
            "loop_latency_p99_us": p["p99_us"],
            "loop_latency_max_us": p["max_us"],
            "loop_latency_mean_us": p["mean_us"],
            "deadline_us": deadline_ns * 1e-3,
            "deadline_misses": misses,
            "unanswered_steps": int(unanswered),
            "missed_fraction": float((misses + unanswered) / steps) if steps else None,
        }

    def window_summary(self) -> dict:
        """What arrived since the last call: counts, rates, worst latencies, loop p50/p99/max.

        Cheap (it only looks at the window), so that the monitor node can publish it every second
        without stalling the 1024 Hz loop it shares an executor with; :meth:`summary` is the
        full account at the end."""
        out = {"topics": {}}
        w = self._window_start
        for name, st in self.topics.items():
            i0 = w.get(name, 0)
            n = len(st.ks) - i0
            w[name] = len(st.ks)
            if n <= 0:
                out["topics"][name] = {"count": 0}
                continue
            span = (st.recv_ns[-1] - st.recv_ns[i0]) * 1e-9
            out["topics"][name] = {
                "count": n,
                "total": len(st.ks),
                "rate_hz": (n - 1) / span if n > 1 and span > 0 else None,
                "latency_max_us": max(st.latency_ns[i0:]) * 1e-3,
                "last_k": st.ks[-1],
            }
        i0 = w["loop"]
        lat = np.asarray(self._loop_seq[i0:], dtype=float)
        w["loop"] = len(self._loop_seq)
        p = _pcts(lat)
        out.update({
            "steps": lat.size,
            "loop_latency_p50_us": p["p50_us"],
            "loop_latency_p99_us": p["p99_us"],
            "loop_latency_max_us": p["max_us"],
            "deadline_misses": int(np.count_nonzero(lat > self.dt * 1e9)),
        })
        return out

    def summary(self) -> dict:
        ks = [st.ks for st in self.topics.values() if st.ks]
        first = min(min(k) for k in ks) if ks else None
        last = max(max(k) for k in ks) if ks else None
        out = {"dt": self.dt}
        out.update(self.loop_summary())
        out["topics"] = {
            name: st.summary(first if name.startswith("/rths/") and name != "/rths/heartbeat" else None,
                             last if name.startswith("/rths/") and name != "/rths/heartbeat" else None)
            for name, st in sorted(self.topics.items())
        }
        return out
