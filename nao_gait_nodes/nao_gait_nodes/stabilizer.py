"""Stabilizing controller (Honda paper §III), the 0.5 ms tier, ROS-free.

Implements ``nao_sim_bridge.controller.Controller`` (reset / set_reference / update). Every step:

1. **Inclination error** (§III-A, Fig. 3): Δθ = measured torso tilt − desired (IMU roll/pitch),
   Δx ≈ z_0·Δθ − δc, Δẋ ≈ z_0·ω_gyro − δċ (pitch -> x, roll -> −y), where δc is the desired
   model's displacement by the virtual torque (step 3): the error is taken against the
   corrected desired model, as in Fig. 4 (difference of the two LIPs).
2. **Stabilizing torque** (eq. 1): τ_stab = −k_x·Δx − k_v·Δẋ (per horizontal axis; τ here is
   the "torque that accelerates the CoM along that axis" of eq. 2, ẍ = ω²x + τ/(m z)).
3. **Model ZMP control** (§III-B): the torque is equivalent to a ZMP shift p_τ = −τ/(m g)
   (eq. 3) from the reference ZMP; the shifted ZMP is saturated to the support polygon, which
   gives the ground-reaction torque τ_GR = −m g (p_sat − p_ref). The residual
   τ_virt = −(τ_stab − τ_GR) is applied to the desired CoM model only: it accelerates the
   desired CoM by τ_virt/(m z_0), moving it towards the actual CoM (reported in :attr:`status`
   for the planner; the state manager forwards it).
4. **Joints**: torso placed so the (corrected) desired CoM is where wanted (CoM as a fixed
   offset from the torso, kinematics.LegKinematics.torso_for_com), leg IK to the reference
   soles, then τ_GR realised as ankle-angle offsets on the support foot/feet
   (δq = share·τ_GR / K_ankle: pitch for x, roll for y).

With zero error the output is exactly the plain IK of the reference.
"""
from __future__ import annotations

import copy
import math
from typing import Optional

import numpy as np
import yaml

from nao_sim_bridge import contract
from nao_sim_bridge.controller import JointCommand, SensorFrame
from nao_gait_nodes.footsteps import load_config
from nao_gait_nodes.gait_api import Reference
from nao_gait_nodes.kinematics import (LEG_SLOTS, LegKinematics, _params_yaml, rot_z, rpy_matrix,
                                       sole_in_torso)

_I = {n: contract.JOINT_NAMES.index(n) for n in contract.JOINT_NAMES}


def quat_to_rp(q) -> tuple:
    """Roll and pitch (ZYX Euler) of a wxyz quaternion."""
    w, x, y, z = (float(v) for v in q)
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    return roll, pitch


def stabilizer_config(config: Optional[dict] = None) -> dict:
    """config/stabilizer.yaml, then the ``per_gait`` settings of ``config["gait"]``, then ``config``.

    The batch runner and the bridge's controller plugin both build the stabilizer through
    this, so a gait gets the same stabilizer settings in both.
    """
    base = load_config("stabilizer", None)
    user = dict(config or {})
    gait = user.get("gait") or ""
    over = {}
    if gait:
        if gait not in base["per_gait"]:
            raise ValueError(f"stabilizer has no per_gait settings for {gait!r}; known: {sorted(base['per_gait'])}")
        over.update(copy.deepcopy(base["per_gait"][gait]))
    over.update(user)
    return load_config("stabilizer", over)


class Stabilizer:
    """Honda §III stabilizer on top of leg IK; see the module docstring."""

    def __init__(self, config: Optional[dict] = None, kinematics: Optional[LegKinematics] = None,
                 dt_s: float = contract.PHYSICS_DT_S):
        c = self.cfg = stabilizer_config(config)
        self.kin = kinematics or LegKinematics()
        self.dt = float(dt_s)
        m = c["mass_kg"]
        self.K_ankle = c["ankle_stiffness_Nm_per_rad"]
        if m is None or self.K_ankle is None:
            import mujoco
            from nao_sim_bridge.model import MODEL_XML
            model = mujoco.MjModel.from_xml_path(str(MODEL_XML))
            if m is None:
                m = float(np.sum(model.body_mass))
            if self.K_ankle is None:   # the ankle servo's kp in the model (LAnklePitch)
                aid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, "LAnklePitch")
                self.K_ankle = float(model.actuator_gainprm[aid, 0])
        self.K_ankle = float(self.K_ankle)
        if self.K_ankle <= 0:
            raise ValueError("ankle_stiffness_Nm_per_rad must be > 0")
        self.m = float(m)
        self.g = float(c["g_mps2"])
        self.z0 = float(c["z0_m"])
        if c["error_estimate"] not in ("imu", "kinematic"):
            raise ValueError("error_estimate must be 'imu' or 'kinematic'")
        if self.m <= 0 or self.z0 <= 0:
            raise ValueError("stabilizer mass_kg and z0_m must be > 0")
        self.omega = math.sqrt(self.g / self.z0)
        self.k_x = self.m * self.g * (1.0 + float(c["k_dcm_per_s"]) / self.omega)
        self.k_v = self.k_x / self.omega
        sx, sv, sa = (np.asarray(c[k], dtype=float) for k in ("kx_scale", "kv_scale", "axis_gain_scale"))
        if sx.shape != (2,) or sv.shape != (2,) or sa.shape != (2,):
            raise ValueError("kx_scale, kv_scale and axis_gain_scale must be [x, y]")
        self._kx, self._kv = self.k_x * sx * sa, self.k_v * sv * sa
        with open(_params_yaml(self.kin.cfg["params_yaml"])) as f:
            sole = yaml.safe_load(f)["sole"]
        mg = float(c["polygon_margin_m"])
        # left-foot outline (x_min, x_max, y_min, y_max) in the sole frame; right mirrors y
        self.poly = {1: (sole["heel_x"] + mg, sole["toe_x"] - mg, sole["inner_y"] + mg, sole["outer_y"] - mg),
                     -1: (sole["heel_x"] + mg, sole["toe_x"] - mg, -sole["outer_y"] + mg, -sole["inner_y"] - mg)}
        self._alpha = 1.0 - math.exp(-2 * math.pi * float(c["gyro_lowpass_hz"]) * self.dt)
        self.ref: Optional[Reference] = None
        self._safe = None
        self.status = {}
        self._q = np.zeros(26)
        self._hold = np.zeros(26)

    # ------------------------------------------------------------------ Controller API
    def reset(self, frame: SensorFrame, keyframe_positions: np.ndarray) -> None:
        self._hold = np.array(keyframe_positions, dtype=float)
        self._q = self._hold.copy()
        self._gyro = np.zeros(3)
        self._dv_f = np.zeros(2)
        self._dx_prev = None
        self.dc = np.zeros(2)         # desired-CoM correction by the virtual torque [m]
        self.dcv = np.zeros(2)
        self._n = 0
        self._ik = self._hold.copy()
        self.status = {"tau_stab": np.zeros(2), "tau_gr": np.zeros(2), "tau_virt": np.zeros(2),
                       "virt_acc": np.zeros(2), "dx": np.zeros(2), "zmp_cmd": np.zeros(2)}

    def set_reference(self, reference: Reference) -> None:
        self.ref = reference
        self._safe = None             # a reference from the tiers ends a safe stand
        self._n = 0                   # new reference: recompute the IK at the next step

    def safe_stand(self, t_s: float) -> None:
        """The tiers above stopped answering: track :class:`SafeStand` from the last reference
        (finish the step, then double support) until :meth:`set_reference` is called again."""
        if self.ref is not None:
            from .safe_stand import SafeStand
            self._safe = SafeStand(self.ref, t_s, float(self.cfg["safe_stand_land_s"]),
                                   float(self.cfg["safe_stand_shift_s"]))

    # ------------------------------------------------------------------ pieces (testable)
    def inclination_error(self, torso_quat, gyro, desired_pitch: float = 0.0):
        """(Δx (2,), Δẋ (2,)) from the IMU (eq. 1 geometry, Δx ≈ z_0 Δθ)."""
        roll, pitch = quat_to_rp(torso_quat)
        dx = np.array([self.z0 * (pitch - desired_pitch), -self.z0 * roll])
        dv = np.array([self.z0 * gyro[1], -self.z0 * gyro[0]])
        return dx, dv

    def kinematic_error(self, frame: SensorFrame, ref: Reference, com_ref) -> np.ndarray:
        """Δx (2,) as the horizontal error of the CoM relative to the support sole(s): measured
        (IMU roll/pitch + FK of the measured legs, CoM = torso + com_offset) minus desired.
        Unlike z_0·Δθ it also sees the upper body rotating against the legs (joint sag)."""
        roll, pitch = quat_to_rp(frame.torso_quat)
        yaw = math.atan2(math.sin(ref.l_sole[3]) + math.sin(ref.r_sole[3]),
                         math.cos(ref.l_sole[3]) + math.cos(ref.r_sole[3]))
        Rt = rpy_matrix(roll, pitch, yaw)
        if ref.support > 0.5:
            feet = (("left", ref.l_sole),)
        elif ref.support < -0.5:
            feet = (("right", ref.r_sole),)
        else:
            feet = (("left", ref.l_sole), ("right", ref.r_sole))
        err = np.zeros(2)
        q = np.asarray(frame.joint_pos)
        for side, sole in feet:
            p, _ = self.kin.fk(side, q[LEG_SLOTS[side]])
            meas = Rt @ (self.kin.com_offset - p)
            err += meas[:2] - (np.asarray(com_ref[:2]) - np.asarray(sole[:2]))
        return err / len(feet)

    def stabilizing_torque(self, dx, dv) -> np.ndarray:
        """Eq. (1): τ_stab = −k_x Δx − k_v Δẋ (per axis; k_x scaled by kx_scale·axis_gain_scale,
        k_v by kv_scale·axis_gain_scale)."""
        return -self._kx * np.asarray(dx) - self._kv * np.asarray(dv)

    def support_polygon_clamp(self, p, ref: Reference) -> np.ndarray:
        """Saturate a world ZMP to the support polygon of ``ref`` (foot rectangle(s))."""
        if ref.support > 0.5:
            feet = ((1, ref.l_sole),)
        elif ref.support < -0.5:
            feet = ((-1, ref.r_sole),)
        else:
            feet = ((1, ref.l_sole), (-1, ref.r_sole))
        if len(feet) == 1:
            return self._clamp_foot(p, *feet[0])
        # double support: the box spanned by the two foot rectangles (yaws ~ equal when walking)
        yaw = 0.5 * (ref.l_sole[3] + ref.r_sole[3])
        c, s = math.cos(yaw), math.sin(yaw)
        lo, hi = np.array([np.inf, np.inf]), -np.array([np.inf, np.inf])
        for side, f in feet:
            x0, x1, y0, y1 = self.poly[side]
            for cx in (x0, x1):
                for cy in (y0, y1):
                    fc, fs = math.cos(f[3]), math.sin(f[3])
                    wx, wy = f[0] + fc * cx - fs * cy, f[1] + fs * cx + fc * cy
                    u = np.array([c * wx + s * wy, -s * wx + c * wy])
                    lo, hi = np.minimum(lo, u), np.maximum(hi, u)
        u = np.array([c * p[0] + s * p[1], -s * p[0] + c * p[1]])
        u = np.clip(u, lo, hi)
        return np.array([c * u[0] - s * u[1], s * u[0] + c * u[1]])

    def _clamp_foot(self, p, side, f):
        c, s = math.cos(f[3]), math.sin(f[3])
        dx, dy = p[0] - f[0], p[1] - f[1]
        u, v = c * dx + s * dy, -s * dx + c * dy
        x0, x1, y0, y1 = self.poly[side]
        u, v = min(max(u, x0), x1), min(max(v, y0), y1)
        return np.array([f[0] + c * u - s * v, f[1] + s * u + c * v])

    def model_zmp(self, tau_stab, ref: Reference):
        """§III-B: (τ_GR, τ_virt, saturated ZMP) for τ_stab about the reference ZMP."""
        p_tau = -np.asarray(tau_stab) / (self.m * self.g)          # eq. (3)
        p_sat = self.support_polygon_clamp(ref.zmp + p_tau, ref)
        tau_gr = -self.m * self.g * (p_sat - ref.zmp)
        tau_virt = -(np.asarray(tau_stab) - tau_gr)
        return tau_gr, tau_virt, p_sat

    def plain_ik(self, ref: Reference, com_xy=None, out=None, measured=None) -> np.ndarray:
        """Joint targets from the reference (CoM -> torso, soles), no feedback.

        measured: optional (joint_pos26, roll, pitch). In single support the swing sole is then
        placed relative to where the support sole actually is (FK of the measured support leg)
        and kept level in the world given the measured torso tilt, so a tilted body neither
        drives the swing toe into the floor nor misplaces the step (swing_tilt_compensation)."""
        com = np.array(ref.com, dtype=float)
        if com_xy is not None:
            com[:2] = com_xy
        yaw = math.atan2(math.sin(ref.l_sole[3]) + math.sin(ref.r_sole[3]),
                         math.cos(ref.l_sole[3]) + math.cos(ref.r_sole[3]))
        rpy = (0.0, float(ref.torso_pitch), yaw)
        torso = self.kin.torso_for_com(com, rpy)
        q = self._hold.copy() if out is None else out
        if measured is None or abs(ref.support) < 0.5:
            return self.kin.ik_world(ref.l_sole, ref.r_sole, torso, rpy, out=q, clamp=True)
        qm, roll, pitch = measured
        sup, swg = ("left", "right") if ref.support > 0 else ("right", "left")
        soles = {"left": ref.l_sole, "right": ref.r_sole}
        pose = {sup: sole_in_torso(soles[sup], torso, rpy)}
        Rt = rpy_matrix(roll, pitch, yaw)
        if self.cfg["swing_relative_to"] == "measured":
            p_sup, _ = self.kin.fk(sup, np.asarray(qm)[LEG_SLOTS[sup]])
        else:                      # the desired support sole, seen from the tilted torso
            p_sup = rpy_matrix(roll, pitch, yaw).T @ (np.asarray(soles[sup][:3]) - torso)
        d = np.asarray(soles[swg][:3]) - np.asarray(soles[sup][:3])
        pose[swg] = (p_sup + Rt.T @ d, Rt.T @ rot_z(float(soles[swg][3])))
        ql, qr, _ = self.kin.ik(pose["left"], pose["right"], clamp=True)
        q[LEG_SLOTS["left"]] = ql
        q[LEG_SLOTS["right"]] = qr
        return q

    # ------------------------------------------------------------------ the 0.5 ms step
    def update(self, frame: SensorFrame) -> JointCommand:
        if self._safe is not None:
            self.ref = self._safe.reference(frame.t_s)
        ref = self.ref
        if ref is None:
            return JointCommand(self._hold.copy())
        c = self.cfg
        self._gyro += self._alpha * (np.asarray(frame.gyro, float) - self._gyro)
        if c["error_estimate"] == "kinematic":
            com_ref = ref.com[:2] + ref.com_vel[:2] * (frame.t_s - ref.t_s)
            dx = self.kinematic_error(frame, ref, com_ref)
            if self._dx_prev is None:
                self._dx_prev = dx
            self._dv_f += self._alpha * ((dx - self._dx_prev) / self.dt - self._dv_f)
            self._dx_prev = dx
            dv = self._dv_f.copy()
        else:
            dx, dv = self.inclination_error(frame.torso_quat, self._gyro, ref.torso_pitch)
        # error against the desired model as corrected by the virtual torque (§III-B)
        dx = dx - self.dc
        dv = dv - self.dcv
        tau_stab = self.stabilizing_torque(dx, dv)
        tau_gr, tau_virt, p_sat = self.model_zmp(tau_stab, ref)
        # desired-model correction: δc̈ = g_v τ_virt/(m z0) − 2 w δċ − w² δc   (w = return rate)
        virt_acc = float(c["virtual_torque_gain"]) * tau_virt / (self.m * self.z0)
        w = 2 * math.pi * float(c["virtual_return_hz"])
        acc = virt_acc - 2 * w * self.dcv - w * w * self.dc
        self.dcv = self.dcv + acc * self.dt
        self.dc = np.clip(self.dc + self.dcv * self.dt, -c["virtual_offset_limit_m"], c["virtual_offset_limit_m"])
        every = max(1, int(c["ik_every_n"]))
        if self._n % every == 0:
            com_xy = ref.com[:2] + ref.com_vel[:2] * (frame.t_s - ref.t_s) + self.dc
            meas = None
            if c["swing_tilt_compensation"]:
                roll, pitch = quat_to_rp(frame.torso_quat)
                meas = (frame.joint_pos, roll, pitch)
            self._ik = self.plain_ik(ref, com_xy, out=self._hold.copy(), measured=meas)
        self._n += 1
        q = self._q
        q[:] = self._ik
        # ankle torque offsets (τ_GR) on the support foot / feet
        K = self.K_ankle
        lim = float(c["ankle_offset_limit_rad"])
        if abs(ref.support) > 0.5:
            feet = ("L",) if ref.support > 0 else ("R",)
            share = float(c["torque_ratio_single"])
        else:
            feet = ("L", "R")
            share = 0.5 * float(c["torque_ratio_double"])
        # τ_GR[0] pushes the ZMP forward (-τ/mg > 0 when τ < 0): toe down = +AnklePitch
        d_pitch = min(max(-share * tau_gr[0] / K, -lim), lim)
        d_roll = min(max(share * tau_gr[1] / K, -lim), lim)
        hr = float(c["support_hip_roll_rad"])
        for s in feet:
            q[_I[s + "AnklePitch"]] += d_pitch
            q[_I[s + "AnkleRoll"]] += d_roll
            if len(feet) == 1 and hr:
                q[_I[s + "HipRoll"]] += hr if s == "L" else -hr
        if len(feet) == 1:
            # the gait's own support-ankle feedback (Walk2014's gyro feedback, Plan.ankle_offset)
            off = ref.ankle_offset
            q[_I[feet[0] + "AnklePitch"]] += off[0]
            q[_I[feet[0] + "AnkleRoll"]] += off[1]
        st = self.status
        st["tau_stab"], st["tau_gr"], st["tau_virt"] = tau_stab, tau_gr, tau_virt
        st["virt_acc"], st["dx"], st["zmp_cmd"] = virt_acc, dx, p_sat
        st["dc"], st["dcv"] = self.dc.copy(), self.dcv.copy()
        return JointCommand(q.copy())
