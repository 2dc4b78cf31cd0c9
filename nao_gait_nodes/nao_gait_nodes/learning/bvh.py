"""BVH motion capture in and out. ROS-free.

Reading goes through the maintained ``bvhio`` library (PyPI, pinned in requirements/base.txt):
:func:`read_points` loads the hierarchy, poses it frame by frame and returns the world positions
of the joints the mapping needs, as the Kinect-style point dict of :mod:`.skeleton`. No BVH text is
parsed here.

Writing (:func:`write_demo`) emits the generator's skeleton as a small BVH (HIERARCHY with the
human segment lengths in cm as offsets, MOTION with one frame per sample): root ``Hips`` with
position + ZXY rotation channels, legs ``{Left,Right}UpLeg -> Leg -> Foot -> Toe``, trunk
``Spine -> Neck`` and ``{Left,Right}Shoulder``. Joint rotations are the NAO-parameterised leg
angles composed into one rotation per BVH joint (hip: R_hyp·Rx·Ry, knee: Ry, ankle: Ry·Rx),
written as intrinsic Z-X-Y Euler angles in degrees (scipy). Axes as the rest of the package:
x forward, y left, z up.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Dict, Optional, Tuple

import numpy as np
from scipy.spatial.transform import Rotation

from .skeleton import learning_config

CM = 100.0
_HYP = {"l": np.array([0.0, 1.0, -1.0]) / math.sqrt(2.0), "r": np.array([0.0, 1.0, 1.0]) / math.sqrt(2.0)}
#: BVH joint -> Kinect-style point name
JOINT_POINTS = {"Hips": "spine_base", "Neck": "spine_shoulder",
                "LeftUpLeg": "hip_l", "LeftLeg": "knee_l", "LeftFoot": "ankle_l", "LeftToe": "foot_l",
                "RightUpLeg": "hip_r", "RightLeg": "knee_r", "RightFoot": "ankle_r", "RightToe": "foot_r",
                "LeftShoulder": "shoulder_l", "RightShoulder": "shoulder_r"}


def _euler_zxy_deg(R: np.ndarray) -> np.ndarray:
    return Rotation.from_matrix(R).as_euler("ZXY", degrees=True)


def write_demo(path, t: np.ndarray, q: np.ndarray, pelvis: np.ndarray, config: Optional[dict] = None) -> Path:
    """Write the skeleton posed by leg angles ``q`` (n, 12) with the pelvis at ``pelvis`` (n, 3) [m]
    every ``t[1] − t[0]`` seconds as a BVH file."""
    sk = learning_config(config)["skeleton"]
    q = np.asarray(q, float)
    pelvis = np.asarray(pelvis, float)
    dt = float(t[1] - t[0])
    o = lambda *v: " ".join(f"{x * CM:.4f}" for x in v)
    rot = "CHANNELS 3 Zrotation Xrotation Yrotation"
    lines = ["HIERARCHY", "ROOT Hips", "{", "  OFFSET 0.0 0.0 0.0",
             "  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"]
    for side, sign in (("Left", 1.0), ("Right", -1.0)):
        lines += [f"  JOINT {side}UpLeg", "  {", f"    OFFSET {o(0.0, sign * sk['hip_offset_y_m'], -sk['hip_offset_z_m'])}",
                  f"    {rot}", f"    JOINT {side}Leg", "    {", f"      OFFSET {o(0.0, 0.0, -sk['thigh_m'])}",
                  f"      {rot}", f"      JOINT {side}Foot", "      {", f"        OFFSET {o(0.0, 0.0, -sk['shank_m'])}",
                  f"        {rot}", f"        JOINT {side}Toe", "        {",
                  f"          OFFSET {o(sk['foot_length_m'], 0.0, -sk['ankle_height_m'])}", f"          {rot}",
                  "          End Site", "          {", "            OFFSET 0.0 0.0 0.0", "          }",
                  "        }", "      }", "    }", "  }"]
    lines += ["  JOINT Spine", "  {", "    OFFSET 0.0 0.0 0.0", f"    {rot}", "    JOINT Neck", "    {",
              f"      OFFSET {o(0.0, 0.0, sk['spine_m'])}", f"      {rot}"]
    for side, sign in (("Left", 1.0), ("Right", -1.0)):
        lines += [f"      JOINT {side}Shoulder", "      {", f"        OFFSET {o(0.0, sign * sk['shoulder_half_width_m'], 0.0)}",
                  f"        {rot}", "        End Site", "        {", "          OFFSET 0.0 0.0 0.0", "        }", "      }"]
    lines += ["    }", "  }", "}", "MOTION", f"Frames: {len(q)}", f"Frame Time: {dt:.6f}"]
    zero = "0.000000 0.000000 0.000000"
    for i in range(len(q)):
        vals = [" ".join(f"{x * CM:.6f}" for x in pelvis[i]), zero]
        for s, off in (("l", 0), ("r", 6)):
            q0, q1, q2, q3, q4, q5 = q[i, off:off + 6]
            hip = Rotation.from_rotvec(_HYP[s] * q0).as_matrix() @ Rotation.from_euler("XY", [q1, q2]).as_matrix()
            vals += [" ".join(f"{x:.6f}" for x in _euler_zxy_deg(hip)),
                     " ".join(f"{x:.6f}" for x in _euler_zxy_deg(Rotation.from_euler("Y", q3).as_matrix())),
                     " ".join(f"{x:.6f}" for x in _euler_zxy_deg(Rotation.from_euler("YX", [q4, q5]).as_matrix())),
                     zero]
        vals += [zero, zero, zero, zero]            # Spine, Neck, shoulders
        lines.append(" ".join(vals))
    path = Path(path)
    path.write_text("\n".join(lines) + "\n")
    return path


def read_points(path) -> Tuple[np.ndarray, Dict[str, np.ndarray]]:
    """Read a BVH with ``bvhio`` and return (t [s], {point: (n, 3) world position [m]}) for the
    joints in :data:`JOINT_POINTS` (units: the file's, taken as cm). Raises ValueError for a file
    bvhio cannot read or that lacks a needed joint."""
    import bvhio
    try:
        root = bvhio.readAsHierarchy(str(path))
        frame_time = bvhio.readAsBvh(str(path), loadKeyFrames=False).FrameTime
    except Exception as e:                      # bvhio raises plain exceptions on malformed files
        raise ValueError(f"{path}: not a readable BVH file ({type(e).__name__}: {e})") from None
    joints = {j.Name: j for j, _, _ in root.layout()}
    missing = [n for n in JOINT_POINTS if n not in joints]
    if missing:
        raise ValueError(f"{path}: BVH lacks joints {missing}")
    n = len(root.Keyframes) if root.Keyframes else 0
    out = {p: np.zeros((n, 3)) for p in JOINT_POINTS.values()}
    for f in range(n):
        root.loadPose(f)
        for name, p in JOINT_POINTS.items():
            v = joints[name].PositionWorld
            out[p][f] = (v.x / CM, v.y / CM, v.z / CM)
    return np.arange(n) * float(frame_time), out
