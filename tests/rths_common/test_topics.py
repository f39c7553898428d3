"""peek_header_k reads stamp and k from the CDR bytes of every rths message type."""

import numpy as np
import pytest

from rths_common.msgtypes import MESSAGES, rths_typestore, type_name
from rths_common.topics import peek_header_k


@pytest.mark.parametrize("frame_id", ["", "a", "abcdefg", "abcdefgh1"])
@pytest.mark.parametrize("name", MESSAGES)
def test_peek_matches_deserialised_header(name, frame_id):
    store = rths_typestore()
    cls = store.types[type_name(name)]
    Header = store.types["std_msgs/msg/Header"]
    Time = store.types["builtin_interfaces/msg/Time"]
    kw = {}
    for f in cls.__dataclass_fields__:
        if f.startswith("__") or f.isupper():
            continue
        if f == "header":
            kw[f] = Header(stamp=Time(sec=1797206804, nanosec=871188966), frame_id=frame_id)
        elif f == "k":
            kw[f] = 2**41 + 3
        elif f == "status":
            kw[f] = np.array([1], dtype=np.uint8)
        elif f in ("mode", "state"):
            kw[f] = 0
        elif f == "last":
            kw[f] = False
        elif f == "node":
            kw[f] = "x"
        elif f == "compute_time":
            kw[f] = 0.5
        elif f == "stale_steps":
            kw[f] = 7
        else:
            kw[f] = np.array([1.0, 2.0])
    raw = bytes(store.serialize_cdr(cls(**kw), type_name(name)))
    assert peek_header_k(raw) == (1797206804 * 10**9 + 871188966, 2**41 + 3)
