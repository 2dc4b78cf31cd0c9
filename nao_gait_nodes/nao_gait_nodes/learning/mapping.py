"""3D skeleton points -> NAO leg joint angles (thesis slide "Mapping from 3D points to joint
angles"). ROS-free.

The thesis: direction vectors between tracked points, e.g. v_knee2ankle = p_ankle − p_knee, and
angles by the Euclidean dot product cos θ = v1·v2 / (|v1| |v2|). Here every NAO leg joint is a
dot product of a segment direction with an axis of the frame before it:

* pelvis frame P = [e_x e_y e_z]: e_y = unit(hip_l − hip_r), e_z = the spine (spine_base ->
  spine_shoulder) made orthogonal to e_y, e_x = e_y × e_z. Everything below is expressed in P.
* KneePitch q3: cos q3 = d·s / (|d||s|) with d = hip→knee, s = knee→ankle (the thesis formula;
  q3 ≥ 0, the knee only flexes). The knee axis a = unit(d × s).
* HipYawPitch q0 (axis n = (0, 1, ∓1)/√2): the yaw of the knee axis about n. Its condition, that
  R_hyp(q0)ᵀ a has no x component, reads with the dot products (a·e_x) cos q0 = ((n × a)·e_x) sin q0
  (n·e_x = 0), so q0 = atan2(a·e_x, (n × a)·e_x) on the branch |q0| ≤ π/2. The NAO has one motor for both legs (LHipYawPitch
  = RHipYawPitch): the shared value is the mean of the two legs' (ASSUMPTION: no priority side).
* HipRoll q1, HipPitch q2: d' = R_hyp(q0)ᵀ d/|d| = Rx(q1) Ry(q2) (0, 0, −1), so
  q1 = atan2(d'·e_y, −d'·e_z), q2 = atan2(−d'·e_x, √((d'·e_y)² + (d'·e_z)²)).
* AnklePitch q4, AnkleRoll q5: the foot vector f = ankle→foot (toe) in the shank frame
  S = R_hyp Rx(q1) Ry(q2 + q3): Sᵀ f = Ry(q4) Rx(q5) (L, 0, −h) with the subject's foot length L
  and ankle height h (ASSUMPTION: known for the subject, config skeleton; a Kinect has no second
  foot point), so sin q5 = (Sᵀf)_y / h and q4 is the angle between (Sᵀf)_{x,z} and (L, −h cos q5).

Then the angles are filtered (zero-phase Butterworth), resampled to the tiers' step (5 ms), and
clipped to the NAO's joint ranges read from the model's parameter file (nao_v6_params.yaml, the
single source the MuJoCo model is built from). Scaling to the NAO: joint angles carry over between
bodies unchanged; the NAO's step lengths follow from its own leg lengths when the angles are
played through its kinematics (:mod:`.gait`).
"""
from __future__ import annotations

import math
from typing import Dict, Optional, Tuple

import numpy as np
import yaml
from scipy.interpolate import CubicSpline
from scipy.signal import butter, filtfilt

from .skeleton import LEG_JOINTS, learning_config

_N = {"l": np.array([0.0, 1.0, -1.0]) / math.sqrt(2.0), "r": np.array([0.0, 1.0, 1.0]) / math.sqrt(2.0)}


def joint_limits(names=LEG_JOINTS) -> np.ndarray:
    """(len(names), 2) joint ranges [rad] from nao_sim_bridge's model parameters (one source)."""
    from nao_sim_bridge.model import PARAMS_YAML
    with open(PARAMS_YAML) as f:
        joints = yaml.safe_load(f)["joints"]
    return np.array([joints[n]["range"] for n in names], dtype=float)


def _unit(v):
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(n > 0, n, np.nan)


def _rodrigues(n, ang, v):
    """Rotate vectors v (m, 3) about unit axis n by angles ang (m,)."""
    c, s = np.cos(ang)[:, None], np.sin(ang)[:, None]
    return v * c + np.cross(n, v) * s + n * (v @ n)[:, None] * (1 - c)


def pelvis_frame(pts: Dict[str, np.ndarray]) -> np.ndarray:
    """(m, 3, 3) rotation pelvis -> world, columns e_x, e_y, e_z (see the module docstring)."""
    ey = _unit(pts["hip_l"] - pts["hip_r"])
    up = pts["spine_shoulder"] - pts["spine_base"]
    ez = _unit(up - np.sum(up * ey, axis=1, keepdims=True) * ey)
    ex = np.cross(ey, ez)
    return np.stack([ex, ey, ez], axis=2)


def angles_from_points(pts: Dict[str, np.ndarray], config: Optional[dict] = None) -> np.ndarray:
    """Raw leg angles (m, 12) in :data:`LEG_JOINTS` order from one frame per row of points.
    Rows with a missing point are NaN. The HipYawPitch columns hold the shared (mean) value."""
    sk = learning_config(config)["skeleton"]
    L, h = float(sk["foot_length_m"]), float(sk["ankle_height_m"])
    P = pelvis_frame(pts)
    to_p = lambda v: np.einsum("mji,mj->mi", P, v)      # world -> pelvis frame (Pᵀ v)
    out = np.full((len(P), 12), np.nan)
    q0s = {}
    parts = {}
    for side in ("l", "r"):
        d = to_p(pts[f"knee_{side}"] - pts[f"hip_{side}"])
        s = to_p(pts[f"ankle_{side}"] - pts[f"knee_{side}"])
        f = to_p(pts[f"foot_{side}"] - pts[f"ankle_{side}"])
        cos3 = np.sum(d * s, axis=1) / (np.linalg.norm(d, axis=1) * np.linalg.norm(s, axis=1))
        q3 = np.arccos(np.clip(cos3, -1.0, 1.0))                         # thesis: cos θ = v1·v2/|v1||v2|
        a = _unit(np.cross(d, s))
        n = _N[side]
        q0 = np.arctan2(a[:, 0], np.cross(n, a)[:, 0])
        q0s[side] = np.where(q0 > math.pi / 2, q0 - math.pi, np.where(q0 < -math.pi / 2, q0 + math.pi, q0))  # branch near 0
        parts[side] = (d, f, q3)
    q0 = 0.5 * (q0s["l"] + q0s["r"])                                      # one motor, both legs
    for side, off in (("l", 0), ("r", 6)):
        d, f, q3 = parts[side]
        n = _N[side]
        dp = _rodrigues(n, -q0, _unit(d))                                 # R_hyp(q0)ᵀ d
        q1 = np.arctan2(dp[:, 1], -dp[:, 2])
        q2 = np.arctan2(-dp[:, 0], np.hypot(dp[:, 1], dp[:, 2]))
        # shank frame S = R_hyp Rx(q1) Ry(q2 + q3); Sᵀ f = Ry(-(q2+q3)) Rx(-q1) R_hyp(q0)ᵀ f
        fp = _rodrigues(n, -q0, f)
        c1, s1 = np.cos(q1), np.sin(q1)
        fy = c1 * fp[:, 1] + s1 * fp[:, 2]
        fz = -s1 * fp[:, 1] + c1 * fp[:, 2]
        b = q2 + q3
        cb, sb = np.cos(b), np.sin(b)
        fx = cb * fp[:, 0] - sb * fz
        fz2 = sb * fp[:, 0] + cb * fz
        q5 = np.arcsin(np.clip(fy / h, -1.0, 1.0))
        # Ry(q4) (L, -h cos q5) = (fx, fz2): q4 = angle from (L, -h cos q5) to (fx, fz2) about y
        ang_f = np.arctan2(-fz2, fx)
        ang_0 = np.arctan2(h * np.cos(q5), L)
        q4 = ang_f - ang_0
        out[:, off:off + 6] = np.column_stack([q0, q1, q2, q3, q4, q5])
    return out


def _fill_gaps(t: np.ndarray, y: np.ndarray, max_gap: int) -> Tuple[np.ndarray, int]:
    """Linear interpolation over dropped frames (NaN rows); returns (filled, number filled)."""
    bad = ~np.all(np.isfinite(y), axis=1)
    if bad[0] or bad[-1]:
        raise ValueError("the first and last frames of a demonstration must be complete")
    run = 0
    for b in bad:
        run = run + 1 if b else 0
        if run > max_gap:
            raise ValueError(f"more than {max_gap} frames in a row are missing (tracking lost)")
    good = ~bad
    out = y.copy()
    for j in range(y.shape[1]):
        out[bad, j] = np.interp(t[bad], t[good], y[good, j])
    return out, int(bad.sum())


def map_demonstration(t: np.ndarray, pts: Dict[str, np.ndarray], config: Optional[dict] = None,
                      dt_s: Optional[float] = None) -> Tuple[np.ndarray, np.ndarray, dict]:
    """Points at the Kinect frames ``t`` -> NAO leg angles on a regular grid.

    Steps: :func:`angles_from_points`; dropped frames bridged (at most ``max_gap_frames`` in a row);
    zero-phase Butterworth low-pass (``lowpass_hz``, order ``lowpass_order``); cubic-spline
    resampling to ``resample_dt_s`` (or ``dt_s``); clipped to the NAO's joint ranges.
    Returns (t_grid, q (n, 12), info {dropped, clipped})."""
    m = learning_config(config)["mapping"]
    t = np.asarray(t, float)
    raw = angles_from_points(pts, config)
    q, dropped = _fill_gaps(t, raw, int(m["max_gap_frames"]))
    fs = 1.0 / float(np.median(np.diff(t)))
    if m["lowpass_hz"]:
        b, a = butter(int(m["lowpass_order"]), float(m["lowpass_hz"]) / (0.5 * fs))
        q = filtfilt(b, a, q, axis=0, padtype="even")   # even padding: the demos start and end at rest
    dt = float(dt_s or m["resample_dt_s"])
    grid = np.arange(t[0], t[-1] + 1e-9, dt)
    q = CubicSpline(t, q, axis=0)(grid)
    clipped = 0
    if m["clip_to_limits"]:
        lim = joint_limits()
        c = np.clip(q, lim[:, 0], lim[:, 1])
        clipped = int(np.sum(c != q))
        q = c
    return grid, q, {"dropped_frames": dropped, "clipped_samples": clipped}
