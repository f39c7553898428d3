"""A fast CDR codec for the rths message layouts (no rclpy): the 1024 Hz hot path of the nodes.

Building an rclpy message object, filling it and having rclpy convert it costs tens of
microseconds per message in Python; so does deserialising one into Python objects.  Every rths
message is a ``std_msgs/Header``, a ``uint64 k`` and then a few plain fields, so the nodes encode
and decode the CDR bytes themselves: ``encode`` returns ``bytes`` for ``Publisher.publish`` (rclpy
publishes bytes as a serialized message) and ``decode`` takes what a ``raw=True`` subscription
hands over.  The layouts are read from the package's own ``.msg`` files, and the tests check the
codec byte-for-byte (up to unspecified padding) against rosidl's serialisation of every type.

Encoding: XCDR1 little endian (encapsulation header ``00 01 00 00``), alignment relative to the
start of the body, as Fast DDS writes it.  Supported field types: ``float64[]``, ``uint8[]``,
``uint8``, ``bool``, ``float64``, ``uint64``, ``string``, and the leading ``std_msgs/Header``.
"""

from __future__ import annotations

import struct

import numpy as np

from rths_common.msgtypes import MESSAGES, msg_dir

_ENCAP_LE = b"\x00\x01\x00\x00"
_HEAD = struct.Struct("<iII")
_U64 = struct.Struct("<Q")
_SCALARS = {"uint8": ("B", 1), "bool": ("?", 1), "float64": ("d", 8), "uint64": ("Q", 8)}
_ARRAYS = {"float64[]": (np.float64, 8), "uint8[]": (np.uint8, 1)}


def _parse_msg(text: str) -> list[tuple[str, str]]:
    fields = []
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        typ, rest = line.split(None, 1)
        if "=" in rest:  # a constant
            continue
        fields.append((typ, rest.split()[0]))
    return fields


class Layout:
    """The field list of one message type, with an encoder and a decoder."""

    def __init__(self, name: str, fields: list[tuple[str, str]]):
        if fields[:2] != [("std_msgs/Header", "header"), ("uint64", "k")]:
            raise ValueError(f"{name}: rths messages start with 'std_msgs/Header header' and 'uint64 k'")
        for typ, fname in fields[2:]:
            if typ not in _SCALARS and typ not in _ARRAYS and typ != "string":
                raise ValueError(f"{name}.{fname}: type {typ} is not supported by the codec")
        self.name = name
        self.fields = fields[2:]
        self.field_names = tuple(f for _, f in self.fields)
        self._array_items = [(t, f) for t, f in self.fields if t in _ARRAYS]
        self._array_fields = tuple(f for _, f in self._array_items)
        self._plannable = all(t in _ARRAYS or t in _SCALARS for t, _ in self.fields)
        self._plans: dict = {}

    def encode(self, stamp_ns: int, k: int, frame_id: str = "", **values) -> bytes:
        """CDR bytes of one message; missing array fields are empty, missing scalars zero.

        The byte layout depends only on the lengths of the variable fields, so it is planned once
        per combination of lengths (the hot path: a zeroed buffer, a few ``pack_into`` and slice
        copies) and the general path below serves strings and first encounters alike."""
        if not frame_id and self._plannable:
            key = tuple(0 if values.get(f) is None else len(values[f]) for f in self._array_fields)
            plan = self._plans.get(key)
            if plan is None:
                plan = self._plans[key] = self._plan(key)
            template, k_off, arrays, scalars = plan
            buf = bytearray(template)  # encapsulation, counts and padding already in place
            _HEAD.pack_into(buf, 4, stamp_ns // 1_000_000_000, stamp_ns % 1_000_000_000, 1)
            _U64.pack_into(buf, k_off, int(k))
            for f, off, nb, dtype in arrays:
                if nb:
                    buf[off : off + nb] = np.ascontiguousarray(values[f], dtype=dtype).tobytes()
            for f, st, off in scalars:
                v = values.get(f)
                st.pack_into(buf, off, 0 if v is None else v)
            return bytes(buf)
        return self._encode_general(stamp_ns, k, frame_id, **values)

    def _plan(self, lengths):
        """(template, offset of k, [(field, offset, nbytes, dtype)], [(field, struct, offset)]).

        Offsets are absolute (the 4-byte encapsulation header included); the template is the
        general encoder's output for zero-filled fields of these lengths, checked against the plan."""
        probe = {f: np.zeros(n, dtype=_ARRAYS[t][0]) for (t, f), n in zip(self._array_items, lengths)}
        template = self._encode_general(0, 0, "", **probe)
        body = 12 + 1  # sec, nsec, frame_id length, then the empty frame_id's NUL
        body = (body + 7) & ~7
        k_off = 4 + body
        body += 8
        arrays, scalars = [], []
        n_of = dict(zip(self._array_fields, lengths))
        for typ, fname in self.fields:
            if typ in _ARRAYS:
                dtype, size = _ARRAYS[typ]
                n = n_of[fname]
                body = ((body + 3) & ~3) + 4
                if n:
                    body = (body + size - 1) & ~(size - 1)
                arrays.append((fname, 4 + body, n * size, dtype))
                body += n * size
            else:
                code, size = _SCALARS[typ]
                body = (body + size - 1) & ~(size - 1)
                scalars.append((fname, struct.Struct("<" + code), 4 + body))
                body += size
        if 4 + body != len(template):
            raise AssertionError(f"{self.name}: planned {4 + body} bytes, the general encoder wrote {len(template)}")
        return template, k_off, arrays, scalars

    def _encode_general(self, stamp_ns: int, k: int, frame_id: str = "", **values) -> bytes:
        out = bytearray(_ENCAP_LE)
        fid = frame_id.encode() + b"\x00"
        out += struct.pack("<iII", stamp_ns // 1_000_000_000, stamp_ns % 1_000_000_000, len(fid))
        out += fid
        _pad(out, 8)
        out += struct.pack("<Q", int(k))
        for typ, fname in self.fields:
            v = values.get(fname)
            if typ in _ARRAYS:
                dtype, size = _ARRAYS[typ]
                a = np.ascontiguousarray(np.zeros(0) if v is None else v, dtype=dtype)
                _pad(out, 4)
                out += struct.pack("<I", a.shape[0])
                if a.shape[0]:
                    _pad(out, size)
                    out += a.tobytes()
            elif typ == "string":
                b = ("" if v is None else str(v)).encode() + b"\x00"
                _pad(out, 4)
                out += struct.pack("<I", len(b))
                out += b
            else:
                code, size = _SCALARS[typ]
                _pad(out, size)
                out += struct.pack("<" + code, 0 if v is None else v)
        return bytes(out)

    def decode(self, raw) -> dict:
        """Fields of one message: ``stamp_ns``, ``k``, ``frame_id`` and the message's fields.

        Arrays are read-only numpy views into ``raw`` (copy them to keep them past ``raw``)."""
        b = memoryview(raw)
        if bytes(b[:2]) != b"\x00\x01":
            raise ValueError(f"{self.name}: only little-endian CDR is supported")
        sec, nsec, slen = struct.unpack_from("<iII", b, 4)
        off = 12 + slen
        out = {"stamp_ns": sec * 1_000_000_000 + nsec, "frame_id": bytes(b[16 : 16 + slen - 1]).decode()}
        off = (off + 7) & ~7
        (out["k"],) = struct.unpack_from("<Q", b, 4 + off)
        off += 8
        for typ, fname in self.fields:
            if typ in _ARRAYS:
                dtype, size = _ARRAYS[typ]
                off = (off + 3) & ~3
                (n,) = struct.unpack_from("<I", b, 4 + off)
                off += 4
                if n:
                    off = (off + size - 1) & ~(size - 1)
                out[fname] = np.frombuffer(b, dtype=dtype, count=n, offset=4 + off)
                off += n * size
            elif typ == "string":
                off = (off + 3) & ~3
                (n,) = struct.unpack_from("<I", b, 4 + off)
                out[fname] = bytes(b[4 + off + 4 : 4 + off + 4 + n - 1]).decode()
                off += 4 + n
            else:
                code, size = _SCALARS[typ]
                off = (off + size - 1) & ~(size - 1)
                (out[fname],) = struct.unpack_from("<" + code, b, 4 + off)
                off += size
        return out


def _pad(buf: bytearray, align: int) -> None:
    body = len(buf) - 4
    rem = body % align
    if rem:
        buf += b"\x00" * (align - rem)


_LAYOUTS: dict[str, Layout] = {}


def layout(name: str) -> Layout:
    """The codec of ``rths_interfaces/msg/<name>`` (cached)."""
    lay = _LAYOUTS.get(name)
    if lay is None:
        if name not in MESSAGES:
            raise KeyError(f"{name}: not an rths message (known: {', '.join(MESSAGES)})")
        lay = _LAYOUTS[name] = Layout(name, _parse_msg((msg_dir() / f"{name}.msg").read_text()))
    return lay
