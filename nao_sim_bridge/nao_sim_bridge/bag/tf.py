"""/tf for bags and live graphs, computed from the robot's own streams (ROS-free).

``tf2_msgs`` is not on PyPI, so in the venv no node can publish a TFMessage. The recorder
derives it instead: every sample that has both the joint positions (``/joint_states_20ms``)
and the torso pose (``/ground_truth/odom``, 5 ms, so every 20 ms sample has one) becomes one
TFMessage — ``world -> base_link`` from the pose and every URDF joint from the joint positions
(:class:`nao_sim_bridge.tf_tree.UrdfTree`, what robot_state_publisher computes) — written to
``/tf`` with the schema text of tf2_msgs/msg/TFMessage (``bag/msg``). rosbags' Jazzy typestore
and Foxglove read it (tested). Fixed joints are in every message too, so a bag opened at any
point shows the whole robot.

The encoder writes the message as the CDR that rmw_fastrtps produces (little-endian
encapsulation, 8-byte aligned float64, zeroed padding); the test reads the element type
geometry_msgs/TransformStamped back with rclpy and the whole message with rosbags.
"""
from __future__ import annotations

import struct
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from ..tf_tree import Transform, UrdfTree

TF_TOPIC = "/tf"
TF_TYPE = "tf2_msgs/msg/TFMessage"
WORLD_FRAME = "world"
#: The streams a derived /tf sample is made of.
JOINTS_TOPIC = "/joint_states_20ms"
POSE_TOPIC = "/ground_truth/odom"


class _Cdr:
    """Little-endian CDR (XCDR1, as rmw_fastrtps writes ROS 2 messages)."""

    def __init__(self):
        self.buf = bytearray(b"\x00\x01\x00\x00")     # encapsulation: CDR_LE

    def _align(self, n: int) -> None:
        pad = (-(len(self.buf) - 4)) % n
        self.buf += b"\x00" * pad

    def u32(self, v: int) -> None:
        self._align(4)
        self.buf += struct.pack("<I", v)

    def i32(self, v: int) -> None:
        self._align(4)
        self.buf += struct.pack("<i", v)

    def string(self, s: str) -> None:
        b = s.encode("utf-8") + b"\x00"
        self.u32(len(b))
        self.buf += b

    def f64s(self, vals: Sequence[float]) -> None:
        self._align(8)
        self.buf += struct.pack(f"<{len(vals)}d", *vals)


def encode_transform_stamped(c: _Cdr, sec: int, nanosec: int, parent: str, child: str,
                             xyz: Sequence[float], quat_wxyz: Sequence[float]) -> None:
    c.i32(sec)
    c.u32(nanosec)
    c.string(parent)
    c.string(child)
    c.f64s([float(v) for v in xyz])
    w, x, y, z = (float(v) for v in quat_wxyz)
    c.f64s([x, y, z, w])                               # geometry_msgs/Quaternion: x, y, z, w


def encode_tf_message(stamp_ns: int, transforms: Sequence[Transform]) -> bytes:
    """Serialized tf2_msgs/msg/TFMessage with every transform stamped ``stamp_ns``."""
    sec, nanosec = divmod(int(stamp_ns), 1_000_000_000)
    c = _Cdr()
    c.u32(len(transforms))
    for parent, child, xyz, quat in transforms:
        encode_transform_stamped(c, sec, nanosec, parent, child, xyz, quat)
    return bytes(c.buf)


def robot_transforms(tree: UrdfTree, joint_positions: Dict[str, float], base_xyz: Sequence[float],
                     base_quat_wxyz: Sequence[float]) -> List[Transform]:
    """world -> base_link (the torso pose: base_link is the torso frame) and every URDF joint."""
    return [(WORLD_FRAME, tree.root, np.asarray(base_xyz, float), np.asarray(base_quat_wxyz, float))] \
        + tree.transforms(joint_positions)


class TfFromStates:
    """Pairs joint states and torso poses by stamp; each complete pair gives one TFMessage.

    Fed with deserialized messages (sensor_msgs/JointState, nav_msgs/Odometry);
    :meth:`add` returns ``(stamp_ns, serialized TFMessage)`` when a pair completes, else None.
    Unpaired samples are kept for the last ``keep`` stamps of each stream: the recorder takes
    topics in bursts, so one stream may run seconds ahead of the other (measured: with the
    0.5 ms streams recorded too, 64 kept poses lost 35 of 101 pairs; 2000 = 10 s of 5 ms
    poses, a few hundred kB, lost none).
    """

    def __init__(self, tree: UrdfTree, keep: int = 2000):
        self.tree = tree
        self.keep = keep
        self._joints: Dict[int, Dict[str, float]] = {}
        self._poses: Dict[int, Tuple[Tuple[float, ...], Tuple[float, ...]]] = {}
        self.count = 0

    @staticmethod
    def _ns(stamp) -> int:
        return stamp.sec * 1_000_000_000 + stamp.nanosec

    def add(self, topic: str, msg) -> Optional[Tuple[int, bytes]]:
        ns = self._ns(msg.header.stamp)
        if topic == JOINTS_TOPIC:
            self._joints[ns] = dict(zip(msg.name, msg.position))
        elif topic == POSE_TOPIC:
            p, o = msg.pose.pose.position, msg.pose.pose.orientation
            self._poses[ns] = ((p.x, p.y, p.z), (o.w, o.x, o.y, o.z))
        else:
            return None
        for d in (self._joints, self._poses):
            while len(d) > self.keep:
                del d[min(d)]
        if ns in self._joints and ns in self._poses:
            q = self._joints.pop(ns)
            xyz, quat = self._poses.pop(ns)
            self.count += 1
            return ns, encode_tf_message(ns, robot_transforms(self.tree, q, xyz, quat))
        return None
