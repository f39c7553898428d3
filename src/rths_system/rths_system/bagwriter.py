"""A bag writer in a process of its own (plain Python: rosbags, no rclpy).

The recorder node lives in the graph's process (composed layout) and must not hold up the 1024 Hz
loop: assembling mcap records and chunks is Python work that, in a thread, would compete with the
loop for the GIL.  So the node only hands each raw CDR message, with its connection index and
receive time, down a pipe (one ``os.write``, the GIL released) to this writer process, which runs
the rosbags ``Writer`` on the other core.  The bag is written progressively and closed when the
pipe closes; the writer reports the number of messages it wrote.
"""

from __future__ import annotations

import multiprocessing as mp
import pathlib
import struct

_HEAD = struct.Struct("<HQI")  # connection index, receive time (ns), payload length
BATCH = 64  # messages per pipe write (about 10 ms of the loop): few system calls, few wake-ups


def _writer_main(bag_path: str, storage: str, connections, pipe_in, pipe_out) -> None:
    from rosbags.rosbag2 import StoragePlugin, Writer

    from rths_common.msgtypes import rths_typestore

    try:
        plugin = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}[storage]
        store = rths_typestore()
        w = Writer(pathlib.Path(bag_path), version=9, storage_plugin=plugin)
        w.open()
        conns = [w.add_connection(topic, msgtype, typestore=store) for topic, msgtype in connections]
    except Exception as exc:  # tell the node why, then stop
        pipe_out.send(("error", f"{type(exc).__name__}: {exc}"))
        return
    pipe_out.send(("ready", None))
    n = 0
    try:
        while True:
            try:
                b = pipe_in.recv_bytes()
            except EOFError:
                break
            if not b:
                break
            mv, off = memoryview(b), 0
            while off < len(b):
                cid, t, size = _HEAD.unpack_from(b, off)
                off += _HEAD.size
                w.write(conns[cid], t, mv[off : off + size])
                off += size
                n += 1
    finally:
        w.close()
        pipe_out.send(("closed", n))


class BagWriterProcess:
    """Start a writer process for a new bag; ``write`` raw messages; ``close`` to finish it."""

    def __init__(self, bag_path, connections, storage: str = "mcap", timeout_s: float = 30.0):
        if storage not in ("mcap", "sqlite3"):
            raise ValueError(f"storage: must be mcap or sqlite3, got {storage!r}")
        ctx = mp.get_context("spawn")  # never fork a process that runs DDS threads
        self._rx, self._tx = ctx.Pipe(duplex=False)
        self._status_rx, status_tx = ctx.Pipe(duplex=False)
        self.proc = ctx.Process(target=_writer_main, name="rths-bag-writer", daemon=True,
                                args=(str(bag_path), storage, list(connections), self._rx, status_tx))
        self.proc.start()
        if not self._status_rx.poll(timeout_s):
            raise RuntimeError(f"bag writer for {bag_path} did not start within {timeout_s} s")
        kind, info = self._status_rx.recv()
        if kind != "ready":
            raise RuntimeError(f"bag writer for {bag_path}: {info}")
        self.closed = False
        self._buf: list = []

    def write(self, cid: int, t_ns: int, raw) -> None:
        """Queue one message; every BATCH messages go down the pipe in one write."""
        buf = self._buf
        buf.append(_HEAD.pack(cid, t_ns, len(raw)))
        buf.append(raw)
        if len(buf) >= 2 * BATCH:
            self.flush()

    def flush(self) -> None:
        if self._buf:
            self._tx.send_bytes(b"".join(self._buf))
            self._buf.clear()

    def close(self, timeout_s: float = 60.0) -> int | None:
        """Finish the bag; returns the number of messages the writer wrote (None if unknown)."""
        if self.closed:
            return None
        self.closed = True
        try:
            self.flush()
            self._tx.send_bytes(b"")
            self._tx.close()
        except OSError:
            pass
        n = None
        if self._status_rx.poll(timeout_s):
            kind, info = self._status_rx.recv()
            n = info if kind == "closed" else None
        self.proc.join(timeout_s)
        return n
