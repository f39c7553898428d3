"""bagread: a run bag written with rosbags reads back by step k, with gaps, duplicates, faults and damage."""

import numpy as np
import pytest

from bagtools import T0_NS, write_random_bag, write_side_files
from rths_common import topics as T
from rths_system.bagread import latency_from_bag, load_run_bag


def test_round_trip_by_step(tmp_path):
    bag = tmp_path / "b"
    d = write_random_bag(bag, 50, n_d=3)
    write_side_files(bag, {"run": {"duration": 0.05}}, {"dt": 1 / 1024, "n_steps": 50, "control": "passive-on"})
    b = load_run_bag(bag)
    assert b.n_steps == 50 and not b.recovered
    m = b.series(T.DAMPER_MEASUREMENT)
    assert np.array_equal(m["force"], d["force"])
    assert np.array_equal(m["displacement"], d["meas_disp"])
    assert np.array_equal(m["status"], d["status"].astype(float))
    assert np.array_equal(b.series(T.INTERFACE_COMMAND)["velocity"], d["cmd_vel"])
    assert np.array_equal(b.series(T.SENSORS)["strain"], d["strain"])
    assert np.array_equal(b.series(T.DAMPER_COMMAND)["current"], d["current"])
    assert b.series(T.DAMPER_COMMAND)["voltage"].shape == (50, 0)
    assert np.array_equal(b.series(T.TRUCK_RESPONSE)["extra"][:, 0], d["y_t"][:, -1])
    assert b.topics[T.DAMPER_MEASUREMENT] == {"type": "rths_interfaces/msg/DamperMeasurement", "count": 50}
    assert b.topics[T.HEARTBEAT]["count"] == 5
    assert b.heartbeats.final_states()["truck_response"] == {"state": "done", "k": 49}
    assert b.meta["control"] == "passive-on" and b.scenario == {"run": {"duration": 0.05}} and b.monitor is None
    ic = b.series(T.INTERFACE_COMMAND)
    assert ic.stamp_ns[7] == T0_NS + 7 * 976_562 + 20_000  # header stamps kept exactly
    assert np.all(m.recv_ns - ic.stamp_ns == d["latency_ns"])  # bag log time = receive time
    assert all(g["missing"] == 0 and g["duplicated"] == 0 for g in b.step_gaps().values())


def test_gaps_duplicates_and_held_forces(tmp_path):
    bag = tmp_path / "b"
    d = write_random_bag(bag, 40, drop={5, 6, 7, 20}, duplicate={11})
    b = load_run_bag(bag)
    g = b.step_gaps()[T.DAMPER_MEASUREMENT]
    assert g["gaps"] == [[5, 7], [20, 20]] and g["missing"] == 4 and g["duplicated"] == 1
    assert b.step_gaps()[T.INTERFACE_COMMAND]["missing"] == 0
    f, measured = b.forces()
    assert f.shape == (40, 2) and measured.sum() == 36
    assert np.array_equal(f[5], d["force"][4]) and np.array_equal(f[7], d["force"][4])  # held
    assert np.array_equal(f[20], d["force"][19]) and np.array_equal(f[21], d["force"][21])
    fn, _ = b.forces(hold=False)
    assert np.all(np.isnan(fn[5:8]))


def test_cut_short_by_a_fault(tmp_path):
    bag = tmp_path / "b"
    d = write_random_bag(bag, 100, fault_at=63)
    write_side_files(bag, None, {"dt": 1 / 1024, "n_steps": 100})
    b = load_run_bag(bag)
    assert b.n_steps == 64 and b.last_measured_k == 63
    assert b.heartbeats.faults() == [{"node": "convolution", "k": 63}]
    f, measured = b.forces()
    assert f.shape == (64, 2) and measured.all() and np.array_equal(f, d["force"][:64])


def test_unclosed_damaged_bag_is_recovered_up_to_the_damage(tmp_path):
    # 32 dampers make ~2.6 kB per step: the 1 MiB chunks of the mcap writer flush during the run.
    bag = tmp_path / "b"
    d = write_random_bag(bag, 900, n_d=32)
    full = load_run_bag(bag)
    mcap = next(bag.glob("*.mcap"))
    raw = mcap.read_bytes()
    mcap.write_bytes(raw[: int(len(raw) * 0.7)])  # the writer died mid-chunk: no summary, no footer
    (bag / "metadata.yaml").unlink()  # and never wrote the metadata
    b = load_run_bag(bag)
    assert b.recovered
    n = b.last_measured_k + 1
    assert 100 < n < 900
    f, measured = b.forces()
    assert measured.all() and np.array_equal(f, d["force"][:n])
    assert np.array_equal(f, full.forces(n)[0])


def test_latency_recomputed_from_stamps(tmp_path):
    bag = tmp_path / "b"
    d = write_random_bag(bag, 200, drop={50})
    b = load_run_bag(bag)
    s = latency_from_bag(b)
    lat_us = np.delete(d["latency_ns"], 50) * 1e-3
    assert s["loop_latency_p50_us"] == pytest.approx(np.percentile(lat_us, 50))
    assert s["loop_latency_max_us"] == pytest.approx(lat_us.max())
    misses = int(np.count_nonzero(lat_us > 1e6 / 1024))
    assert s["deadline_misses"] == misses and s["unanswered_steps"] == 1
    assert s["missed_fraction"] == pytest.approx((misses + 1) / 200)


def test_not_a_bag(tmp_path):
    with pytest.raises(FileNotFoundError, match="bag not found"):
        load_run_bag(tmp_path / "nope")
    (tmp_path / "empty").mkdir()
    with pytest.raises(FileNotFoundError, match="not a bag directory"):
        load_run_bag(tmp_path / "empty")
