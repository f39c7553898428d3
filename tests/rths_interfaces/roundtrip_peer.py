"""Two-process round trip of every rths message type (run inside the sandbox by the test).

``python roundtrip_peer.py drive`` starts ``roundtrip_peer.py echo`` as a second process, then for
each message type publishes a filled message on /rt/in/<Type>; the echo process republishes what it
received on /rt/out/<Type>; the driver compares the CDR bytes of what it sent and what came back.
Prints one line ``RESULT <Type> ok|FAIL ...`` per type and exits 0 only if all came back equal.
"""

import subprocess
import sys
import time

import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message

from rths_common.sandbox import require_sandbox
import rths_interfaces.msg as M

NAMES = ["InterfaceCommand", "DamperMeasurement", "DamperCommand", "SensorOutputs", "TruckResponse", "StepHeartbeat"]
QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


def filled(name, i):
    msg = getattr(M, name)()
    msg.header.stamp.sec = 1234 + i
    msg.header.stamp.nanosec = 567890 + i
    msg.header.frame_id = f"frame{i}"
    msg.k = 2**40 + 17 * i  # beyond 32 bits
    vals = [1.5e-3 * (i + 1), -2.25e-4, 7.0e4 + i, float(i)]
    for field, typ in msg.get_fields_and_field_types().items():
        if typ == "sequence<double>":
            setattr(msg, field, vals)
        elif typ == "sequence<uint8>":
            setattr(msg, field, [0, 1, 2, 3])
        elif typ == "uint8":
            setattr(msg, field, 2)
        elif typ == "boolean":
            setattr(msg, field, True)
        elif typ == "string":
            setattr(msg, field, f"node{i}")
        elif typ == "double":
            setattr(msg, field, 3.25e-5)
    return msg


def echo():
    rclpy.init()
    node = rclpy.create_node("rt_echo")
    pubs = {n: node.create_publisher(getattr(M, n), f"/rt/out/{n}", QOS) for n in NAMES}
    subs = [node.create_subscription(getattr(M, n), f"/rt/in/{n}", (lambda msg, n=n: pubs[n].publish(msg)), QOS) for n in NAMES]
    t_end = time.monotonic() + 60
    while rclpy.ok() and time.monotonic() < t_end:
        rclpy.spin_once(node, timeout_sec=0.1)
    del subs


def drive():
    peer = subprocess.Popen([sys.executable, __file__, "echo"])
    rclpy.init()
    node = rclpy.create_node("rt_driver")
    got = {}
    pubs = {n: node.create_publisher(getattr(M, n), f"/rt/in/{n}", QOS) for n in NAMES}
    subs = [node.create_subscription(getattr(M, n), f"/rt/out/{n}", (lambda msg, n=n: got.setdefault(n, msg)), QOS) for n in NAMES]
    sent = {n: filled(n, i) for i, n in enumerate(NAMES)}
    t_end = time.monotonic() + 40
    ok = True
    try:
        while len(got) < len(NAMES) and time.monotonic() < t_end:
            for n in NAMES:
                if n not in got and pubs[n].get_subscription_count() > 0:
                    pubs[n].publish(sent[n])
            for _ in range(5):
                rclpy.spin_once(node, timeout_sec=0.02)
        for n in NAMES:
            if n not in got:
                print(f"RESULT {n} FAIL no echo", flush=True)
                ok = False
            elif serialize_message(got[n]) != serialize_message(sent[n]):
                print(f"RESULT {n} FAIL differs: {got[n]} != {sent[n]}", flush=True)
                ok = False
            else:
                print(f"RESULT {n} ok k={got[n].k}", flush=True)
    finally:
        peer.terminate()
        peer.wait(10)
    del subs
    return 0 if ok else 1


if __name__ == "__main__":
    require_sandbox("roundtrip_peer")
    sys.exit(drive() if sys.argv[1] == "drive" else echo())
