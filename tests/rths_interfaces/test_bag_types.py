"""rosbags writes and reads every rths message type, registered from the package's own .msg files."""

import subprocess
import sys

import numpy as np
import pytest

from rths_common.msgtypes import MESSAGES, rths_typestore, type_name


def _fill(store, name, i):
    cls = store.types[type_name(name)]
    Header = store.types["std_msgs/msg/Header"]
    Time = store.types["builtin_interfaces/msg/Time"]
    kw = {}
    for fname in cls.__dataclass_fields__:
        if fname.startswith("__") or fname.isupper():
            continue
        if fname == "header":
            kw[fname] = Header(stamp=Time(sec=10 + i, nanosec=20 + i), frame_id="f")
        elif fname == "k":
            kw[fname] = 2**40 + i
        elif fname in ("status",):
            kw[fname] = np.array([0, 1, 3], dtype=np.uint8)
        elif fname in ("mode", "state"):
            kw[fname] = 1
        elif fname == "last":
            kw[fname] = True
        elif fname == "node":
            kw[fname] = "n"
        elif fname == "compute_time":
            kw[fname] = 1.25e-5
        elif fname == "stale_steps":
            kw[fname] = 2**33 + 1
        else:
            kw[fname] = np.array([1.0e-3 * (i + 1), -2.5, 7.0e4])
    return cls(**kw)


def test_typestore_has_every_type():
    store = rths_typestore()
    for m in MESSAGES:
        assert type_name(m) in store.types


def test_bag_round_trip_every_type(tmp_path):
    from rosbags.rosbag2 import StoragePlugin, Writer

    store = rths_typestore()
    path = tmp_path / "bag"
    sent = {}
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        for i, m in enumerate(MESSAGES):
            conn = w.add_connection(f"/rths/test/{m}", type_name(m), typestore=store)
            msg = _fill(store, m, i)
            sent[m] = bytes(store.serialize_cdr(msg, type_name(m)))
            for j in range(3):
                w.write(conn, 1000 * (i * 3 + j), sent[m])
    # A fresh process with no type store reads the definitions the bag carries.
    code = r"""
import sys, json
from rosbags.highlevel import AnyReader
from pathlib import Path
out = {}
with AnyReader([Path(sys.argv[1])]) as r:
    for conn, t, raw in r.messages():
        msg = r.deserialize(raw, conn.msgtype)
        out.setdefault(conn.msgtype, []).append([int(msg.k), raw.hex()])
print(json.dumps(out))
"""
    proc = subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True, text=True, check=True)
    import json

    back = json.loads(proc.stdout)
    for i, m in enumerate(MESSAGES):
        rows = back[type_name(m)]
        assert len(rows) == 3
        assert all(k == 2**40 + i for k, _ in rows)
        assert all(bytes.fromhex(h) == sent[m] for _, h in rows)


def test_rosbags_cdr_equals_rosidl_cdr():
    """rosbags' definitions (from the .msg files) decode the rosidl-built types' CDR exactly."""
    pytest.importorskip("rths_interfaces.msg")
    from rclpy.serialization import serialize_message

    import rths_interfaces.msg as M

    store = rths_typestore()
    for i, m in enumerate(MESSAGES):
        ours = _fill(store, m, i)
        ros = getattr(M, m)()
        for fname in ours.__dataclass_fields__:
            if fname.startswith("__") or fname.isupper():
                continue
            v = getattr(ours, fname)
            if fname == "header":
                ros.header.stamp.sec = v.stamp.sec
                ros.header.stamp.nanosec = v.stamp.nanosec
                ros.header.frame_id = v.frame_id
            elif isinstance(v, np.ndarray):
                setattr(ros, fname, v.tolist())
            else:
                setattr(ros, fname, v)
        # CDR padding bytes are unspecified (rclpy leaves them uninitialised), so compare what the
        # rosidl bytes decode to under the rosbags definition, re-encoded, with the rosbags bytes.
        ros_raw = serialize_message(ros)
        ours_raw = bytes(store.serialize_cdr(ours, type_name(m)))
        assert len(ros_raw) == len(ours_raw), m
        decoded = store.deserialize_cdr(ros_raw, type_name(m))
        assert bytes(store.serialize_cdr(decoded, type_name(m))) == ours_raw, m
