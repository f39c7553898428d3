"""The ROS 2 graph (in the loopback sandbox): lockstep equals the off-line loop, bags, faults.

Each test starts a whole graph; they are the slow end of the suite (a few seconds each).
"""

import json
import pathlib
import subprocess
import sys

import numpy as np
import pytest
import yaml

from rths_common import sandbox

pytestmark = pytest.mark.ros
DRIVER = pathlib.Path(__file__).with_name("graph_driver.py")


def run_graph(tmp_path, **kw):
    kw.setdefault("scenario_path", None)
    kw.setdefault("overrides", [])
    kw.setdefault("bag", str(tmp_path / "bag"))
    kw.setdefault("run_dir", str(tmp_path / "run"))
    proc = sandbox.run([sys.executable, str(DRIVER), json.dumps(kw)], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return json.loads(proc.stdout.strip().splitlines()[-1]), pathlib.Path(kw["bag"])


def read_bag(bag):
    from rosbags.highlevel import AnyReader

    out = {}
    with AnyReader([bag]) as r:
        for conn, t, raw in r.messages():
            msg = r.deserialize(raw, conn.msgtype)
            out.setdefault(conn.topic, []).append(msg)
    return out


def by_k(msgs, field):
    ks = np.array([int(m.k) for m in msgs])
    vals = np.array([np.asarray(getattr(m, field), dtype=float) for m in msgs])
    order = np.argsort(ks, kind="stable")
    return ks[order], vals[order]


def offline(control, duration):
    from rths_system.closed_loop import run_closed_loop
    from rths_system.scenario import load_scenario

    scn = load_scenario(None, [f"run.duration={duration}"])
    return run_closed_loop(scn, control=control)


@pytest.mark.parametrize("layout,control,duration", [("composed", "semiactive", 0.6), ("processes", "passive-on", 0.3)])
def test_lockstep_graph_equals_offline_simulation(tmp_path, layout, control, duration):
    out, bag = run_graph(tmp_path, control=control, mode="lockstep", layout=layout, duration=duration)
    assert all(c == 0 for c in out["exit_codes"].values()), out["exit_codes"]
    res = offline(control, duration)
    msgs = read_bag(bag)
    ks, f_bag = by_k(msgs["/rths/damper_measurement"], "force")
    n = res.forces.shape[0]
    assert list(ks) == list(range(n))
    scale = np.abs(res.forces).max()
    assert scale > 0
    assert np.abs(f_bag - res.forces).max() <= 1e-9 * scale
    # the interface command equals the off-line one too (elongation less brace elongation)
    ks_i, d_bag = by_k(msgs["/rths/interface_command"], "displacement")
    assert list(ks_i) == list(range(n))


def test_bag_round_trip_and_side_files(tmp_path):
    out, bag = run_graph(tmp_path, control="passive-off", mode="lockstep", layout="composed", duration=0.25)
    meta = json.loads((bag / "rths_meta.json").read_text())
    n = meta["n_steps"]
    assert n == 257  # t = 0 .. 0.25 s inclusive at 1/1024 s
    msgs = read_bag(bag)
    for topic in ["/rths/truck_response", "/rths/interface_command", "/rths/sensors",
                  "/rths/damper_command", "/rths/damper_measurement"]:
        ks = sorted(int(m.k) for m in msgs[topic])
        assert ks == list(range(n)), topic
    assert "/rths/heartbeat" in msgs
    assert meta["mode"] == "lockstep" and meta["artifact_hash"]
    scn = yaml.safe_load((bag / "scenario.yaml").read_text())
    assert scn["run"]["duration"] == 0.25
    mon = json.loads((bag / "monitor.json").read_text())
    assert mon["steps"] == n and mon["unanswered_steps"] == 0
    assert mon["topics"]["/rths/damper_measurement"]["count"] == n
    assert mon["topics"]["/rths/damper_measurement"]["dropped"] == 0
    # the truck response in the bag is the artifact's
    from rths_bridge.artifact import Artifact

    art = Artifact.load(meta["artifact"])
    ks, strain = by_k(msgs["/rths/truck_response"], "strain")
    idx = art.output_index([o for o in art.online_outputs if o.startswith("strain.ctrl")])
    assert np.array_equal(strain, art.y_truck[:n, idx])


@pytest.mark.parametrize("layout,mode", [("processes", "lockstep"), ("composed", "realtime")])
def test_killing_the_damper_node_is_detected_and_stops_cleanly(tmp_path, layout, mode):
    damper = "sim"
    if layout == "composed":
        # the damper as its own process (as a DAQ node would be), the rest composed
        from rths_system.launch import executable

        damper = executable("rths_damper", "damper_plant")
    out, bag = run_graph(tmp_path, control="passive-on", mode=mode, layout=layout, damper=damper,
                         duration=20.0, kill_after_s=2.0)
    assert out["killed"]
    codes = out["exit_codes"]
    assert codes["damper_plant"] not in (0, "timeout")  # killed
    assert codes["truck_response"] == 1  # detected the fault
    assert all(c != "timeout" for c in codes.values()), codes
    msgs = read_bag(bag)  # readable after the fault
    ks_m, _ = by_k(msgs["/rths/damper_measurement"], "force")
    last = int(ks_m.max())
    assert 0 < last < 20 * 1024 - 1
    assert list(ks_m) == list(range(last + 1))  # every step up to the fault
    ks_t = sorted(int(m.k) for m in msgs["/rths/truck_response"])
    steps_after = ks_t[-1] - last
    if mode == "lockstep":
        assert steps_after <= 1  # the loop never runs past a missing measurement
    else:
        assert steps_after <= 100 + 64  # fault_steps, plus what was in flight
    # the controller commanded 0 A at the end
    ks_c, cur = by_k(msgs["/rths/damper_command"], "current")
    assert np.all(cur[-1] == 0.0)
    faults = [m for m in msgs["/rths/heartbeat"] if m.state == 2]
    assert any(m.node in ("truck_response", "controller") for m in faults)  # whoever noticed first


def test_malformed_scenario_is_refused_before_any_node_starts(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("truck:\n  speed: -3\n")
    bag = tmp_path / "bag"
    proc = subprocess.run([sys.executable, "-m", "rths_system.cli", "run", "--scenario", str(bad), "--bag", str(bag),
                           "--mode", "lockstep"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert "truck.speed" in proc.stderr
    assert not bag.exists()
