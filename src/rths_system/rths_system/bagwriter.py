"""A bag writer in a process of its own (plain Python: rosbags, no rclpy).

The recorder node lives in the graph's process (composed layout) and must not hold up the 1024 Hz
loop: assembling mcap records and chunks is Python work that, in a thread, would compete with the
loop for the GIL.  So the node only hands the raw CDR messages, with their connection index and
receive time, down a pipe in batches (one ``os.write`` per batch, the GIL released) to this
writer, started as ``python -m rths_system.bagwriter`` (a plain child process: nothing of the
parent is re-imported), which runs the rosbags ``Writer`` on the other core.  The bag is written
progressively and closed when the pipe closes; the writer then reports how many messages it wrote.

Wire format on the child's stdin: a JSON line ``{"bag": path, "storage": ..., "connections":
[[topic, msgtype], ...]}``, then records ``<H connection, Q receive time ns, I length>`` + payload;
status lines on its stdout: ``ready``, ``error <text>``, ``closed <n>``.
"""

from __future__ import annotations

import json
import os
import pathlib
import struct
import subprocess
import sys

_HEAD = struct.Struct("<HQI")  # connection index, receive time (ns), payload length
BATCH = 64  # messages per pipe write (about 10 ms of the loop): few system calls, few wake-ups


def _read_exact(stream, n: int) -> bytes:
    b = stream.read(n)
    return b if b is not None else b""


def writer_main() -> int:
    """The child: read the header line, then records from stdin until EOF; write the bag."""
    from rosbags.rosbag2 import StoragePlugin, Writer

    from rths_common.msgtypes import rths_typestore

    inp, out = sys.stdin.buffer, sys.stdout
    try:
        cfg = json.loads(inp.readline())
        plugin = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}[cfg["storage"]]
        w = Writer(pathlib.Path(cfg["bag"]), version=9, storage_plugin=plugin)
        w.open()
        store = rths_typestore()
        conns = [w.add_connection(topic, msgtype, typestore=store) for topic, msgtype in cfg["connections"]]
    except Exception as exc:  # tell the parent why, then stop
        print(f"error {type(exc).__name__}: {exc}", file=out, flush=True)
        return 1
    print("ready", file=out, flush=True)
    n = 0
    try:
        while True:
            head = _read_exact(inp, _HEAD.size)
            if len(head) < _HEAD.size:
                break
            cid, t, size = _HEAD.unpack(head)
            w.write(conns[cid], t, _read_exact(inp, size))
            n += 1
    finally:
        w.close()
        print(f"closed {n}", file=out, flush=True)
    return 0


class BagWriterProcess:
    """Start a writer process for a new bag; ``write`` raw messages; ``close`` to finish it."""

    def __init__(self, bag_path, connections, storage: str = "mcap", timeout_s: float = 30.0):
        if storage not in ("mcap", "sqlite3"):
            raise ValueError(f"storage: must be mcap or sqlite3, got {storage!r}")
        self.proc = subprocess.Popen([sys.executable, "-m", "rths_system.bagwriter"], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, bufsize=0)
        head = {"bag": str(bag_path), "storage": storage, "connections": [list(c) for c in connections]}
        self.proc.stdin.write((json.dumps(head) + "\n").encode())
        status = self.proc.stdout.readline().decode().strip()
        if status != "ready":
            self.proc.wait(timeout_s)
            raise RuntimeError(f"bag writer for {bag_path}: {status or 'exited without a word'}")
        self._fd = self.proc.stdin.fileno()
        self._buf: list = []
        self.closed = False

    def write(self, cid: int, t_ns: int, raw) -> None:
        """Queue one message; every BATCH messages go down the pipe in one write."""
        buf = self._buf
        buf.append(_HEAD.pack(cid, t_ns, len(raw)))
        buf.append(raw)
        if len(buf) >= 2 * BATCH:
            self.flush()

    def flush(self) -> None:
        if self._buf:
            data = b"".join(self._buf)
            self._buf.clear()
            view = memoryview(data)
            while view:
                view = view[os.write(self._fd, view):]

    def close(self, timeout_s: float = 60.0) -> int | None:
        """Finish the bag; returns the number of messages the writer wrote (None if unknown)."""
        if self.closed:
            return None
        self.closed = True
        try:
            self.flush()
        finally:
            self.proc.stdin.close()
        status = self.proc.stdout.readline().decode().strip()
        self.proc.wait(timeout_s)
        return int(status.split()[1]) if status.startswith("closed ") else None


if __name__ == "__main__":
    sys.exit(writer_main())
