"""The fast CDR codec agrees with rosidl's serialisation of every rths message type."""

import numpy as np
import pytest

from rths_common.cdr import layout
from rths_common.msgtypes import MESSAGES

M = pytest.importorskip("rths_interfaces.msg")
from rclpy.serialization import deserialize_message, serialize_message  # noqa: E402


def _values(name, n):
    rng = np.random.default_rng(len(name) + n)
    vals = {}
    for typ, f in layout(name).fields:
        if typ == "float64[]":
            vals[f] = rng.normal(size=n) * 1e3
        elif typ == "uint8[]":
            vals[f] = rng.integers(0, 4, size=n).astype(np.uint8)
        elif typ == "uint8":
            vals[f] = 2
        elif typ == "bool":
            vals[f] = True
        elif typ == "float64":
            vals[f] = 1.25e-5
        elif typ == "uint64":
            vals[f] = 2**35 + n
        elif typ == "string":
            vals[f] = "node" * (n % 3)
    return vals


def _ros(name, stamp, k, frame_id, vals):
    msg = getattr(M, name)()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp, 10**9)
    msg.header.frame_id = frame_id
    msg.k = k
    for f, v in vals.items():
        setattr(msg, f, v.tolist() if isinstance(v, np.ndarray) else v)
    return msg


@pytest.mark.parametrize("n", [0, 1, 3, 14])
@pytest.mark.parametrize("frame_id", ["", "abc", "abcdefgh"])
@pytest.mark.parametrize("name", MESSAGES)
def test_encode_is_what_rosidl_decodes_and_decode_reads_rosidl(name, frame_id, n):
    stamp, k = 1797206804 * 10**9 + 871188966, 2**40 + 5
    vals = _values(name, n)
    lay = layout(name)
    ours = lay.encode(stamp, k, frame_id, **vals)
    cls = getattr(M, name)
    ref = _ros(name, stamp, k, frame_id, vals)
    # rosidl decodes our bytes into the same message ...
    back = deserialize_message(ours, cls)
    assert back == ref
    # ... and we decode rosidl's bytes (padding, and with empty sequences trailing bytes, are unspecified)
    theirs = serialize_message(ref)
    assert len(theirs) >= len(ours)
    d = lay.decode(theirs)
    assert d["stamp_ns"] == stamp and d["k"] == k and d["frame_id"] == frame_id
    for f, v in vals.items():
        if isinstance(v, np.ndarray):
            assert np.array_equal(d[f], v), f
        else:
            assert d[f] == v, f


def test_unknown_message_is_refused():
    with pytest.raises(KeyError):
        layout("Nope")
