"""The loopback-only sandbox: no packet of a DDS participant leaves loopback.

The test builds a throw-away "host" network namespace that has, besides loopback, a veth pair
``up0``/``up1`` standing for a real uplink (address, default route and multicast on ``up0``), and
counts the packets sent on ``up0`` while a ROS 2 talker runs for a few seconds:

* through the project's sandbox: the count must be 0;
* as a control, the same talker started directly in that namespace without the sandbox: the count
  must be > 0 (Fast DDS discovery multicasts on the uplink), which proves that the counter sees a
  leak and so that the first assertion would fail if confinement were removed.
"""

import json
import os
import pathlib
import subprocess
import sys
import textwrap

import pytest

from rths_common import sandbox

pytestmark = pytest.mark.ros

TALKER = textwrap.dedent(
    """
    import time, rclpy
    from std_msgs.msg import String
    from rths_common.sandbox import require_sandbox
    require_sandbox("talker")
    rclpy.init()
    node = rclpy.create_node("leak_probe")
    pub = node.create_publisher(String, "/leak_probe", 10)
    t_end = time.monotonic() + 3.0
    while time.monotonic() < t_end:
        pub.publish(String(data="x" * 64))
        rclpy.spin_once(node, timeout_sec=0.05)
    node.destroy_node()
    rclpy.shutdown()
    print("TALKER_DONE", flush=True)
    """
)

HOST = textwrap.dedent(
    """
    set -e
    ip link set lo up
    sysctl -qw net.ipv6.conf.all.disable_ipv6=1
    sysctl -qw net.ipv6.conf.default.disable_ipv6=1
    ip link add up0 type veth peer name up1
    ip addr add 10.231.7.1/24 dev up0
    ip link set up0 multicast on
    ip link set up0 up
    ip link set up1 up
    ip route add default via 10.231.7.2 dev up0
    count() { ip -s -j link show dev up0 | python3 -c 'import json,sys; print(json.load(sys.stdin)[0]["stats64"]["tx"]["packets"])'; }
    before=$(count)
    "$@"
    after=$(count)
    echo "UPLINK_TX_PACKETS $((after - before))"
    """
)


def _uplink_packets(cmd, env):
    argv = ["unshare", "--net", "--mount", "bash", "-c", HOST, "host", *cmd]
    proc = subprocess.run(argv, capture_output=True, text=True, timeout=120, env=env)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "TALKER_DONE" in proc.stdout, proc.stdout + proc.stderr
    line = [ln for ln in proc.stdout.splitlines() if ln.startswith("UPLINK_TX_PACKETS")][-1]
    return int(line.split()[1])


@pytest.fixture(scope="module")
def talker(tmp_path_factory):
    p = tmp_path_factory.mktemp("leak") / "talker.py"
    p.write_text(TALKER)
    return str(p)


def test_sandboxed_participant_sends_nothing_on_the_uplink(talker):
    env = dict(os.environ)
    for var in ("ROS_AUTOMATIC_DISCOVERY_RANGE", "RTHS_SANDBOX", "RTHS_ALLOW_UNCONFINED"):
        env.pop(var, None)
    cmd = [sys.executable, "-m", "rths_common.sandbox", "--", sys.executable, talker]
    assert _uplink_packets(cmd, env) == 0


def test_control_unconfined_participant_is_seen_on_the_uplink(talker):
    env = dict(os.environ)
    env.pop("ROS_AUTOMATIC_DISCOVERY_RANGE", None)
    env.pop("RTHS_SANDBOX", None)
    env["RTHS_ALLOW_UNCONFINED"] = "1"
    assert _uplink_packets([sys.executable, talker], env) > 0


def test_nodes_refuse_to_start_outside_the_sandbox():
    code = "from rths_common.sandbox import require_sandbox; require_sandbox('x')"
    env = {k: v for k, v in os.environ.items() if k not in ("RTHS_SANDBOX", "RTHS_ALLOW_UNCONFINED")}
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert proc.returncode != 0 and "refuses to start a DDS participant" in proc.stderr


def test_sandbox_has_only_loopback_and_sets_discovery_range():
    code = (
        "import os, json; from rths_common.sandbox import interfaces, in_sandbox;"
        "print(json.dumps([interfaces(), in_sandbox(), os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'],"
        " os.environ['ROS_DOMAIN_ID'], open('/proc/mounts').read().count(' /dev/shm tmpfs')]))"
    )
    proc = sandbox.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    ifaces, inside, rng, dom, shm = json.loads(proc.stdout)
    assert ifaces == ["lo"] and inside is True and rng == "LOCALHOST" and 1 <= int(dom) <= 101
    assert shm >= 1
