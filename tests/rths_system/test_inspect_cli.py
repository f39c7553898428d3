"""./rths inspect: JSON contract keys, latency from monitor.json or recomputed, plots."""

import json

import numpy as np
import pytest

from bagtools import write_random_bag, write_side_files
from rths_common import topics as T
from rths_system.cli import main

CONTRACT = ("topics", "loop_latency_p50_us", "loop_latency_p99_us", "loop_latency_max_us", "missed_fraction")


def test_json_keys_and_recomputed_latency(tmp_path, capsys):
    bag = tmp_path / "b"
    d = write_random_bag(bag, 120, drop={40, 41})
    write_side_files(bag, {}, {"dt": 1 / 1024, "n_steps": 120, "control": "semiactive", "mode": "realtime"})
    out = tmp_path / "s.json"
    assert main(["inspect", str(bag), "--json", str(out)]) == 0
    s = json.loads(out.read_text())
    for key in CONTRACT:
        assert key in s
    assert s["topics"][T.DAMPER_MEASUREMENT] == {"type": "rths_interfaces/msg/DamperMeasurement", "count": 118}
    assert s["topics"][T.INTERFACE_COMMAND]["count"] == 120 and s["topics"][T.HEARTBEAT]["count"] == 5
    assert s["latency_source"].startswith("recomputed")
    lat = np.delete(d["latency_ns"], [40, 41]) * 1e-3
    assert s["loop_latency_p99_us"] == pytest.approx(np.percentile(lat, 99))
    assert s["loop_latency_max_us"] == pytest.approx(lat.max())
    assert s["missed_fraction"] == pytest.approx((np.count_nonzero(lat > 1e6 / 1024) + 2) / 120)
    assert s["step_gaps"][T.DAMPER_MEASUREMENT]["gaps"] == [[40, 41]]
    assert s["n_steps"] == 120 and s["complete"]  # the run reached its last step; the gap is reported apart
    text = capsys.readouterr().out
    assert "loop latency" in text and "2 missing in 1 gaps" in text


def test_monitor_json_is_preferred_and_stdout_json(tmp_path, capsys):
    bag = tmp_path / "b"
    write_random_bag(bag, 30)
    mon = {"loop_latency_p50_us": 11.0, "loop_latency_p99_us": 22.0, "loop_latency_max_us": 33.0,
           "missed_fraction": 0.5, "steps": 30, "topics": {}}
    write_side_files(bag, {}, {"dt": 1 / 1024, "n_steps": 30}, mon)
    assert main(["inspect", str(bag), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["latency_source"] == "monitor.json"
    assert (s["loop_latency_p50_us"], s["loop_latency_p99_us"], s["loop_latency_max_us"], s["missed_fraction"]) == (11.0, 22.0, 33.0, 0.5)
    assert s["complete"]


def test_plots(tmp_path):
    bag = tmp_path / "b"
    write_random_bag(bag, 60)
    assert main(["inspect", str(bag), "--plot", str(tmp_path / "p")]) == 0
    for png in ("interface_displacement.png", "strains.png", "damper_forces.png", "currents.png", "loop_latency.png"):
        assert (tmp_path / "p" / png).stat().st_size > 1000


def test_missing_bag_is_a_clear_error(tmp_path, capsys):
    assert main(["inspect", str(tmp_path / "nope")]) == 2
    assert "bag not found" in capsys.readouterr().err
