"""Heading hold for every gait (ROS-free): the walk keeps the heading the command implies.

psi_ref(t) = psi_0 + integral of the commanded turn rate wz; the gait is commanded
wz + k_psi * wrap(psi_ref - psi_f), with psi_f the IMU torso yaw low-passed over ``filter_tau_s``
(the torso wobbles in yaw every step). The filter predicts with the commanded turn rate
(psi_f += wz dt, then psi_f += a wrap(psi_imu - psi_f), a = 1 - exp(-dt / tau)), so it filters the
deviation from the commanded heading only: a plain low-pass lags a turn at wz by wz * tau (5.2 deg
at 0.3 rad/s and tau 0.3 s), which the loop then "corrects" into an over-turn (issue 8 p8y).
Straight (wz = 0) it is the plain low-pass, bit for bit. Parameters: ``config/heading_hold.yaml``.
While the command is zero nothing is corrected (the robot stands; a stand must not turn on the spot).
"""
from __future__ import annotations

import math
from typing import Optional

from nao_gait_nodes.gaits.footsteps import load_config


def wrap(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))


class HeadingHold:
    def __init__(self, config: Optional[dict] = None, gait: str = ""):
        self.cfg = load_config("heading_hold", config)
        for k in ("k_psi_per_s", "max_correction_radps", "filter_tau_s"):
            v = float(self.cfg[k])
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"heading_hold.{k} must be finite and >= 0, got {v!r}")
        self.psi_ref: Optional[float] = None
        self.psi_f: Optional[float] = None
        self._t: Optional[float] = None
        self.correction = 0.0
        line = dict(self.cfg["line_hold"])
        per_gait = line.pop("per_gait", None) or {}
        for k, v in (per_gait.get(gait) or {}).items():
            if k not in line:
                raise ValueError(f"unknown heading_hold.line_hold.per_gait.{gait} key {k!r}")
            line[k] = v
        self.line = LineHold(line)

    def reset(self, psi0: float) -> None:
        self.psi_ref = float(psi0)
        self.psi_f = float(psi0)
        self._t = None
        self.correction = 0.0
        self.line.reset()

    def command(self, t_s: float, vx: float, vy: float, wz: float, state, walking: bool) -> tuple:
        """Heading hold then line hold: the (vx, vy, wz) to command at ``t_s`` for the commanded one."""
        wz_out = self(t_s, wz, float(state.torso_rpy[2]), walking)
        # the odometry runs on every plan; a zero or turning command restarts the line
        vx_out, vy_out = self.line(t_s, vx, vy, wz, self.psi_ref, self.psi_f, state)
        return vx_out, vy_out, wz_out

    def __call__(self, t_s: float, wz_cmd: float, psi_imu: float, walking: bool) -> float:
        """The turn rate to command at ``t_s`` [rad/s] for a commanded ``wz_cmd`` and IMU yaw."""
        if self.psi_ref is None:
            self.reset(psi_imu)
        dt = 0.0 if self._t is None else max(float(t_s) - self._t, 0.0)
        self._t = float(t_s)
        tau = float(self.cfg["filter_tau_s"])
        a = 1.0 if tau == 0 else 1.0 - math.exp(-dt / tau)
        pred = self.psi_f + wz_cmd * dt            # the commanded turn: no filter lag in a turn
        self.psi_f = wrap(pred + a * wrap(psi_imu - pred))
        if not walking:
            # standing: the reference follows the robot (a new walk keeps the heading it starts with)
            self.psi_ref = self.psi_f
            self.correction = 0.0
            return wz_cmd
        self.psi_ref = wrap(self.psi_ref + wz_cmd * dt)
        if not self.cfg["enabled"]:
            return wz_cmd
        lim = float(self.cfg["max_correction_radps"])
        self.correction = max(-lim, min(lim, float(self.cfg["k_psi_per_s"]) * wrap(self.psi_ref - self.psi_f)))
        return wz_cmd + self.correction


class LegOdometry:
    """Leg odometry from the robot's own sensors (joint encoders, FSR, IMU), never ground truth.

    The support sole (the foot carrying more FSR load) is assumed not to slip: its position in the
    odometry frame is held while it supports. Each sole's position relative to the torso is
    p_w = R_imu · p_fk (leg FK in the torso frame, ``LegKinematics.fk``, rotated by the IMU roll,
    pitch, yaw). Then torso = anchor - R_imu p_fk(support) and the other sole = torso +
    R_imu p_fk(other). At a support switch the new support sole is anchored where FK put it.
    The frame: origin at the first support sole; x, y horizontal, aligned with the IMU yaw frame.
    """

    def __init__(self, min_support_force_n: float, kinematics=None):
        from nao_gait_nodes.control.kinematics import LegKinematics   # lazy: the heading hold alone needs no kinematics
        self.kin = kinematics or LegKinematics()
        self.min_force = float(min_support_force_n)
        self.support: Optional[str] = None
        self.anchor = None
        self.soles = None     # {"left": (3,), "right": (3,)} in the odometry frame

    def update(self, joint_pos, fsr, torso_rpy):
        import numpy as np
        from nao_gait_nodes.control.kinematics import LEG_SLOTS, rpy_matrix
        q = np.asarray(joint_pos, float)
        f = np.asarray(fsr, float)
        R = rpy_matrix(*(float(a) for a in torso_rpy))
        rel = {s: R @ self.kin.fk(s, q[LEG_SLOTS[s]])[0] for s in ("left", "right")}
        fl, fr = float(f[:4].sum()), float(f[4:8].sum())
        if fl + fr >= self.min_force:
            sup = "left" if fl >= fr else "right"
        else:
            sup = self.support or "left"
        if self.support is None:
            self.support, self.anchor = sup, rel[sup] - rel[sup]      # origin at the first support sole
        elif sup != self.support:
            torso = self.anchor - rel[self.support]
            self.support, self.anchor = sup, torso + rel[sup]
        torso = self.anchor - rel[self.support]
        self.soles = {s: torso + rel[s] for s in rel}
        return self.soles


class LineHold:
    """Line hold: keeps the odometry midpoint of the soles on the straight line the command implies.

    The line starts where the midpoint is when a straight command (wz = 0, (vx, vy) != 0) begins and
    runs along the commanded direction rotated by the heading reference psi_ref of
    :class:`HeadingHold`. e_perp = (m - m_0) · n, n the line's left normal; the command gets
    v_corr = -k_line e_perp n (clipped to ``max_correction_mps``), rotated into the body frame by
    the filtered IMU yaw. Turning or standing commands restart the line (nothing to hold).
    Parameters: ``line_hold`` in ``config/heading_hold.yaml``.
    """

    def __init__(self, cfg: dict):
        self.cfg = dict(cfg)
        for k in ("k_line_per_s", "max_correction_mps", "filter_tau_s", "min_support_force_n"):
            v = float(self.cfg[k])
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"heading_hold.line_hold.{k} must be finite and >= 0, got {v!r}")
        self.odo = LegOdometry(self.cfg["min_support_force_n"]) if self.cfg["enabled"] else None
        self.reset()

    def reset(self) -> None:
        self.m_f = None          # filtered sole midpoint (x, y) in the odometry frame
        self.origin = None       # line start (x, y)
        self._line_cmd = None    # the (vx, vy) the line was started for
        self._t: Optional[float] = None
        self.e_perp = 0.0
        self.correction = (0.0, 0.0)

    def __call__(self, t_s: float, vx: float, vy: float, wz: float, psi_ref: float, psi_f: float,
                 state) -> tuple:
        """The (vx, vy) to command [m/s, body frame] for the commanded (vx, vy, wz)."""
        if self.odo is None:
            return vx, vy
        soles = self.odo.update(state.joint_pos, state.fsr, state.torso_rpy)
        m = 0.5 * (soles["left"][:2] + soles["right"][:2])
        dt = 0.0 if self._t is None else max(float(t_s) - self._t, 0.0)
        self._t = float(t_s)
        tau = float(self.cfg["filter_tau_s"])
        a = 1.0 if (tau == 0 or self.m_f is None) else 1.0 - math.exp(-dt / tau)
        self.m_f = m.copy() if self.m_f is None else self.m_f + a * (m - self.m_f)
        speed = math.hypot(vx, vy)
        if wz != 0.0 or speed == 0.0:
            self.origin, self._line_cmd = None, None
            self.e_perp, self.correction = 0.0, (0.0, 0.0)
            return vx, vy
        if self.origin is None or self._line_cmd != (vx, vy):
            self.origin, self._line_cmd = self.m_f.copy(), (vx, vy)
        c, s = math.cos(psi_ref), math.sin(psi_ref)
        ux, uy = (c * vx - s * vy) / speed, (s * vx + c * vy) / speed   # line direction, odometry frame
        nx, ny = -uy, ux
        d = self.m_f - self.origin
        self.e_perp = float(d[0] * nx + d[1] * ny)
        lim = float(self.cfg["max_correction_mps"])
        v = max(-lim, min(lim, -float(self.cfg["k_line_per_s"]) * self.e_perp))
        wx, wy = v * nx, v * ny                                           # odometry frame
        cf, sf = math.cos(psi_f), math.sin(psi_f)
        bx, by = cf * wx + sf * wy, -sf * wx + cf * wy                    # body frame
        self.correction = (bx, by)
        return vx + bx, vy + by
