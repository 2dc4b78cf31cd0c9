"""Heading hold for every gait (ROS-free): the walk keeps the heading the command implies.

psi_ref(t) = psi_0 + integral of the commanded turn rate wz; the gait is commanded
wz + k_psi * wrap(psi_ref - psi_f), with psi_f the IMU torso yaw low-passed over ``filter_tau_s``
(the torso wobbles in yaw every step). Parameters: ``config/heading_hold.yaml``. While the command
is zero nothing is corrected (the robot stands; a stand must not turn on the spot).
"""
from __future__ import annotations

import math
from typing import Optional

from .footsteps import load_config


def wrap(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))


class HeadingHold:
    def __init__(self, config: Optional[dict] = None):
        self.cfg = load_config("heading_hold", config)
        for k in ("k_psi_per_s", "max_correction_radps", "filter_tau_s"):
            v = float(self.cfg[k])
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"heading_hold.{k} must be finite and >= 0, got {v!r}")
        self.psi_ref: Optional[float] = None
        self.psi_f: Optional[float] = None
        self._t: Optional[float] = None
        self.correction = 0.0

    def reset(self, psi0: float) -> None:
        self.psi_ref = float(psi0)
        self.psi_f = float(psi0)
        self._t = None
        self.correction = 0.0

    def __call__(self, t_s: float, wz_cmd: float, psi_imu: float, walking: bool) -> float:
        """The turn rate to command at ``t_s`` [rad/s] for a commanded ``wz_cmd`` and IMU yaw."""
        if self.psi_ref is None:
            self.reset(psi_imu)
        dt = 0.0 if self._t is None else max(float(t_s) - self._t, 0.0)
        self._t = float(t_s)
        tau = float(self.cfg["filter_tau_s"])
        a = 1.0 if tau == 0 else 1.0 - math.exp(-dt / tau)
        self.psi_f = wrap(self.psi_f + a * wrap(psi_imu - self.psi_f))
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
