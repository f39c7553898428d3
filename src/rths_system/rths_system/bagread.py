"""Read an rths run bag into numpy arrays indexed by the step ``k`` (plain Python: rosbags, no rclpy).

A run bag (written by the recorder node, ``./rths run``) is a rosbag2 directory (mcap +
``metadata.yaml``) with the topics of :data:`rths_common.topics.RTHS_TOPICS` and ``/diagnostics``,
plus the side files ``scenario.yaml`` (the resolved scenario mapping), ``rths_meta.json``
(artifact hash, control, mode, layout, model, n_steps, dt, overrides) and ``monitor.json`` (the
latency monitor's summary, :mod:`rths_system.monitor`).

:func:`load_run_bag` returns a :class:`RunBag`: per step topic a :class:`StepSeries` whose arrays
have one row per step ``k = 0 .. n_steps-1`` (``n_steps`` = the largest ``k`` seen on any step
topic + 1), NaN (or -1 for integer columns and times) where the bag holds no message of that step,
the first message kept where a step was received twice (as the latency monitor does); the
heartbeats as flat arrays; the side files.  A bag cut short by a fault simply has fewer steps: every
array stops at the last step recorded.  When the bag directory has no ``metadata.yaml`` (the
recorder was killed before it closed the bag) or rosbags refuses the file, the mcap records are
scanned directly and every complete message before the damage is returned (``RunBag.recovered``).

Times: ``recv_ns`` is the bag's log time, i.e. the recorder's wall clock when it received the
message; ``stamp_ns`` the header stamp (publisher's wall clock when it sent the message).
"""

from __future__ import annotations

import json
import struct
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from rths_common import topics as T

# topic -> array fields of its message (float64[] unless listed in _INT_FIELDS)
STEP_FIELDS = {
    T.TRUCK_RESPONSE: ("displacement", "velocity", "strain", "extra"),
    T.INTERFACE_COMMAND: ("displacement", "velocity"),
    T.SENSORS: ("strain",),
    T.DAMPER_COMMAND: ("current", "voltage"),
    T.DAMPER_MEASUREMENT: ("force", "displacement", "current", "status"),
}
# scalar fields kept per step
STEP_SCALARS = {T.TRUCK_RESPONSE: ("last",), T.DAMPER_COMMAND: ("mode",)}
HEARTBEAT_STATES = {0: "running", 1: "done", 2: "fault", 3: "ready"}
MEASUREMENT_STATUS = {0: "ok", 1: "interlock", 2: "rejected", 3: "stale"}


def _stamp_ns(header) -> int:
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


@dataclass
class StepSeries:
    """One step topic, by step ``k`` (rows 0..n-1) and in bag order (``*_msgs``)."""

    topic: str
    msgtype: str
    n: int
    k_msgs: np.ndarray  # (count,) k of every message, in bag order
    stamp_ns_msgs: np.ndarray  # (count,)
    recv_ns_msgs: np.ndarray  # (count,)
    present: np.ndarray  # (n,) bool: a message of step k is in the bag
    stamp_ns: np.ndarray  # (n,) int64, -1 where missing
    recv_ns: np.ndarray  # (n,) int64, -1 where missing
    fields: dict = field(default_factory=dict)  # name -> (n, width) float, NaN where missing
    scalars: dict = field(default_factory=dict)  # name -> (n,) float, NaN where missing

    @property
    def count(self) -> int:
        return int(self.k_msgs.shape[0])

    @property
    def duplicated(self) -> int:
        return int(self.count - np.unique(self.k_msgs).shape[0])

    @property
    def last_k(self) -> int | None:
        idx = np.flatnonzero(self.present)
        return int(idx[-1]) if idx.size else None

    def __getitem__(self, name: str) -> np.ndarray:
        return self.fields[name] if name in self.fields else self.scalars[name]

    def gaps(self, upto: int | None = None) -> list[tuple[int, int]]:
        """Runs of missing steps ``(first_k, last_k)`` inside 0..upto (default: this topic's last k)."""
        last = self.last_k if upto is None else int(upto)
        if last is None:
            return []
        miss = ~self.present[: last + 1]
        out, k = [], 0
        while k <= last:
            if miss[k]:
                k0 = k
                while k <= last and miss[k]:
                    k += 1
                out.append((k0, k - 1))
            else:
                k += 1
        return out


@dataclass
class Heartbeats:
    k: np.ndarray
    node: list
    state: np.ndarray
    compute_time: np.ndarray
    stamp_ns: np.ndarray
    recv_ns: np.ndarray

    def final_states(self) -> dict:
        """node -> {"state": name, "k": last k} from each node's last heartbeat."""
        out = {}
        for i, nm in enumerate(self.node):
            out[nm] = {"state": HEARTBEAT_STATES.get(int(self.state[i]), str(int(self.state[i]))), "k": int(self.k[i])}
        return out

    def faults(self) -> list[dict]:
        return [{"node": self.node[i], "k": int(self.k[i])} for i in np.flatnonzero(self.state == 2)]


@dataclass
class RunBag:
    path: Path
    topics: dict  # topic -> {"type": ..., "count": ...} (every topic in the bag)
    steps: dict  # topic -> StepSeries
    heartbeats: Heartbeats
    n_steps: int
    start_ns: int | None
    end_ns: int | None
    meta: dict  # rths_meta.json ({} if absent)
    scenario: dict | None  # scenario.yaml mapping (None if absent)
    monitor: dict | None  # monitor.json (None if absent)
    raw: list = field(default_factory=list, repr=False)  # (topic, k, stamp_ns, recv_ns, msgtype) in bag order
    recovered: bool = False  # read by scanning a damaged / unclosed mcap

    @property
    def dt(self) -> float:
        return float(self.meta.get("dt", 1.0 / 1024.0))

    @property
    def duration_s(self) -> float:
        return 0.0 if self.start_ns is None else (self.end_ns - self.start_ns) * 1e-9

    def series(self, topic: str) -> StepSeries:
        if topic not in self.steps:
            raise KeyError(f"{self.path}: the bag has no {topic} messages")
        return self.steps[topic]

    @property
    def last_measured_k(self) -> int | None:
        s = self.steps.get(T.DAMPER_MEASUREMENT)
        return None if s is None else s.last_k

    def forces(self, n: int | None = None, hold: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """(f (n, n_d), measured (n,) bool): the recorded load-cell forces f[k].

        ``n`` defaults to last measured step + 1.  A step without a measurement (dropped in real
        time) takes the last force received before it (``hold``; what the real-time loop did), or
        zeros before the first one; with ``hold=False`` it is left NaN."""
        s = self.series(T.DAMPER_MEASUREMENT)
        last = s.last_k
        n = (0 if last is None else last + 1) if n is None else int(n)
        f = s.fields["force"][:n].copy()
        meas = s.present[:n].copy()
        if hold:
            prev = np.zeros(f.shape[1])
            for k in range(n):
                if meas[k]:
                    prev = f[k]
                else:
                    f[k] = prev
        return f, meas

    def step_gaps(self) -> dict:
        """topic -> {"missing": n, "gaps": [(k0, k1), ...], "duplicated": n, "last_k": k} over 0..n_steps-1."""
        out = {}
        for tp, s in self.steps.items():
            g = s.gaps(self.n_steps - 1)
            out[tp] = {"missing": int(sum(b - a + 1 for a, b in g)), "gaps": [list(x) for x in g[:50]],
                       "n_gaps": len(g), "duplicated": s.duplicated, "last_k": s.last_k}
        return out


# ---------------------------------------------------------------- raw message sources

def _iter_rosbags(path: Path, store):
    """(topic, msgtype, recv_ns, rawdata) through rosbags (a properly closed bag)."""
    from rosbags.rosbag2 import Reader

    with Reader(path) as reader:
        for conn, ts, raw in reader.messages():
            yield conn.topic, conn.msgtype, int(ts), raw


_MCAP_MAGIC = b"\x89MCAP0\r\n"


def _scan_records(buf: bytes, pos: int, end: int, sink, depth=0):
    """Parse MCAP records from buf[pos:end]; stops silently at the first incomplete record."""
    while pos + 9 <= end:
        op = buf[pos]
        (ln,) = struct.unpack_from("<Q", buf, pos + 1)
        body = pos + 9
        if body + ln > end:
            return  # truncated record: stop here
        if op == 0x03:  # Schema: id u16, name str, encoding str, data bytes
            sid = struct.unpack_from("<H", buf, body)[0]
            p = body + 2
            (nl,) = struct.unpack_from("<I", buf, p)
            name = buf[p + 4 : p + 4 + nl].decode()
            sink["schemas"][sid] = name
        elif op == 0x04:  # Channel: id u16, schema_id u16, topic str, ...
            cid, sid = struct.unpack_from("<HH", buf, body)
            p = body + 4
            (tl,) = struct.unpack_from("<I", buf, p)
            sink["channels"][cid] = (buf[p + 4 : p + 4 + tl].decode(), sid)
        elif op == 0x05:  # Message: channel u16, seq u32, log_time u64, publish_time u64, data
            cid = struct.unpack_from("<H", buf, body)[0]
            (log_time,) = struct.unpack_from("<Q", buf, body + 6)
            sink["messages"].append((cid, int(log_time), bytes(buf[body + 22 : body + ln])))
        elif op == 0x06 and depth == 0:  # Chunk: start u64, end u64, size u64, crc u32, compression str, records
            p = body + 28
            (cl,) = struct.unpack_from("<I", buf, p)
            comp = buf[p + 4 : p + 4 + cl].decode()
            p += 4 + cl
            (rl,) = struct.unpack_from("<Q", buf, p)
            rec = buf[p + 8 : p + 8 + rl]
            if comp == "zstd":
                import zstandard

                rec = zstandard.ZstdDecompressor().decompress(rec)
            elif comp == "lz4":
                import lz4.frame

                rec = lz4.frame.decompress(rec)
            elif comp:
                raise ValueError(f"mcap chunk compression {comp!r} is not supported")
            _scan_records(rec, 0, len(rec), sink, depth + 1)
        elif op == 0x02:  # Footer: end of data
            return
        pos = body + ln


def _iter_mcap_scan(path: Path):
    """(topic, msgtype, recv_ns, rawdata) from the mcap files of a damaged or unclosed bag."""
    files = sorted(path.glob("*.mcap"))
    if not files:
        raise FileNotFoundError(f"{path}: no metadata.yaml and no .mcap file: not a bag directory")
    for fpath in files:
        buf = fpath.read_bytes()
        if not buf.startswith(_MCAP_MAGIC):
            raise ValueError(f"{fpath}: not an mcap file")
        sink = {"schemas": {}, "channels": {}, "messages": []}
        _scan_records(buf, len(_MCAP_MAGIC), len(buf), sink)
        for cid, ts, raw in sink["messages"]:
            ch = sink["channels"].get(cid)
            if ch is None:
                continue
            topic, sid = ch
            yield topic, sink["schemas"].get(sid, ""), ts, raw


# ---------------------------------------------------------------- loading

def _read_side_files(path: Path):
    meta = json.loads((path / "rths_meta.json").read_text()) if (path / "rths_meta.json").is_file() else {}
    scenario = None
    if (path / "scenario.yaml").is_file():
        import yaml

        scenario = yaml.safe_load((path / "scenario.yaml").read_text()) or {}
    monitor = None
    if (path / "monitor.json").is_file():
        try:
            monitor = json.loads((path / "monitor.json").read_text())
        except json.JSONDecodeError:
            monitor = None  # written half-way by a killed monitor
    return meta, scenario, monitor


def load_run_bag(path, progress=None) -> RunBag:
    """Read a run bag directory (see module docstring)."""
    from rths_common.msgtypes import rths_typestore

    path = Path(path)
    if not path.is_dir():
        raise FileNotFoundError(f"bag not found: {path} (a bag is a directory)")
    say = progress or (lambda m: None)
    store = rths_typestore()
    recovered = False
    if (path / "metadata.yaml").is_file():
        try:
            source = list(_iter_rosbags(path, store))
        except Exception as exc:  # damaged file: fall back to scanning it
            say(f"rosbags cannot read {path} ({exc}); scanning the mcap records")
            source, recovered = list(_iter_mcap_scan(path)), True
    else:
        say(f"{path} has no metadata.yaml (bag not closed); scanning the mcap records")
        source, recovered = list(_iter_mcap_scan(path)), True

    topic_info: dict = {}
    per_topic: dict = {tp: [] for tp in STEP_FIELDS}
    hb = {"k": [], "node": [], "state": [], "compute_time": [], "stamp_ns": [], "recv_ns": []}
    raw_index = []
    start = end = None
    for topic, msgtype, recv, data in source:
        info = topic_info.setdefault(topic, {"type": msgtype, "count": 0})
        info["count"] += 1
        start = recv if start is None else min(start, recv)
        end = recv if end is None else max(end, recv)
        if topic in STEP_FIELDS:
            msg = store.deserialize_cdr(data, msgtype)
            st = _stamp_ns(msg.header)
            per_topic[topic].append((int(msg.k), st, recv, msg))
            raw_index.append((topic, int(msg.k), st, recv, msgtype))
        elif topic == T.HEARTBEAT:
            msg = store.deserialize_cdr(data, msgtype)
            st = _stamp_ns(msg.header)
            hb["k"].append(int(msg.k))
            hb["node"].append(str(msg.node))
            hb["state"].append(int(msg.state))
            hb["compute_time"].append(float(msg.compute_time))
            hb["stamp_ns"].append(st)
            hb["recv_ns"].append(recv)
            raw_index.append((topic, int(msg.k), st, recv, msgtype))
    ks_all = [m[0] for tp in per_topic for m in per_topic[tp]]
    n = (max(ks_all) + 1) if ks_all else 0
    steps = {}
    for tp, msgs in per_topic.items():
        if not msgs:
            continue
        present = np.zeros(n, dtype=bool)
        stamp = np.full(n, -1, dtype=np.int64)
        recvk = np.full(n, -1, dtype=np.int64)
        widths = {f: max(len(getattr(m[3], f)) for m in msgs) for f in STEP_FIELDS[tp]}
        fields = {f: np.full((n, w), np.nan) for f, w in widths.items()}
        scalars = {f: np.full(n, np.nan) for f in STEP_SCALARS.get(tp, ())}
        for k, st, rv, msg in msgs:
            if present[k]:
                continue  # duplicate: keep the first
            present[k] = True
            stamp[k] = st
            recvk[k] = rv
            for f in STEP_FIELDS[tp]:
                v = np.asarray(getattr(msg, f), dtype=float)
                fields[f][k, : v.shape[0]] = v
            for f in scalars:
                scalars[f][k] = float(getattr(msg, f))
        steps[tp] = StepSeries(
            topic=tp, msgtype=topic_info[tp]["type"], n=n,
            k_msgs=np.array([m[0] for m in msgs], dtype=np.int64),
            stamp_ns_msgs=np.array([m[1] for m in msgs], dtype=np.int64),
            recv_ns_msgs=np.array([m[2] for m in msgs], dtype=np.int64),
            present=present, stamp_ns=stamp, recv_ns=recvk, fields=fields, scalars=scalars)
    heart = Heartbeats(k=np.array(hb["k"], dtype=np.int64), node=hb["node"], state=np.array(hb["state"], dtype=np.int64),
                       compute_time=np.array(hb["compute_time"]), stamp_ns=np.array(hb["stamp_ns"], dtype=np.int64),
                       recv_ns=np.array(hb["recv_ns"], dtype=np.int64))
    meta, scenario, monitor = _read_side_files(path)
    say(f"bag {path}: {sum(v['count'] for v in topic_info.values())} messages, {n} steps")
    return RunBag(path=path, topics=dict(sorted(topic_info.items())), steps=steps, heartbeats=heart, n_steps=n,
                  start_ns=start, end_ns=end, meta=meta, scenario=scenario, monitor=monitor, raw=raw_index,
                  recovered=recovered)


def latency_from_bag(bag: RunBag) -> dict:
    """The latency monitor's summary recomputed from the bag's header stamps and log times.

    The receive times are the recorder's (the bag's log time), not the monitor's: the two
    subscribers run side by side, so the figures agree to within the recorder's own delay."""
    from rths_system.monitor import LatencyMonitor

    mon = LatencyMonitor(bag.dt)
    for topic, k, st, rv, mt in bag.raw:
        mon.on_message(topic, k, st, rv, mt)
    return mon.summary()
