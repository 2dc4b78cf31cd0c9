"""Messages serialized once, refilled in place: the bridge's 0.5 ms publish path.

rclpy's ``publish(msg)`` converts the Python message to C and serializes it on every call
(10-25 µs here for a JointState); ``publish(bytes)`` hands already serialized CDR to the
middleware (about 1.4 µs). The bridge publishes the same few message layouts thousands of
times a second with only numbers changing, so each layout is serialized once by rclpy
(``rclpy.serialization.serialize_message``) and the byte offsets of its numeric fields are
found by writing distinct marker values and searching for them. The hot loop then writes new
numbers at those offsets and publishes the bytes. The result is byte for byte what rclpy
would have serialized for the same message (tests/test_cdr_template.py checks it), so the
bags and the subscribers see no difference.

Only fixed-size layouts qualify: the sequences (joint names and values) must keep their
length, the strings (frame ids, names) their content; both are set before :class:`CdrTemplate`
is built.
"""
from __future__ import annotations

import struct
from typing import Dict, Sequence, Tuple

import numpy as np
from rclpy.serialization import serialize_message

#: field path -> number of float64 values ("position" of a JointState: 26), or 0 for a
#: builtin_interfaces/Time stamp (int32 sec, uint32 nanosec)
FieldSpec = Dict[str, int]

_STAMP = 0


def _get(msg, path: str):
    obj = msg
    for part in path.split("."):
        obj = getattr(obj, part)
    return obj


def _set(msg, path: str, value) -> None:
    *head, last = path.split(".")
    obj = msg
    for part in head:
        obj = getattr(obj, part)
    setattr(obj, last, value)


_SIZES = {"double": 8, "int64": 8, "uint64": 8, "long double": 16, "float": 4, "int32": 4, "uint32": 4,
          "int16": 2, "uint16": 2, "int8": 1, "uint8": 1, "char": 1, "octet": 1, "boolean": 1}


def _data_bytes(msg) -> bytearray:
    """A mask of the serialized message: 1 where a byte belongs to a field, 0 for CDR alignment
    padding. (rclpy's ``serialize_message`` leaves padding bytes uninitialised; Fast DDS puts
    zeros on the wire, and the bags hold those, so the template zeroes them.)"""
    from rosidl_parser import definition as d
    mask = bytearray()

    def align(n):
        while len(mask) % n:
            mask.append(0)

    def put(n):
        align(n)
        mask.extend(b"\x01" * n)

    def walk(typ, value):
        if isinstance(typ, d.BasicType):
            put(_SIZES[typ.typename])
        elif isinstance(typ, d.AbstractString):
            put(4)
            mask.extend(b"\x01" * (len(value.encode("utf-8")) + 1))
        elif isinstance(typ, d.Array):
            for v in value:
                walk(typ.value_type, v)
        elif isinstance(typ, d.AbstractSequence):
            put(4)
            for v in value:
                walk(typ.value_type, v)
        elif isinstance(typ, d.NamespacedType):
            walk_fields(value)
        else:
            raise ValueError(f"cdr_template: unsupported field type {typ!r}")

    def walk_fields(value):
        cls = type(value)
        for name, t in zip(cls.get_fields_and_field_types(), cls.SLOT_TYPES):
            walk(t, getattr(value, name))

    walk_fields(msg)
    return mask


def _find_once(blob: bytes, pattern: bytes, what: str) -> int:
    i = blob.find(pattern)
    if i < 0 or blob.find(pattern, i + 1) >= 0:
        raise ValueError(f"cdr_template: cannot locate {what} uniquely in the serialized message")
    return i


class CdrTemplate:
    """One message layout, serialized; numeric fields written at fixed byte offsets.

    ``fields``: ``{"header.stamp": 0, "position": 26, "orientation.w": 1, ...}``: a path to a
    builtin_interfaces/Time (0), to a float64 sequence or array of that length, or to a
    float64 scalar (1). ``msg``: a message with every other field (names, frame ids) final.
    """

    def __init__(self, msg, fields: FieldSpec):
        self.msg_type = type(msg)
        self._offsets: Dict[str, Tuple[int, int]] = {}
        marker = 1.0e300            # distinct float64 markers, far from any real value
        stamp_marker = (0x1A2B3C4D, 0x0F1E2D3C)
        for path, n in fields.items():
            if n == _STAMP:
                st = _get(msg, path)
                st.sec, st.nanosec = stamp_marker
            elif n == 1:
                _set(msg, path, marker)
                marker *= 0.5
            else:
                vals = [marker * (0.5 ** i) for i in range(n)]
                marker *= 0.5 ** n
                _set(msg, path, vals)
        blob = serialize_message(msg)
        for path, n in fields.items():
            if n == _STAMP:
                off = _find_once(blob, struct.pack("<iI", *stamp_marker), path)
            else:
                first = _get(msg, path) if n == 1 else _get(msg, path)[0]
                off = _find_once(blob, struct.pack("<d", float(first)), path)
            self._offsets[path] = (off, n)
        if blob[:2] != b"\x00\x01":
            raise ValueError("cdr_template: expected little-endian CDR (encapsulation 0x0001)")
        self._buf = bytearray(blob)
        mask = _data_bytes(msg)
        if len(mask) + 4 > len(blob):
            raise ValueError("cdr_template: the message layout does not match its serialization")
        self._buf[2:4] = b"\x00\x00"                     # encapsulation options
        for i, used in enumerate(mask):
            if not used:
                self._buf[4 + i] = 0
        del self._buf[4 + len(mask):]                      # no trailing padding
        self._f64 = {path: np.frombuffer(self._buf, dtype="<f8", count=n, offset=off)
                     for path, (off, n) in self._offsets.items() if n != _STAMP}
        self._stamp_off = {path: off for path, (off, n) in self._offsets.items() if n == _STAMP}

    def set_stamp(self, sec: int, nanosec: int, path: str = "header.stamp") -> None:
        struct.pack_into("<iI", self._buf, self._stamp_off[path], sec, nanosec)

    def set(self, path: str, values) -> None:
        """Write a float64 field (scalar or sequence of its fixed length)."""
        self._f64[path][:] = values

    def set_floats(self, paths: Sequence[str], values: Sequence[float]) -> None:
        """Several scalar float64 fields at once."""
        f = self._f64
        for p, v in zip(paths, values):
            f[p][0] = v

    def bytes(self) -> bytes:
        """The serialized message as it stands (what ``publish`` takes)."""
        return bytes(self._buf)
