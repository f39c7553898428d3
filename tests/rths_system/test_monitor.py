"""The latency monitor's statistics on synthetic arrivals with known answers."""

import numpy as np
import pytest

from rths_system.monitor import INTERFACE_TOPIC, MEASUREMENT_TOPIC, LatencyMonitor

DT_NS = 1e9 / 1024


def test_loop_latency_rate_and_misses():
    mon = LatencyMonitor()
    n = 1000
    loop_us = np.where(np.arange(n) % 100 == 7, 1500.0, 400.0)  # 10 steps over the deadline
    for k in range(n):
        t_cmd = int(1e12 + k * DT_NS)
        mon.on_message(INTERFACE_TOPIC, k, t_cmd, t_cmd + 20_000)
        mon.on_message(MEASUREMENT_TOPIC, k, t_cmd + int(loop_us[k] * 1e3) - 5_000, t_cmd + int(loop_us[k] * 1e3))
    s = mon.summary()
    assert s["steps"] == n and s["deadline_misses"] == 10 and s["unanswered_steps"] == 0
    assert s["missed_fraction"] == pytest.approx(0.01)
    assert s["loop_latency_p50_us"] == pytest.approx(400.0)
    assert s["loop_latency_max_us"] == pytest.approx(1500.0)
    t = s["topics"][INTERFACE_TOPIC]
    assert t["rate_hz"] == pytest.approx(1024.0, rel=1e-3)
    assert t["latency"]["p50_us"] == pytest.approx(20.0)
    assert t["jitter_us"] < 1.0
    assert s["topics"][MEASUREMENT_TOPIC]["latency"]["max_us"] == pytest.approx(5.0)


def test_dropped_duplicated_out_of_order_and_unanswered():
    mon = LatencyMonitor()
    ks = [0, 1, 2, 4, 3, 5, 5, 8, 9]  # 6, 7 dropped; 4 before 3; 5 twice
    for i, k in enumerate(ks):
        mon.on_message(INTERFACE_TOPIC, k, i * 1000, i * 1000 + 10)
    for k in [0, 1, 2, 3]:
        mon.on_message(MEASUREMENT_TOPIC, k, 0, 100_000)
    s = mon.summary()
    t = s["topics"][INTERFACE_TOPIC]
    assert (t["dropped"], t["duplicated"], t["out_of_order"]) == (2, 1, 1)
    assert s["steps"] == 8 and s["unanswered_steps"] == 4  # 4, 5, 8, 9 never answered
    assert s["missed_fraction"] == pytest.approx(4 / 8)


def test_bad_dt_is_refused():
    with pytest.raises(ValueError, match="dt"):
        LatencyMonitor(dt=0)


def test_window_summary_covers_only_what_arrived_since_the_last_call():
    mon = LatencyMonitor()
    for k in range(100):
        t = int(k * DT_NS)
        mon.on_message(INTERFACE_TOPIC, k, t, t + 1000)
        mon.on_message(MEASUREMENT_TOPIC, k, t, t + (2_000_000 if k < 10 else 300_000))
    w1 = mon.window_summary()
    assert w1["steps"] == 100 and w1["deadline_misses"] == 10
    assert w1["topics"][INTERFACE_TOPIC]["count"] == 100
    for k in range(100, 150):
        t = int(k * DT_NS)
        mon.on_message(INTERFACE_TOPIC, k, t, t + 1000)
        mon.on_message(MEASUREMENT_TOPIC, k, t, t + 300_000)
    w2 = mon.window_summary()
    assert w2["steps"] == 50 and w2["deadline_misses"] == 0
    assert w2["loop_latency_max_us"] == pytest.approx(300.0)
    assert w2["topics"][INTERFACE_TOPIC]["count"] == 50 and w2["topics"][INTERFACE_TOPIC]["total"] == 150
    assert mon.summary()["deadline_misses"] == 10  # the full account is unchanged
