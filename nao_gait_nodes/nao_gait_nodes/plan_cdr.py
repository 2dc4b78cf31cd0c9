"""The ``/gait/plan`` message serialized without building it: the gait node's publish path (issue 11).

``trajectory_codec.plan_to_msg`` builds a ``MultiDOFJointTrajectory`` of Python message objects
(7 transforms and 7 twists per point) and rclpy then serializes it: about 3 + 2 ms per plan of 44
points here, every 20 ms of sim time. :func:`plan_to_cdr` writes the same bytes directly: a
template per point count is made once from a real ``plan_to_msg`` message whose every float64
field is set to a distinct marker (the marker's position in the serialized bytes is the field's
offset, as in ``nao_sim_bridge.cdr_template``); each plan then fills all float64 fields with one
vectorized write and the time stamps with ``struct``. The values are computed by the same
expressions as ``trajectory_codec._point`` / ``_tf`` (scalar ``math``, so bit for bit the same
floats), and ``publish(bytes)`` puts on the wire what ``publish(msg)`` put there
(tests/test_plan_cdr.py compares against ``plan_to_msg`` + the CDR template's wire form).
"""
from __future__ import annotations

import math
import struct
from typing import Dict

import numpy as np
from rclpy.serialization import serialize_message

from nao_sim_bridge.cdr_template import _data_bytes
from nao_sim_bridge.contract import PLAN_FRAMES

from . import trajectory_codec as tc
from .gait_api import Plan

_NF = len(PLAN_FRAMES)
_I = {name: i for i, name in enumerate(PLAN_FRAMES)}
#: float64 values per point: per transform translation (x, y, z) and rotation (w, x, y, z),
#: per twist linear (x, y, z) and angular (x, y, z)
_PER_POINT = _NF * 7 + _NF * 6
_STAMP_MARK = (0x1A2B3C4D, 0x0F1E2D3C)


def _marker(k: int) -> float:
    """The k-th marker: a large finite float64 with mantissa k (distinct, far from real values)."""
    return struct.unpack("<d", struct.pack("<Q", 0x7FE0_0000_0000_0000 + k))[0]


class _Template:
    """Wire bytes of a plan message with ``n`` points and where each number goes."""

    def __init__(self, n: int):
        z = np.zeros((n, 4))
        plan = Plan(t_s=np.arange(n) * 0.01, com=z[:, :3], zmp=z[:, :2], dcm=z[:, :2], l_sole=z, r_sole=z,
                    support=np.zeros(n), torso_pitch=np.zeros(n))
        msg = tc.plan_to_msg(plan, 0.0)
        k = 0
        msg.header.stamp.sec, msg.header.stamp.nanosec = _STAMP_MARK
        for i, p in enumerate(msg.points):
            p.time_from_start.sec, p.time_from_start.nanosec = 0x1A000000 + i, 0x0E000000 + i
            for tf in p.transforms:
                for v in (tf.translation, tf.rotation):
                    for a in (("w", "x", "y", "z") if v is tf.rotation else ("x", "y", "z")):
                        setattr(v, a, _marker(k))
                        k += 1
            for tw in p.velocities:
                for v in (tw.linear, tw.angular):
                    for a in ("x", "y", "z"):
                        setattr(v, a, _marker(k))
                        k += 1
        blob = serialize_message(msg)
        if blob[:2] != b"\x00\x01":
            raise ValueError("plan_cdr: expected little-endian CDR (encapsulation 0x0001)")
        # every float64 sits at an 8-aligned offset of the data after the 4-byte encapsulation
        words = np.frombuffer(blob, dtype="<u8", offset=4, count=(len(blob) - 4) // 8)
        where: Dict[int, int] = {}
        for j, w in enumerate(words.tolist()):
            where.setdefault(w, j)
        bits = [struct.unpack("<Q", struct.pack("<d", _marker(j)))[0] for j in range(k)]
        if any(b not in where for b in bits):
            raise ValueError("plan_cdr: a float64 field of the plan layout was not found")
        self.index = np.array([where[b] for b in bits], dtype=np.intp)
        self.stamp_off = _find_stamp(blob, struct.pack("<iI", *_STAMP_MARK))
        self.dur_off = [_find_stamp(blob, struct.pack("<iI", 0x1A000000 + i, 0x0E000000 + i)) for i in range(n)]
        buf = bytearray(blob)
        mask = _data_bytes(msg)
        buf[2:4] = b"\x00\x00"                     # as the CDR templates: what Fast DDS puts on the wire
        for i, used in enumerate(mask):
            if not used:
                buf[4 + i] = 0
        del buf[4 + len(mask):]
        self.buf = buf
        self.f64 = np.frombuffer(self.buf, dtype="<f8", offset=4, count=(len(self.buf) - 4) // 8)
        self.values = np.zeros((n, _PER_POINT))


def _find_stamp(blob: bytes, pattern: bytes) -> int:
    i = blob.find(pattern)
    if i < 0 or blob.find(pattern, i + 1) >= 0:
        raise ValueError("plan_cdr: cannot locate a time stamp uniquely in the serialized plan")
    return i


_TEMPLATES: Dict[int, _Template] = {}


def _quat(yaw: float, pitch: float):
    """(w, x, y, z) of Rz(yaw) Ry(pitch): trajectory_codec._tf's expressions."""
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    return cy * cp, -sy * sp, cy * sp, sy * cp


_Q0 = _quat(0.0, 0.0)


def plan_to_cdr(plan: Plan, answered_t_s: float) -> bytes:
    """The wire bytes of ``trajectory_codec.plan_to_msg(plan, answered_t_s)``."""
    n = len(plan.t_s)
    t = _TEMPLATES.get(n)
    if t is None:
        t = _TEMPLATES[n] = _Template(n)
    com_vel = plan.com_vel if plan.com_vel is not None else np.full((n, 3), np.nan)
    zmp_ref = plan.zmp_ref if plan.zmp_ref is not None else np.full((n, 2), np.nan)
    ankle = plan.ankle_offset if plan.ankle_offset is not None else np.full((n, 2), np.nan)
    flight = plan.flight if plan.flight is not None else np.zeros(n)
    V = t.values
    V[:] = 0.0
    ts = plan.t_s.tolist()
    com, zmp, dcm = plan.com.tolist(), plan.zmp.tolist(), plan.dcm.tolist()
    ls, rs, sup, pitch = plan.l_sole.tolist(), plan.r_sole.tolist(), plan.support.tolist(), plan.torso_pitch.tolist()
    cv, zr, an, fl = com_vel.tolist(), zmp_ref.tolist(), ankle.tolist(), flight.tolist()
    buf = t.buf
    for i in range(n):
        row = V[i]
        # transforms: translation (x, y, z), rotation (w, x, y, z), in PLAN_FRAMES order
        tfs = ((com[i][0], com[i][1], com[i][2]) + _quat(0.0, pitch[i]),
               (zmp[i][0], zmp[i][1], 0.0) + _Q0,
               (zr[i][0], zr[i][1], 0.0) + _Q0,
               (dcm[i][0], dcm[i][1], 0.0) + _Q0,
               (ls[i][0], ls[i][1], ls[i][2]) + _quat(ls[i][3], 0.0),
               (rs[i][0], rs[i][1], rs[i][2]) + _quat(rs[i][3], 0.0),
               (sup[i], ls[i][3], rs[i][3]) + _Q0)
        row[:_NF * 7] = [x for tf in tfs for x in tf]
        o = _NF * 7
        c = o + 6 * _I["com"]
        row[c:c + 3] = cv[i]
        ph = o + 6 * _I["phase"]
        row[ph:ph + 5] = (pitch[i], ts[i], fl[i], an[i][0], an[i][1])
        d = tc._duration(ts[i] - answered_t_s)
        struct.pack_into("<iI", buf, t.dur_off[i], d.sec, d.nanosec)
    st = tc.time_msg(answered_t_s)
    struct.pack_into("<iI", buf, t.stamp_off, st.sec, st.nanosec)
    t.f64[t.index] = V.ravel()
    return bytes(buf)
