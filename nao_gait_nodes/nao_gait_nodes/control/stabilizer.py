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

Flight (a reference with ``flight`` set: the mode planner's run/hop, support "none"): while the
FSR also shows both feet unloaded (sum below ``flight_fsr_fraction`` of m g each) there is no
ground torque: τ_GR = 0, no ankle offsets, the whole τ_stab goes to the desired model; a load on
either foot (touch-down, from the FSR) restores the ground torque at once.

With zero error the output is exactly the plain IK of the reference.
"""
from __future__ import annotations

import copy
import math
from typing import Optional

import numpy as np
from nao_sim_bridge.config_util import read_yaml

from nao_sim_bridge import contract, jit
from nao_sim_bridge.controller import JointCommand, SensorFrame
from nao_gait_nodes.gaits.footsteps import load_config
from nao_gait_nodes.gaits.gait_api import Reference
from nao_gait_nodes.control.kinematics import (LEG_SLOTS, LegKinematics, _params_yaml, mat_t_rot_z, mat_t_vec,
                                       mat_vec, rpy_t, sole_in_torso_t)

_I = {n: contract.JOINT_NAMES.index(n) for n in contract.JOINT_NAMES}
_LEG = {side: [int(i) for i in slots] for side, slots in LEG_SLOTS.items()}   # plain ints for lists
# joint indices of the compiled step (stabilizer_jit's layout): leg slots, then per side
# AnklePitch, AnkleRoll, HipRoll
_JIT_JOINTS = np.array(_LEG["left"] + _LEG["right"] + [_I[s + j] for s in "LR" for j in ("AnklePitch", "AnkleRoll",
                                                                                        "HipRoll")],
                       dtype=np.int64)
_F64 = np.dtype(np.float64)
_jit = None   # nao_gait_nodes.control.stabilizer_jit, imported by the first Stabilizer that uses it (jit.ENABLED)


def _kernels():
    """stabilizer_jit, imported on first use (and with it Numba, when jit.ENABLED)."""
    global _jit
    if _jit is None:
        from nao_gait_nodes.control import stabilizer_jit
        _jit = stabilizer_jit
    return _jit


def _f64(x) -> np.ndarray:
    """x as a contiguous float64 vector for the compiled step (no copy when it is one already)."""
    if type(x) is np.ndarray and x.dtype == _F64 and x.flags.c_contiguous:
        return x
    return np.ascontiguousarray(x, dtype=np.float64)


def _floats(x) -> list:
    """A sequence of numbers as a list of Python floats."""
    return x.tolist() if isinstance(x, np.ndarray) else [float(v) for v in x]


def quat_to_rp(q) -> tuple:
    """Roll and pitch (ZYX Euler) of a wxyz quaternion."""
    w, x, y, z = _floats(q)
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
    _deep_update(over, user)
    return load_config("stabilizer", over)


def _deep_update(dst: dict, src: dict) -> None:
    """dst updated by src, nested blocks key by key: an override of one key of a block the gait's
    per_gait settings set (lipm3d's servo_sag_feedforward: {enabled: true}) keeps the block's others."""
    for k, v in src.items():
        if isinstance(v, dict) and isinstance(dst.get(k), dict):
            _deep_update(dst[k], v)
        else:
            dst[k] = copy.deepcopy(v)


def _check_flag(block: dict, name: str) -> None:
    """``block['enabled']`` must be a YAML bool (or absent): the string "no" would be truthy."""
    v = block.get("enabled", False)
    if not isinstance(v, bool):
        raise ValueError(f"stabilizer {name}.enabled must be true or false, got {v!r}")


class Stabilizer:
    """Honda §III stabilizer on top of leg IK; see the module docstring."""

    #: the module that encodes this plugin's messages for the bridge node
    #: (nao_sim_bridge.bridge_core.controller_codec: /stabilizer/state out, /gait/reference in)
    MESSAGE_CODEC = "nao_gait_nodes.nodes.trajectory_codec"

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
        sole = read_yaml(_params_yaml(self.kin.cfg["params_yaml"]))["sole"]
        mg = float(c["polygon_margin_m"])
        # left-foot outline (x_min, x_max, y_min, y_max) in the sole frame; right mirrors y
        self.poly = {1: (sole["heel_x"] + mg, sole["toe_x"] - mg, sole["inner_y"] + mg, sole["outer_y"] - mg),
                     -1: (sole["heel_x"] + mg, sole["toe_x"] - mg, -sole["outer_y"] + mg, -sole["inner_y"] - mg)}
        self._alpha = 1.0 - math.exp(-2 * math.pi * float(c["gyro_lowpass_hz"]) * self.dt)
        # the settings the 0.5 ms step reads, as plain floats (read once here)
        self._kinematic = c["error_estimate"] == "kinematic"
        self._every = max(1, int(c["ik_every_n"]))
        self._tilt_comp = bool(c["swing_tilt_compensation"])
        self._swing_measured = c["swing_relative_to"] == "measured"
        h = c.get("swing_tilt_blend_height_m")
        if h is not None and not (isinstance(h, (int, float)) and math.isfinite(h) and h > 0):
            raise ValueError(f"swing_tilt_blend_height_m must be null or a positive height [m], got {h!r}")
        self._blend_h = None if h is None else float(h)
        self._gv = float(c["virtual_torque_gain"])
        self._w_ret = 2 * math.pi * float(c["virtual_return_hz"])
        self._dc_lim = float(c["virtual_offset_limit_m"])
        if c["virtual_model"] not in ("local", "handoff", "local_handoff"):
            raise ValueError(f"virtual_model must be 'local', 'handoff' or 'local_handoff', got {c['virtual_model']!r}")
        self._handoff = c["virtual_model"] == "handoff"
        #: local_handoff: δc kept here with its pull-back, and what the pull-back returns is handed on
        self._return_handoff = c["virtual_model"] == "local_handoff"
        self._ankle_lim = float(c["ankle_offset_limit_rad"])
        self._share_single = float(c["torque_ratio_single"])
        self._share_double = 0.5 * float(c["torque_ratio_double"])
        self._hip_roll = float(c["support_hip_roll_rad"])
        self._hrc = self._hip_roll_compliance_config(c["hip_roll_compliance"])
        self._hrc_r, self._hrc_add = None, ()
        sf = c.get("servo_sag_feedforward") or {}
        self._sff = None      # servo_sag.SagFeedForward or None (off); offsets cached per reference
        _check_flag(sf, "servo_sag_feedforward")
        if sf.get("enabled"):
            from nao_gait_nodes.control.servo_sag import SagFeedForward
            self._sff = SagFeedForward(sf["joints"], self.g)
        self._sff_r, self._sff_add = None, ()
        self._flight_load = float(c["flight_fsr_fraction"]) * self.m * self.g   # no ground torque below (flight)
        self._kx_t = tuple(float(v) for v in self._kx)
        self._kv_t = tuple(float(v) for v in self._kv)
        self.ref: Optional[Reference] = None
        self._safe = None
        self._r = None
        self.status = {}
        self._q = np.zeros(26)
        self._hold = np.zeros(26)
        # the compiled step (stabilizer_jit, same results; NAO_JIT=0 selects the Python below). The
        # servo-sag feed-forward needs each reference's IK pose first (_update_jit runs that step twice);
        # the kernel adds it on the hip rolls only, so a feed-forward on other joints runs the Python step.
        self.jit = jit.ENABLED and (self._sff is None or set(sf["joints"]) <= {"LHipRoll", "RHipRoll"})
        if self.jit:
            _kernels()
            self._jit_sc = self._jit_settings()
            self._jit_kp = self.kin.jit_params()

    # ------------------------------------------------------------------ Controller API
    def reset(self, frame: SensorFrame, keyframe_positions: np.ndarray) -> None:
        self._hold = np.array(keyframe_positions, dtype=float)
        self._hold_list = self._hold.tolist()
        self._q = self._hold.copy()
        self._gyro = (0.0, 0.0, 0.0)
        self._dv_f = (0.0, 0.0)
        self._dx_prev = None
        self.dc = np.zeros(2)         # desired-CoM correction by the virtual torque [m]
        self.dcv = np.zeros(2)
        self._dc = (0.0, 0.0)         # the same two as floats (the 0.5 ms step works on these)
        self._dcv = (0.0, 0.0)
        self._n = 0
        self._ik = self._hold_list
        self.status = {"tau_stab": np.zeros(2), "tau_gr": np.zeros(2), "tau_virt": np.zeros(2),
                       "virt_acc": np.zeros(2), "dx": np.zeros(2), "zmp_cmd": np.zeros(2)}
        if self.jit:                  # the same state as the attributes above, as one array
            self._jit_x = np.zeros(_jit.X_SIZE)
            self._jit_ik = np.array(self._hold_list)
            self._jit_st = np.zeros(2 * len(_jit.STATUS_KEYS))

    def set_reference(self, reference: Reference) -> None:
        self.ref = reference
        self._safe = None             # a reference from the tiers ends a safe stand
        self._r = _ScalarReference(reference, self)
        self._n = 0                   # new reference: recompute the IK at the next step
        if self.jit:
            self._jit_x[_jit._X_N] = 0.0

    def safe_stand(self, t_s: float) -> None:
        """The tiers above stopped answering: track :class:`SafeStand` from the last reference
        (finish the step, then double support) until :meth:`set_reference` is called again."""
        if self.ref is not None:
            from nao_gait_nodes.control.safe_stand import SafeStand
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
        r = self._r if self._r is not None and self._r.ref is ref else _ScalarReference(ref, self)
        ex, ey = self._kinematic_error_t(r, np.asarray(frame.joint_pos, float).tolist(), roll, pitch,
                                         float(com_ref[0]), float(com_ref[1]))
        return np.array([ex, ey])

    def _kinematic_error_t(self, r, q, roll, pitch, cx, cy):
        Rt = rpy_t(roll, pitch, r.yaw)
        ox, oy, oz = self.kin.com_offset_t
        ex = ey = 0.0
        for side, sole in r.feet:
            p, _ = self.kin.fk_t(side, *[q[i] for i in _LEG[side]])
            mx, my, _ = mat_vec(Rt, (ox - p[0], oy - p[1], oz - p[2]))
            ex += mx - (cx - sole[0])
            ey += my - (cy - sole[1])
        n = len(r.feet)
        return ex / n, ey / n

    def stabilizing_torque(self, dx, dv) -> np.ndarray:
        """Eq. (1): τ_stab = −k_x Δx − k_v Δẋ (per axis; k_x scaled by kx_scale·axis_gain_scale,
        k_v by kv_scale·axis_gain_scale)."""
        return -self._kx * np.asarray(dx) - self._kv * np.asarray(dv)

    def support_polygon_clamp(self, p, ref: Reference) -> np.ndarray:
        """Saturate a world ZMP to the support polygon of ``ref`` (foot rectangle(s))."""
        return np.array(_ScalarReference(ref, self).clamp(float(p[0]), float(p[1])))

    def _clamp_foot(self, p, side, f):
        c, s = math.cos(f[3]), math.sin(f[3])
        dx, dy = p[0] - f[0], p[1] - f[1]
        u, v = c * dx + s * dy, -s * dx + c * dy
        x0, x1, y0, y1 = self.poly[side]
        u, v = min(max(u, x0), x1), min(max(v, y0), y1)
        return f[0] + c * u - s * v, f[1] + s * u + c * v

    def model_zmp(self, tau_stab, ref: Reference):
        """§III-B: (τ_GR, τ_virt, saturated ZMP) for τ_stab about the reference ZMP."""
        r = self._r if self._r is not None and self._r.ref is ref else _ScalarReference(ref, self)
        tau_gr, tau_virt, p_sat = self._model_zmp_t((float(tau_stab[0]), float(tau_stab[1])), r)
        return np.array(tau_gr), np.array(tau_virt), np.array(p_sat)

    def _model_zmp_t(self, tau_stab, r):
        mg = self.m * self.g
        t0, t1 = tau_stab
        zx, zy = r.zmp
        px, py = r.clamp(zx + -t0 / mg, zy + -t1 / mg)                  # eq. (3): p_τ = −τ/(m g)
        neg_mg = -self.m * self.g
        g0, g1 = neg_mg * (px - zx), neg_mg * (py - zy)
        return (g0, g1), (-(t0 - g0), -(t1 - g1)), (px, py)

    def _handoff_virtual_torque_t(self, tau_stab, r):
        """τ_virt handed to the planner (virtual_model handoff): the part of τ_stab that cannot be
        realised about the reference ZMP brought into the support polygon first,
        τ_virt = −(τ_stab − τ_GR'), τ_GR' = −m g (clamp(z_c + p_τ) − z_c), z_c = clamp(z_ref).
        Where the plan's own ZMP lies outside the polygon (the preview servo answering a displaced
        model with a ZMP beyond it), that excess is the planner's infeasibility, not the
        stabilizer's: handed on as virtual torque it displaces the model further, the planner's ZMP
        goes further out, and the loop runs away (measured at gain 1.0, docs/walking_notes.md
        "Virtual-torque hand-off"). The commanded ZMP (p_sat of _model_zmp_t) is unchanged."""
        mg = self.m * self.g
        t0, t1 = tau_stab
        zx, zy = r.clamp(r.zmp[0], r.zmp[1])
        px, py = r.clamp(zx - t0 / mg, zy - t1 / mg)
        return (-(t0 + mg * (px - zx)), -(t1 + mg * (py - zy)))

    def plain_ik(self, ref: Reference, com_xy=None, out=None, measured=None) -> np.ndarray:
        """Joint targets from the reference (CoM -> torso, soles), no feedback.

        measured: optional (joint_pos26, roll, pitch). In single support the swing sole is then
        placed relative to where the support sole actually is (FK of the measured support leg)
        and kept level in the world given the measured torso tilt, so a tilted body neither
        drives the swing toe into the floor nor misplaces the step (swing_tilt_compensation)."""
        r = self._r if self._r is not None and self._r.ref is ref else _ScalarReference(ref, self)
        cx, cy = (r.com[0], r.com[1]) if com_xy is None else (float(com_xy[0]), float(com_xy[1]))
        if measured is not None:
            qm, roll, pitch = measured
            measured = (np.asarray(qm, float).tolist(), float(roll), float(pitch))
        ql, qr = self._plain_ik_t(r, cx, cy, measured)
        q = self._hold.copy() if out is None else out
        q[LEG_SLOTS["left"]] = ql
        q[LEG_SLOTS["right"]] = qr
        return q

    def feet_unloaded(self, fsr) -> bool:
        """Both feet's FSR sums below flight_fsr_fraction * m g (DESIGN §7's flight test)."""
        f = [float(v) for v in fsr]
        lim = self._flight_load
        return sum(f[:4]) < lim and sum(f[4:8]) < lim

    def _plain_ik_t(self, r, cx, cy, measured):
        """plain_ik on floats: (q_left 6-tuple, q_right 6-tuple)."""
        kin = self.kin
        torso = kin.torso_for_com_t((cx, cy, r.com[2]), r.R_torso)
        if measured is None or abs(r.support) < 0.5:
            return kin.ik_t(sole_in_torso_t(r.l_sole, torso, r.R_torso),
                            sole_in_torso_t(r.r_sole, torso, r.R_torso), clamp=True)[:2]
        qm, roll, pitch = measured
        sup, swg = ("left", "right") if r.support > 0 else ("right", "left")
        soles = {"left": r.l_sole, "right": r.r_sole}
        s_sup, s_swg = soles[sup], soles[swg]
        pose = {sup: sole_in_torso_t(s_sup, torso, r.R_torso)}
        w = r.swing_blend
        if w < 1.0:
            # swing_tilt_blend_height_m: w * this placement + (1 - w) * the plan's (w = 0 near the
            # floor), so the targets do not jump at touch-down and lift-off, where double support
            # takes both soles from the plan (issue 8 p8y)
            tr = r.torso_roll        # (the planned roll enters only where it is set: bit for bit as before)
            Rt = rpy_t(w * roll if tr == 0.0 else (1.0 - w) * tr + w * roll,
                       (1.0 - w) * r.torso_pitch + w * pitch, r.yaw)
        else:
            Rt = rpy_t(roll, pitch, r.yaw)
        if self._swing_measured:
            p_sup, _ = kin.fk_t(sup, *[qm[i] for i in _LEG[sup]])
            if w < 1.0:
                p_p = mat_t_vec(r.R_torso, (s_sup[0] - torso[0], s_sup[1] - torso[1], s_sup[2] - torso[2]))
                p_sup = (w * p_sup[0] + (1.0 - w) * p_p[0], w * p_sup[1] + (1.0 - w) * p_p[1],
                         w * p_sup[2] + (1.0 - w) * p_p[2])
        else:                      # the desired support sole, seen from the tilted torso
            p_sup = mat_t_vec(Rt, (s_sup[0] - torso[0], s_sup[1] - torso[1], s_sup[2] - torso[2]))
        d = mat_t_vec(Rt, (s_swg[0] - s_sup[0], s_swg[1] - s_sup[1], s_swg[2] - s_sup[2]))
        pose[swg] = ((p_sup[0] + d[0], p_sup[1] + d[1], p_sup[2] + d[2]), mat_t_rot_z(Rt, s_swg[3]))
        return kin.ik_t(pose["left"], pose["right"], clamp=True)[:2]

    def _swing_blend_weight(self, r) -> float:
        """Weight w of the single-support swing placement (swing_tilt_compensation) against the
        plan's: 1 when swing_tilt_blend_height_m h is null; else w = smoothstep(clip(dz / h, 0, 1)),
        dz = the planned swing sole's height above the support sole. So w is 0 at lift-off and
        touch-down, as in double support, which takes both soles from the plan."""
        if self._blend_h is None or r.double:
            return 1.0
        sw, su = (r.r_sole, r.l_sole) if r.support > 0 else (r.l_sole, r.r_sole)
        w = min(max((sw[2] - su[2]) / self._blend_h, 0.0), 1.0)
        return w * w * (3.0 - 2.0 * w)

    # ------------------------------------------------------------------ hip-roll compliance
    def _hip_roll_compliance_config(self, hc: dict):
        """delta_full [rad] of the support hip-roll servo-compliance compensation, or None (off).

        delta_full = tau_g / kp: the static sag of a position servo of stiffness kp [N m/rad]
        under the expected single-support gravity torque tau_g [N m] at the support hip roll
        (config ``hip_roll_compliance``; kp null = the MJCF's LHipRoll actuator kp)."""
        _check_flag(hc or {}, "hip_roll_compliance")
        if not hc or not hc.get("enabled"):
            return None
        kp = hc.get("kp_Nm_per_rad")
        if kp is None:
            import mujoco
            from nao_sim_bridge.model import MODEL_XML
            model = mujoco.MjModel.from_xml_path(str(MODEL_XML))
            aid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, "LHipRoll")
            kp = float(model.actuator_gainprm[aid, 0])
        kp, tau = float(kp), float(hc["torque_Nm"])
        if kp <= 0 or tau < 0:
            raise ValueError("hip_roll_compliance: kp_Nm_per_rad must be > 0 and torque_Nm >= 0")
        return tau / kp

    def hip_roll_compliance_offsets(self, ref: Reference) -> dict:
        """{"LHipRoll": rad, "RHipRoll": rad} added to the IK targets (see _hip_roll_compliance)."""
        r = self._r if self._r is not None and self._r.ref is ref else _ScalarReference(ref, self)
        out = {"LHipRoll": 0.0, "RHipRoll": 0.0}
        if self._hrc is not None:
            for i, v in self._hip_roll_compliance_t(r):
                out[contract.JOINT_NAMES[i]] = v
        return out

    def _hip_roll_compliance(self, r) -> tuple:
        """The offsets of reference r, computed once per reference (every 5 ms)."""
        if self._hrc_r is not r:
            self._hrc_r, self._hrc_add = r, self._hip_roll_compliance_t(r)
        return self._hrc_add

    def _hip_roll_compliance_t(self, r) -> tuple:
        """Support hip-roll servo-compliance feed-forward ((joint index, rad), ...).

        A loaded position servo sits tau/kp off its target; under single support the support hip
        roll carries the upper body and the swing leg (about m g times the half hip width) and sags,
        rolling the pelvis towards the swing side. The expected sag delta_full = tau_g / kp is added
        to that leg's hip-roll target (abduction: + on the left, - on the right), weighted by the
        leg's load from the reference ZMP: s = the ZMP's share along the line between the soles
        (1 = over this sole), w = smoothstep(clip(2 s - 1, 0, 1)): 0 with the load shared evenly,
        1 with the whole load on this leg. So the offset ramps in and out with the planned weight
        shift of double support instead of switching at lift-off and touch-down (the constant
        support_hip_roll_rad switches with the reference's support flag)."""
        delta = self._hrc
        lx, ly = r.l_sole[0], r.l_sole[1]
        ex, ey = lx - r.r_sole[0], ly - r.r_sole[1]
        d2 = ex * ex + ey * ey
        if d2 <= 0.0:
            return ()
        s_l = min(max(((r.zmp[0] - r.r_sole[0]) * ex + (r.zmp[1] - r.r_sole[1]) * ey) / d2, 0.0), 1.0)
        out = []
        for name, share, sign in (("LHipRoll", s_l, 1.0), ("RHipRoll", 1.0 - s_l, -1.0)):
            w = min(max(2.0 * share - 1.0, 0.0), 1.0)
            w = w * w * (3.0 - 2.0 * w)
            if w > 0.0:
                out.append((_I[name], sign * delta * w))
        return tuple(out)

    def _servo_sag(self, r, ik=None) -> tuple:
        """Servo-sag feed-forward tau / k_p of the planned motion (servo_sag.SagFeedForward; config
        servo_sag_feedforward), from the IK targets of the first IK step of each reference (``ik``:
        those targets where they are not ``self._ik``, the compiled step's)."""
        if self._sff_r is not r:
            from nao_gait_nodes.control.servo_sag import contact_offset, lipm_com_acc, load_shares
            sole_z = 0.5 * (r.l_sole[2] + r.r_sole[2])
            ax, ay = lipm_com_acc(r.com, r.zmp, sole_z, self.g)
            shares = load_shares(r.zmp, r.l_sole, r.r_sole)
            ox, oy = contact_offset(r.zmp, r.l_sole, r.r_sole, shares)
            cy, sy = math.cos(r.yaw), math.sin(r.yaw)     # into the torso's yaw frame (the model's)
            acc = (cy * ax + sy * ay, -sy * ax + cy * ay)
            delta = (cy * ox + sy * oy, -sy * ox + cy * oy)
            self._sff_r, self._sff_add = r, self._sff.offsets(self._ik if ik is None else ik, r.torso_pitch,
                                                              acc, shares, delta)
        return self._sff_add

    # ------------------------------------------------------------------ the 0.5 ms step
    def update(self, frame: SensorFrame) -> JointCommand:
        if self._safe is not None:    # safe stand: a new reference of its own every step
            self.ref = self._safe.reference(frame.t_s)
            self._r = _ScalarReference(self.ref, self)
        ref = self.ref
        if ref is None:
            return JointCommand(self._hold.copy())
        if self.jit:
            return self._update_jit(frame)
        r = self._r
        a = self._alpha
        g = self._gyro
        gx, gy, gz = _floats(frame.gyro)
        self._gyro = g = (g[0] + a * (gx - g[0]), g[1] + a * (gy - g[1]), g[2] + a * (gz - g[2]))
        roll, pitch = quat_to_rp(frame.torso_quat)
        q_meas = None
        if self._kinematic:
            q_meas = _floats(frame.joint_pos)
            dt_ref = frame.t_s - r.t_s
            dx = self._kinematic_error_t(r, q_meas, roll, pitch,
                                         r.com[0] + r.com_vel[0] * dt_ref, r.com[1] + r.com_vel[1] * dt_ref)
            if self._dx_prev is None:
                self._dx_prev = dx
            p, f = self._dx_prev, self._dv_f
            self._dv_f = dv = (f[0] + a * ((dx[0] - p[0]) / self.dt - f[0]),
                               f[1] + a * ((dx[1] - p[1]) / self.dt - f[1]))
            self._dx_prev = dx
        else:                          # inclination error (eq. 1 geometry, Δx ≈ z_0 Δθ)
            z0 = self.z0
            dx = (z0 * (pitch - r.torso_pitch), -z0 * (roll - r.torso_roll))
            dv = (z0 * g[1], -z0 * g[0])
        # error against the desired model as corrected by the virtual torque (§III-B)
        dc, dcv = self._dc, self._dcv
        dx = (dx[0] - dc[0], dx[1] - dc[1])
        dv = (dv[0] - dcv[0], dv[1] - dcv[1])
        kx, kv = self._kx_t, self._kv_t
        tau_stab = (-kx[0] * dx[0] - kv[0] * dv[0], -kx[1] * dx[1] - kv[1] * dv[1])   # eq. (1)
        tau_gr, tau_virt, p_sat = self._model_zmp_t(tau_stab, r)
        if self._handoff:
            tau_virt = self._handoff_virtual_torque_t(tau_stab, r)
        airborne = r.flight and self.feet_unloaded(frame.fsr)
        if airborne:                 # flight: no ground torque (seed 001 eq. 15: zero in flight)
            tau_gr = (0.0, 0.0)
            tau_virt = (-tau_stab[0], -tau_stab[1])
            p_sat = r.zmp
        # desired-model correction: δc̈ = g_v τ_virt/(m z0) − 2 w δċ − w² δc   (w = return rate)
        mz = self.m * self.z0
        virt_acc = (self._gv * tau_virt[0] / mz, self._gv * tau_virt[1] / mz)
        w = self._w_ret
        w2, ww = 2 * w, w * w
        dt, lim = self.dt, self._dc_lim
        if self._handoff:     # the planner owns the displaced model (it absorbs virt_acc): no δc here
            w2 = ww = 0.0
            virt_acc_local = (0.0, 0.0)
        else:
            virt_acc_local = virt_acc
        if self._return_handoff:
            # local_handoff: the spring's part of δc̈, 2w δċ + w² δc, is what leaves the local model for
            # the plan each step; that (not τ_virt/(m z0)) is handed on, so the displacement is in δc
            # or with the planner, never in both (with the δc bound the clipped rest is in neither)
            virt_acc = (w2 * dcv[0] + ww * dc[0], w2 * dcv[1] + ww * dc[1])
        dcv = (dcv[0] + (virt_acc_local[0] - w2 * dcv[0] - ww * dc[0]) * dt,
               dcv[1] + (virt_acc_local[1] - w2 * dcv[1] - ww * dc[1]) * dt)
        dc = (min(max(dc[0] + dcv[0] * dt, -lim), lim), min(max(dc[1] + dcv[1] * dt, -lim), lim))
        self._dc, self._dcv = dc, dcv
        self.dc, self.dcv = np.array(dc), np.array(dcv)
        if self._n % self._every == 0:
            dt_ref = frame.t_s - r.t_s
            cx = r.com[0] + r.com_vel[0] * dt_ref + dc[0]
            cy = r.com[1] + r.com_vel[1] * dt_ref + dc[1]
            meas = None
            if self._tilt_comp:
                meas = (q_meas if q_meas is not None else _floats(frame.joint_pos), roll, pitch)
            ql, qr = self._plain_ik_t(r, cx, cy, meas)
            q = list(self._hold_list)
            for i, v in zip(_LEG["left"], ql):
                q[i] = v
            for i, v in zip(_LEG["right"], qr):
                q[i] = v
            self._ik = q
        self._n += 1
        q = list(self._ik)
        # ankle torque offsets (τ_GR) on the support foot / feet
        K = self.K_ankle
        lim = self._ankle_lim
        share = self._share_double if r.double else self._share_single
        # τ_GR[0] pushes the ZMP forward (-τ/mg > 0 when τ < 0): toe down = +AnklePitch
        d_pitch = min(max(-share * tau_gr[0] / K, -lim), lim)
        d_roll = min(max(share * tau_gr[1] / K, -lim), lim)
        hr = self._hip_roll
        for s in (() if airborne else r.ankle_feet):
            q[_I[s + "AnklePitch"]] += d_pitch
            q[_I[s + "AnkleRoll"]] += d_roll
            if not r.double and hr:
                q[_I[s + "HipRoll"]] += hr if s == "L" else -hr
        if self._hrc is not None and not airborne:
            for i, v in self._hip_roll_compliance(r):
                q[i] += v
        if self._sff is not None and not airborne:
            for i, v in self._servo_sag(r):
                q[i] += v
        if not r.double and not airborne:
            # the gait's own support-ankle feedback (Walk2014's gyro feedback, Plan.ankle_offset)
            s = r.ankle_feet[0]
            q[_I[s + "AnklePitch"]] += r.ankle_offset[0]
            q[_I[s + "AnkleRoll"]] += r.ankle_offset[1]
        self._q = out = np.array(q)
        st = self.status
        st["tau_stab"], st["tau_gr"], st["tau_virt"] = np.array(tau_stab), np.array(tau_gr), np.array(tau_virt)
        st["virt_acc"], st["dx"], st["zmp_cmd"] = np.array(virt_acc), np.array(dx), np.array(p_sat)
        st["dc"], st["dcv"] = self.dc.copy(), self.dcv.copy()
        return JointCommand(out.copy())

    # ------------------------------------------------------------------ the compiled step
    def _jit_settings(self) -> np.ndarray:
        """The settings the 0.5 ms step reads, in stabilizer_jit's layout (_S_*)."""
        J = _jit
        sc = np.zeros(J.S_SIZE)
        sc[J._S_Z0], sc[J._S_KIN], sc[J._S_EVERY] = self.z0, self._kinematic, self._every
        sc[J._S_TILT], sc[J._S_SWING_MEAS], sc[J._S_GV] = self._tilt_comp, self._swing_measured, self._gv
        sc[J._S_WRET], sc[J._S_DCLIM], sc[J._S_HANDOFF] = self._w_ret, self._dc_lim, self._handoff
        sc[J._S_ANKLIM], sc[J._S_SHARE1], sc[J._S_SHARE2] = self._ankle_lim, self._share_single, self._share_double
        sc[J._S_HIPROLL], sc[J._S_HRC], sc[J._S_FLIGHT] = self._hip_roll, self._hrc is not None, self._flight_load
        sc[J._S_KX:J._S_KX + 2], sc[J._S_KV:J._S_KV + 2] = self._kx_t, self._kv_t
        sc[J._S_M], sc[J._S_G], sc[J._S_DT], sc[J._S_ALPHA] = self.m, self.g, self.dt, self._alpha
        sc[J._S_KANKLE], sc[J._S_RETHO] = self.K_ankle, self._return_handoff
        sc[J._S_POLY:J._S_POLY + 4], sc[J._S_POLY + 4:J._S_POLY + 8] = self.poly[1], self.poly[-1]
        return sc

    def _jit_reference(self, r) -> np.ndarray:
        """A _ScalarReference in stabilizer_jit's layout (_R_*), packed once per reference."""
        J = _jit
        ra = np.zeros(J.R_SIZE)
        ra[J._R_T] = r.t_s
        ra[J._R_COM:J._R_COM + 3], ra[J._R_COMV:J._R_COMV + 3], ra[J._R_ZMP:J._R_ZMP + 2] = r.com, r.com_vel, r.zmp
        ra[J._R_LSOLE:J._R_LSOLE + 4], ra[J._R_RSOLE:J._R_RSOLE + 4] = r.l_sole, r.r_sole
        ra[J._R_SUPPORT], ra[J._R_PITCH], ra[J._R_FLIGHT] = r.support, r.torso_pitch, r.flight
        ra[J._R_ANKOFF:J._R_ANKOFF + 2], ra[J._R_YAW] = r.ankle_offset, r.yaw
        ra[J._R_RTORSO:J._R_RTORSO + 9], ra[J._R_DOUBLE] = r.R_torso, r.double
        ra[J._R_FEET] = 0.0 if len(r.feet) == 2 else (1.0 if r.feet[0][0] == "left" else -1.0)
        ra[J._R_BLEND], ra[J._R_ROLL] = r.swing_blend, r.torso_roll
        if r._single is None:
            ra[J._R_CS:J._R_CS + 2], ra[J._R_LO:J._R_LO + 2], ra[J._R_HI:J._R_HI + 2] = r._cs, r._lo, r._hi
        if self._hrc is not None:
            for i, v in self._hip_roll_compliance(r):
                k = J._R_HRC + (0 if i == _I["LHipRoll"] else 2)
                ra[k], ra[k + 1] = 1.0, v
        return ra

    def _update_jit(self, frame: SensorFrame) -> JointCommand:
        """update() by stabilizer_jit.step: the same floats (tests/test_jit_identity.py)."""
        r = self._r
        ra = r.jit
        if ra is None:
            ra = r.jit = self._jit_reference(r)
        out = np.empty(26)
        st = self._jit_st
        args = (float(frame.t_s), _f64(frame.gyro), _f64(frame.torso_quat), _f64(frame.joint_pos), _f64(frame.fsr))
        if self._sff is not None and self._sff_r is not r and not (r.flight and self.feet_unloaded(frame.fsr)):
            # the servo-sag feed-forward comes from this step's IK targets (update() adds it after its IK):
            # the step runs once for them, its state is put back, and it runs again with the offsets
            x0, ik0 = self._jit_x.copy(), self._jit_ik.copy()
            if _jit.step(self._jit_sc, self._jit_kp, _JIT_JOINTS, ra, self._jit_x, self._jit_ik, *args, st, out):
                offsets = self._servo_sag(r, list(self._jit_ik))
                for i, v in offsets:
                    k = _jit._R_SFF + (0 if i == _I["LHipRoll"] else 2)
                    ra[k], ra[k + 1] = 1.0, v
            self._jit_x[:], self._jit_ik[:] = x0, ik0
        if not _jit.step(self._jit_sc, self._jit_kp, _JIT_JOINTS, ra, self._jit_x, self._jit_ik, *args, st, out):
            # a leg target out of reach: the Python IK raises its ValueError with the message
            x = self._jit_x
            dt_ref = frame.t_s - r.t_s
            meas = (_floats(frame.joint_pos),) + quat_to_rp(frame.torso_quat) if self._tilt_comp else None
            self._plain_ik_t(r, r.com[0] + r.com_vel[0] * dt_ref + x[_jit._X_DC],
                             r.com[1] + r.com_vel[1] * dt_ref + x[_jit._X_DC + 1], meas)
            raise RuntimeError("stabilizer_jit.step failed where the Python IK did not")
        s = st.copy()
        status = self.status
        status["tau_stab"], status["tau_gr"], status["tau_virt"] = s[0:2], s[2:4], s[4:6]
        status["virt_acc"], status["dx"], status["zmp_cmd"] = s[6:8], s[8:10], s[10:12]
        self.dc, self.dcv = s[12:14].copy(), s[14:16].copy()
        status["dc"], status["dcv"] = s[12:14], s[14:16]
        self._q = out
        return JointCommand(out.copy())


class _ScalarReference:
    """A :class:`Reference` as plain floats, with what the 0.5 ms step derives from it alone
    (torso yaw and rotation, support feet, the support polygon); built once per reference."""

    def __init__(self, ref: Reference, stab: Stabilizer):
        self.ref = ref
        self.jit = None               # stabilizer_jit's packed form, made at its first compiled step
        self.t_s = float(ref.t_s)
        self.com = tuple(map(float, ref.com[:3]))
        self.com_vel = tuple(map(float, ref.com_vel[:3]))
        self.zmp = tuple(map(float, ref.zmp[:2]))
        self.l_sole = tuple(map(float, ref.l_sole[:4]))
        self.r_sole = tuple(map(float, ref.r_sole[:4]))
        self.support = float(ref.support)
        self.torso_pitch = float(ref.torso_pitch)
        # the planned torso roll (the mode planner's roll flywheel, seed 001 eqs. 16-18): realised by the
        # IK below as the torso's orientation between the planted soles, i.e. by the hip (and ankle) rolls
        self.torso_roll = float(getattr(ref, "torso_roll", 0.0))
        self.ankle_offset = tuple(map(float, ref.ankle_offset[:2]))
        self.flight = bool(getattr(ref, "flight", False))     # planned flight (support "none")
        self.yaw = math.atan2(math.sin(self.l_sole[3]) + math.sin(self.r_sole[3]),
                              math.cos(self.l_sole[3]) + math.cos(self.r_sole[3]))
        self.R_torso = rpy_t(self.torso_roll, self.torso_pitch, self.yaw)
        # feet for the kinematic error and the polygon (> 0.5 left, < -0.5 right, else both)
        if self.support > 0.5:
            self.feet = (("left", self.l_sole),)
            poly = ((1, self.l_sole),)
        elif self.support < -0.5:
            self.feet = (("right", self.r_sole),)
            poly = ((-1, self.r_sole),)
        else:
            self.feet = (("left", self.l_sole), ("right", self.r_sole))
            poly = ((1, self.l_sole), (-1, self.r_sole))
        # ankle offsets: single support when |support| > 0.5
        self.double = not abs(self.support) > 0.5
        self.ankle_feet = ("L", "R") if self.double else (("L",) if self.support > 0 else ("R",))
        self._stab = stab
        self.swing_blend = stab._swing_blend_weight(self)
        self._single = poly[0] if len(poly) == 1 else None
        if self._single is None:
            # double support: the box spanned by the two foot rectangles (yaws ~ equal when walking)
            yaw = 0.5 * (self.l_sole[3] + self.r_sole[3])
            c, s = self._cs = math.cos(yaw), math.sin(yaw)
            lo, hi = [math.inf, math.inf], [-math.inf, -math.inf]
            for side, f in poly:
                x0, x1, y0, y1 = stab.poly[side]
                fc, fs = math.cos(f[3]), math.sin(f[3])
                for cx in (x0, x1):
                    for cy in (y0, y1):
                        wx, wy = f[0] + fc * cx - fs * cy, f[1] + fs * cx + fc * cy
                        u = (c * wx + s * wy, -s * wx + c * wy)
                        lo = [min(lo[0], u[0]), min(lo[1], u[1])]
                        hi = [max(hi[0], u[0]), max(hi[1], u[1])]
            self._lo, self._hi = lo, hi

    def clamp(self, px: float, py: float) -> tuple:
        """Saturate a world ZMP to the support polygon (foot rectangle or the two feet's box)."""
        if self._single is not None:
            return self._stab._clamp_foot((px, py), *self._single)
        c, s = self._cs
        lo, hi = self._lo, self._hi
        u = min(max(c * px + s * py, lo[0]), hi[0])
        v = min(max(-s * px + c * py, lo[1]), hi[1])
        return c * u - s * v, s * u + c * v
