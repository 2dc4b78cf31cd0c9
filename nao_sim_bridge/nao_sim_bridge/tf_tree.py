"""Forward kinematics of a URDF for /tf (ROS-free): what robot_state_publisher computes.

robot_state_publisher is not on PyPI and needs tf2_msgs, which is not either; this small
reader of the URDF's ``<joint>`` elements (fixed, revolute, continuous, mimic; origins with
xyz and rpy) gives the same parent -> child transforms, so the bridge can publish /tf where
tf2_msgs exists and the recorder can write /tf into every bag (nao_sim_bridge/bag/tf.py).

    tree = UrdfTree.from_file(MODEL_URDF)
    tree.transforms({"HeadYaw": 0.1, ...})   # [(parent, child, xyz, quat_wxyz)] in joint order
"""
from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np

Transform = Tuple[str, str, np.ndarray, np.ndarray]   # parent, child, xyz [m], quaternion (w, x, y, z)


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of quaternions (w, x, y, z)."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return np.array([aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw])


def quat_axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    s = np.sin(0.5 * angle)
    return np.array([np.cos(0.5 * angle), *(axis * s)])


def quat_rpy(r: float, p: float, y: float) -> np.ndarray:
    """URDF rpy (fixed axes x, then y, then z) as a quaternion: q = qz(y) qy(p) qx(r)."""
    return quat_mul(quat_mul(quat_axis_angle(np.array([0.0, 0, 1]), y),
                             quat_axis_angle(np.array([0.0, 1, 0]), p)),
                    quat_axis_angle(np.array([1.0, 0, 0]), r))


def quat_rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    w, x, y, z = q
    R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                  [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                  [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
    return R @ v


@dataclass(frozen=True)
class UrdfJoint:
    name: str
    kind: str               # fixed | revolute | continuous
    parent: str
    child: str
    xyz: np.ndarray
    quat: np.ndarray        # origin rotation (w, x, y, z)
    axis: np.ndarray
    mimic: Optional[Tuple[str, float, float]] = None   # (joint, multiplier, offset)


class UrdfTree:
    def __init__(self, joints: Sequence[UrdfJoint], root: str):
        self.joints = list(joints)
        self.root = root

    @classmethod
    def from_string(cls, text: str) -> "UrdfTree":
        robot = ET.fromstring(text)
        joints = []
        for j in robot.findall("joint"):
            kind = j.get("type")
            if kind not in ("fixed", "revolute", "continuous"):
                raise ValueError(f"URDF joint {j.get('name')}: type {kind!r} not supported here")
            o = j.find("origin")
            xyz = np.array([float(v) for v in (o.get("xyz", "0 0 0") if o is not None else "0 0 0").split()])
            rpy = [float(v) for v in (o.get("rpy", "0 0 0") if o is not None else "0 0 0").split()]
            ax = j.find("axis")
            axis = np.array([float(v) for v in (ax.get("xyz") if ax is not None else "1 0 0").split()])
            m = j.find("mimic")
            mimic = (m.get("joint"), float(m.get("multiplier", 1)), float(m.get("offset", 0))) \
                if m is not None else None
            joints.append(UrdfJoint(j.get("name"), kind, j.find("parent").get("link"),
                                    j.find("child").get("link"), xyz, quat_rpy(*rpy),
                                    axis / np.linalg.norm(axis), mimic))
        children = {j.child for j in joints}
        roots = [ln.get("name") for ln in robot.findall("link") if ln.get("name") not in children]
        if len(roots) != 1:
            raise ValueError(f"URDF must have one root link, found {roots}")
        return cls(joints, roots[0])

    @classmethod
    def from_file(cls, path: str | Path) -> "UrdfTree":
        return cls.from_string(Path(path).read_text(encoding="utf-8"))

    @property
    def links(self) -> List[str]:
        return [self.root] + [j.child for j in self.joints]

    def joint_position(self, j: UrdfJoint, q: Mapping[str, float]) -> float:
        if j.mimic is not None:
            name, mult, off = j.mimic
            return mult * float(q.get(name, 0.0)) + off
        return float(q.get(j.name, 0.0))

    def transforms(self, q: Mapping[str, float]) -> List[Transform]:
        """parent -> child transform of every joint at joint positions ``q`` [rad] (missing = 0)."""
        out = []
        for j in self.joints:
            rot = j.quat
            if j.kind != "fixed":
                rot = quat_mul(j.quat, quat_axis_angle(j.axis, self.joint_position(j, q)))
            out.append((j.parent, j.child, j.xyz, rot))
        return out

    def link_poses(self, q: Mapping[str, float], root_xyz=(0.0, 0.0, 0.0),
                   root_quat=(1.0, 0.0, 0.0, 0.0)) -> Dict[str, Tuple[np.ndarray, np.ndarray]]:
        """World pose (xyz, quat wxyz) of every link, the root placed at ``root_xyz``/``root_quat``."""
        poses = {self.root: (np.asarray(root_xyz, float), np.asarray(root_quat, float))}
        for parent, child, xyz, rot in self.transforms(q):   # joints are listed parent-first
            p_xyz, p_q = poses[parent]
            poses[child] = (p_xyz + quat_rotate(p_q, xyz), quat_mul(p_q, rot))
        return poses
