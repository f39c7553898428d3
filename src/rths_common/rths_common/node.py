"""Glue shared by every rths node: QoS, stamps, array conversion, heartbeats, readiness, spinning.

The node classes of the packages derive from :class:`RthsNode`; they hold no numerics (that lives
in each package's core) and only translate messages and parameters into core calls.

Life cycle of a run (the same in both layouts and modes):

1. every node creates its publishers and subscriptions and, once all of them are matched,
   publishes ``StepHeartbeat(state=READY)`` a few times a second;
2. ``truck_response`` waits for READY from every node named in its ``wait_for`` parameter, then
   publishes step 0 (lockstep) or starts its 1024 Hz clock (realtime);
3. each node answers its inputs step by step; ``truck_response`` ends the run with a DONE
   heartbeat, and any node that detects a fault (missing measurements) sends FAULT; every node
   stops when it sees DONE from ``truck_response`` or any FAULT.
"""

from __future__ import annotations

import array
import gc
import signal
import sys
import time

import numpy as np
import rclpy
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy, DurabilityPolicy, HistoryPolicy

from rths_common import topics
from rths_common.sandbox import require_sandbox

from rths_interfaces.msg import StepHeartbeat

MODES = ("lockstep", "realtime")


def rths_qos() -> QoSProfile:
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=topics.QOS_DEPTH,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.VOLATILE,
    )


def stamp(header) -> int:
    """Write the wall-clock time into ``header.stamp``; return it in ns."""
    now = time.time_ns()
    header.stamp.sec = now // 1_000_000_000
    header.stamp.nanosec = now % 1_000_000_000
    return now


def stamp_ns(header) -> int:
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def f64(values) -> array.array:
    """A float64[] message field value from a numpy array (fast path, no per-element checks)."""
    a = array.array("d")
    a.frombytes(np.ascontiguousarray(values, dtype=np.float64).tobytes())
    return a


def as_np(field) -> np.ndarray:
    """A float64[] message field as a numpy array (a copy: messages are reused)."""
    return np.frombuffer(field, dtype=np.float64).copy() if len(field) else np.zeros(0)


class RthsNode(Node):
    """Base of every rths node: parameters, heartbeat, readiness and stop handling."""

    def __init__(self, name: str, **kwargs):
        super().__init__(name, **kwargs)
        self.mode = self.declare_parameter("mode", "lockstep").value
        if self.mode not in MODES:
            raise ValueError(f"parameter mode: must be one of {MODES}, got {self.mode!r}")
        self.fault_timeout_s = float(self.declare_parameter("fault_timeout_s", 2.0).value)
        self.fault_steps = int(self.declare_parameter("fault_steps", 100).value)
        self.executor_kind = self.declare_parameter("executor", "events").value
        self.qos = rths_qos()
        self.finished = False
        self.k_last = 0
        self._on_finished = None
        self.final_state = None
        self.started = False
        self._hb = StepHeartbeat()
        self._hb.node = name
        self.hb_pub = self.create_publisher(StepHeartbeat, topics.HEARTBEAT, self.qos)
        self.create_subscription(StepHeartbeat, topics.HEARTBEAT, self._on_heartbeat, self.qos)
        self._ready_timer = self.create_timer(0.2, self._ready_tick)
        self._required_pubs = []
        self._required_subs = []

    # -- readiness -------------------------------------------------------------------------
    def require_matched(self, publishers=(), subscriptions=()) -> None:
        """Publishers that need a subscriber and subscriptions that need a publisher before READY."""
        self._required_pubs.extend(publishers)
        self._required_subs.extend(subscriptions)

    def matched(self) -> bool:
        return all(p.get_subscription_count() > 0 for p in self._required_pubs) and all(
            s.get_publisher_count() > 0 for s in self._required_subs
        )

    def _ready_tick(self) -> None:
        if self.started or self.finished:
            self._ready_timer.cancel()
            return
        if self.matched():
            self.heartbeat(0, StepHeartbeat.STATE_READY)

    # -- heartbeats ------------------------------------------------------------------------
    stale_steps = 0  # nodes that substitute late inputs (realtime) count them here

    def heartbeat(self, k: int, state: int = StepHeartbeat.STATE_RUNNING, compute_time: float = 0.0) -> None:
        hb = self._hb
        stamp(hb.header)
        hb.k = int(k)
        self.k_last = max(self.k_last, hb.k)
        hb.state = int(state)
        hb.compute_time = float(compute_time)
        hb.stale_steps = int(self.stale_steps)
        self.hb_pub.publish(hb)

    def _on_heartbeat(self, msg: StepHeartbeat) -> None:
        if msg.node == self.get_name():
            return
        if msg.state == StepHeartbeat.STATE_FAULT:
            self.on_stop(fault=True, source=msg.node)
        elif msg.state == StepHeartbeat.STATE_DONE and msg.node == "truck_response":
            self.on_stop(fault=False, source=msg.node)
        self.on_heartbeat(msg)

    def on_heartbeat(self, msg: StepHeartbeat) -> None:
        """Hook for nodes that watch other nodes' heartbeats (truck_response, monitor)."""

    def on_stop(self, fault: bool, source: str) -> None:
        """Another node ended the run; default: finish, with a last heartbeat (counts for the monitor)."""
        self.finish(StepHeartbeat.STATE_FAULT if fault else StepHeartbeat.STATE_DONE, announce=True)

    def finish(self, state: int, k: int = 0, announce: bool = True) -> None:
        if self.finished:
            return
        self.final_state = state
        if announce:
            for _ in range(3):
                self.heartbeat(max(int(k), self.k_last), state)
        self.finished = True
        if self._on_finished is not None:
            self._on_finished()


_stop_requested = False


def _request_stop(signum, frame):  # noqa: ARG001
    global _stop_requested
    _stop_requested = True


def make_executor(kind: str = "events"):
    if kind == "events":
        from rclpy.experimental import EventsExecutor

        return EventsExecutor()
    if kind == "single":
        return rclpy.executors.SingleThreadedExecutor()
    raise ValueError(f"executor: must be 'events' or 'single', got {kind!r}")


def spin_until_finished(nodes, executor_kind: str = "events", timeout_s: float | None = None, linger_s: float = 0.3) -> bool:
    """Spin ``nodes`` until every one has finished (or SIGINT/SIGTERM, or the timeout).

    The executor runs its own loop (``spin_until_future_complete`` on a future that the last
    node to finish completes; a 20 Hz timer also completes it on a stop request or the timeout),
    so no Python round trip is spent between callbacks.  Returns True if all nodes finished by
    themselves.  After that, spins on for ``linger_s`` so that final messages go out.
    """
    from rclpy.task import Future

    signal.signal(signal.SIGTERM, _request_stop)
    signal.signal(signal.SIGINT, _request_stop)
    ex = make_executor(executor_kind)
    for n in nodes:
        ex.add_node(n)
    done = Future()
    t_end = None if timeout_s is None else time.monotonic() + timeout_s
    state = {"timed_out": False}

    def check():
        if done.done():
            return
        if all(n.finished for n in nodes):
            done.set_result(True)
        elif _stop_requested:
            done.set_result(False)
        elif t_end is not None and time.monotonic() > t_end:
            state["timed_out"] = True
            done.set_result(False)

    for n in nodes:
        n._on_finished = check
    watch = nodes[0].create_timer(0.05, check)
    # No cyclic-GC pauses inside the 1024 Hz loop: per-step objects die by reference counting.
    gc.collect()
    gc.freeze()
    gc_was_enabled = gc.isenabled()
    gc.disable()
    try:
        while not done.done():
            ex.spin_until_future_complete(done, timeout_sec=1.0)
        ok = bool(done.result())
        linger = Future()
        ex.spin_until_future_complete(linger, timeout_sec=linger_s)
    finally:
        if gc_was_enabled:
            gc.enable()
        gc.unfreeze()
        watch.cancel()
        for n in nodes:
            if hasattr(n, "close"):
                n.close()
        # Detach the nodes (remove them and drop their weak reference to the executor) and let the
        # executor stop completely before anyone destroys a node: Node.destroy_node() wakes the
        # node's executor, and waking an EventsExecutor that is shut down crashes the process.
        for n in nodes:
            try:
                n.executor = None
            except Exception:  # already detached
                pass
        ex.shutdown(timeout_sec=5.0)
    return ok


def main_single(node_factory, args=None, what: str = "rths node") -> int:
    """The ``main()`` of one node as its own process (what ``ros2 run`` starts)."""
    from rths_common.sandbox import SandboxError

    try:
        require_sandbox(what)
    except SandboxError as exc:
        print(f"{what}: {exc}", file=sys.stderr)
        return 2
    rclpy.init(args=args)
    try:
        node = node_factory()
        ok = spin_until_finished([node], executor_kind=node.executor_kind)
        state = node.final_state
        node.destroy_node()
    finally:
        if rclpy.ok():
            rclpy.shutdown()
    return 0 if ok and state != StepHeartbeat.STATE_FAULT else 1
