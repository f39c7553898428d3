"""The writer process writes every message it is handed, in batches, into a readable bag."""

import numpy as np

from rths_common.cdr import layout
from rths_system.bagwriter import BATCH, BagWriterProcess


def test_writer_process_round_trip(tmp_path):
    from rosbags.highlevel import AnyReader

    bag = tmp_path / "bag"
    w = BagWriterProcess(bag, [("/rths/damper_measurement", "rths_interfaces/msg/DamperMeasurement")])
    lay = layout("DamperMeasurement")
    n = 3 * BATCH + 5  # several full batches and a partial one, flushed by close()
    sent = []
    for k in range(n):
        raw = lay.encode(10**9 + k, k, force=np.array([float(k), -k]), displacement=np.zeros(2),
                         current=np.ones(2), status=np.zeros(2, dtype=np.uint8))
        sent.append(raw)
        w.write(0, 10**9 + k, raw)
    assert w.close() == n
    with AnyReader([bag]) as r:
        got = [(t, bytes(raw)) for _, t, raw in r.messages()]
    assert [t for t, _ in got] == [10**9 + k for k in range(n)]
    assert [raw for _, raw in got] == sent


def test_writer_refuses_an_existing_bag(tmp_path):
    import pytest

    (tmp_path / "bag").mkdir()
    with pytest.raises(RuntimeError, match="bag writer"):
        BagWriterProcess(tmp_path / "bag", [("/x", "rths_interfaces/msg/SensorOutputs")])
