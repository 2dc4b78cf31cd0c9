"""Footsteps from the walk command, shared by the three gaits (ROS-free).

A *walking frame* F = (x, y, yaw) moves with the command; every step one foot
(alternating) swings to its place ``F + R(yaw) * (0, +-spacing/2)``. The
per-step displacement of F is ``(vx*T, 2*vy*T, 2*wz*T)`` in F's own frame,
where the lateral and turning parts are taken only on the steps of the foot
on the side of the motion (left foot for a left step/turn), so the feet open
then close and never cross. The displacement is limited per step
(``max_step_*``) and its change between steps (``max_step_change_*``: the
acceleration limit).

Timing of step k, starting at ``t_start``, duration T:

* double support ``[t_start, t_lift)``, ``t_lift = t_start + r_ds*T``: the
  ZMP reference moves linearly from the previous support point to the new
  support foot;
* single support ``[t_lift, t_end)``: the swing foot follows
  :func:`swing_pose` (x, y, yaw blended by ``swing_profile``: the smooth trapezoid by default,
  or the quintic; ``(1-cos)/2`` height bump).

Usage::

    fp = FootstepPlanner(config)           # config dict overrides config/footsteps.yaml
    fp.reset(l_sole, r_sole, t_s)          # standing; first step after start_delay_s
    fp.set_command(vx, vy, wz)             # clamped; un-started steps are re-planned
    steps = fp.steps_until(t_end)          # list[Step], generated lazily
    l, r, support = fp.feet_at(t)          # sole poses (x, y, z, yaw) and support (+1 L, -1 R, 0 DS)
    zmp = fp.zmp_reference(ts)             # (n, 2) piecewise-linear ZMP reference

:func:`load_config` is the YAML-defaults + overrides loader the gait modules share.
"""
from __future__ import annotations

import bisect
import copy
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import List, Optional, Tuple

import numpy as np
from nao_sim_bridge.config_util import read_yaml

from nao_gait_nodes import CONFIG_DIR  # noqa: E402  (the package's config/)

LEFT = 1
RIGHT = -1
STAND = 0          # Step.swing of a stand "step" (both feet down; see FootstepPlanner._next_step)


def load_config(name: str, overrides: Optional[dict] = None) -> dict:
    """Defaults from ``config/<name>.yaml`` with ``overrides`` merged in (unknown keys rejected)."""
    path = CONFIG_DIR / f"{name}.yaml"
    if not path.is_file():
        raise ValueError(f"no config file {path}")
    cfg = read_yaml(path) or {}
    if overrides:
        if not isinstance(overrides, dict):
            raise ValueError(f"config for {name} must be a dict, got {type(overrides).__name__}")
        _merge(cfg, overrides, name)
    return cfg


def _merge(base: dict, over: dict, where: str) -> None:
    for k, v in over.items():
        if k not in base:
            raise ValueError(f"unknown {where} config key {k!r}; known: {sorted(base)}")
        if isinstance(base[k], dict) and not base[k] and isinstance(v, dict):
            base[k] = copy.deepcopy(v)      # an empty mapping = overrides for another config file
        elif isinstance(base[k], dict) and isinstance(v, dict):
            _merge(base[k], v, f"{where}.{k}")
        else:
            base[k] = copy.deepcopy(v)


def smooth01(s):
    """Quintic 10s^3 - 15s^4 + 6s^5: 0 -> 1 with zero velocity and acceleration at both ends."""
    s = np.clip(s, 0.0, 1.0)
    return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)


def smooth_trapezoid01(s, ramp: float):
    """0 -> 1 with a smooth trapezoidal speed profile: the speed rises as (1 - cos) over the first
    ``ramp`` of the phase, stays constant, and falls symmetrically over the last ``ramp``
    (zero velocity and acceleration at both ends, ``0 < ramp <= 0.5``).

    Peak speed 1/(1 - ramp) of the mean (the quintic's is 1.875): for a servo on a DC motor's
    torque-speed line tau(w) = tau_s (1 - w/w_0) the acceleration is asked for at low speed, where
    the torque is there, and the cruise speed is lower, where the quintic's peak leaves the motor
    almost no torque (issue 8, i8a)."""
    if not (0.0 < ramp <= 0.5):
        raise ValueError(f"swing_ramp_fraction must be in (0, 0.5], got {ramp}")
    a = ramp
    v = 1.0 / (1.0 - a)                      # cruise speed (mean speed 1)
    if isinstance(s, (float, int)) and not isinstance(s, bool):
        # one phase (the gaits' per-sample calls): the same IEEE operations in scalar math, no
        # 0-d arrays (math.sin gives NumPy's float64 sin bit for bit here; tests/test_footsteps.py)
        u = min(max(float(s), 0.0), 1.0)
        def up1(w):
            return 0.5 * v * (w - a / math.pi * math.sin(math.pi * w / a))
        if u < a:
            return up1(u)
        if u > 1.0 - a:
            return 1.0 - up1(1.0 - u)
        return up1(a) + v * (u - a)
    s = np.clip(np.asarray(s, dtype=float), 0.0, 1.0)
    # position during the up-ramp: v * (u - a/pi * sin(pi u / a)) / 2, u in [0, a]
    def up(u):
        return 0.5 * v * (u - a / np.pi * np.sin(np.pi * u / a))
    x_a = up(a)                              # = v a / 2
    out = np.where(s < a, up(s), np.where(s > 1.0 - a, 1.0 - up(1.0 - s), x_a + v * (s - a)))
    return out if out.ndim else float(out)


SWING_PROFILES = ("quintic", "smooth_trapezoid")


def swing_pose(p_from: np.ndarray, p_to: np.ndarray, phase: float, height_m: float,
               profile: str = "quintic", ramp: float = 0.25) -> np.ndarray:
    """Swing-foot pose (x, y, z, yaw) at ``phase`` in [0, 1] of single support.

    x, y, yaw: ``profile`` blend (``quintic``: :func:`smooth01`; ``smooth_trapezoid``:
    :func:`smooth_trapezoid01` with ``ramp``); z: ``p_from.z + height * (1 - cos 2 pi phase)/2``
    (apex at 0.5, zero vertical velocity at lift-off and touch-down) plus the blend of the end heights.
    """
    return swing_pose_between(p_from, swing_constants(p_from, p_to), phase, height_m, profile, ramp)


def swing_constants(p_from: np.ndarray, p_to: np.ndarray) -> tuple:
    """What :func:`swing_pose` needs of a step's two poses besides the phase: (p_to - p_from, the
    yaw change wrapped to (-pi, pi]). A step computes them once (FootstepPlanner.feet_at)."""
    return p_to - p_from, np.arctan2(np.sin(p_to[3] - p_from[3]), np.cos(p_to[3] - p_from[3]))


def swing_pose_between(p_from: np.ndarray, consts: tuple, phase: float, height_m: float,
                       profile: str = "quintic", ramp: float = 0.25) -> np.ndarray:
    """:func:`swing_pose` from ``p_from`` and the step's :func:`swing_constants`."""
    phase = float(np.clip(phase, 0.0, 1.0))
    if profile == "quintic":
        s = smooth01(phase)
    elif profile == "smooth_trapezoid":
        s = smooth_trapezoid01(phase, ramp)
    else:
        raise ValueError(f"swing profile must be one of {SWING_PROFILES}, got {profile!r}")
    delta, dyaw = consts
    out = p_from + s * delta
    out[3] = p_from[3] + s * dyaw
    out[2] += height_m * 0.5 * (1.0 - math.cos(2.0 * math.pi * phase))
    return out


@dataclass
class Step:
    """One step: ``swing`` foot (+1 left, -1 right) moves ``from_pose`` -> ``to_pose``."""
    index: int
    swing: int
    t_start: float
    t_lift: float
    t_end: float
    from_pose: np.ndarray      # (4,) swing foot at lift-off
    to_pose: np.ndarray        # (4,) swing foot at touch-down
    support_pose: np.ndarray   # (4,) the standing foot
    frame: np.ndarray          # (3,) walking frame x, y, yaw after this step
    disp: np.ndarray           # (3,) frame displacement of this step (local dx, dy, dyaw)
    # swing_constants(from_pose, to_pose), derived once when the step is made (the planner never
    # changes a step's poses; dataclasses.replace(step, to_pose=...) derives them again)
    swing_consts: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        self.swing_consts = swing_constants(self.from_pose, self.to_pose)

    @property
    def support(self) -> int:
        return -self.swing


def _t_start(step: Step) -> float:
    """Bisection key of the planner's time-ordered step list."""
    return step.t_start


class FootstepPlanner:
    """Alternating footsteps from (vx, vy, wz) with step-size and acceleration limits."""

    def __init__(self, config: Optional[dict] = None):
        self.cfg = load_config("footsteps", config)
        c = self.cfg
        self.T = float(c["step_duration_s"])
        self.r_ds = float(c["double_support_ratio"])
        if self.T <= 0 or not (0.0 <= self.r_ds < 1.0):
            raise ValueError("step_duration_s must be > 0 and double_support_ratio in [0, 1)")
        self.T_ds = self.r_ds * self.T
        self.half_spacing = 0.5 * float(c["foot_spacing_y_m"])
        self.height = float(c["swing_height_m"])
        self.profile = str(c["swing_profile"])
        self.ramp = float(c["swing_ramp_fraction"])
        if self.profile not in SWING_PROFILES:
            raise ValueError(f"swing_profile must be one of {SWING_PROFILES}, got {self.profile!r}")
        if self.profile == "smooth_trapezoid":
            smooth_trapezoid01(0.5, self.ramp)          # checks the ramp fraction
        self._cmd = np.zeros(3)
        self._steps: List[Step] = []
        self._l0 = self._r0 = None
        self._t0 = 0.0

    # ------------------------------------------------------------------ setup
    def reset(self, l_sole, r_sole, t_s: float) -> None:
        """Stand on ``l_sole``/``r_sole`` (x, y, z, yaw); the first step starts at t_s + start_delay_s."""
        l = np.asarray(l_sole, dtype=float).reshape(-1)
        r = np.asarray(r_sole, dtype=float).reshape(-1)
        if l.shape != (4,) or r.shape != (4,):
            raise ValueError("l_sole and r_sole must be (x, y, z, yaw)")
        self._l0, self._r0 = l.copy(), r.copy()
        mid = 0.5 * (l + r)
        yaw = np.arctan2(np.sin(l[3]) + np.sin(r[3]), np.cos(l[3]) + np.cos(r[3]))
        self._frame0 = np.array([mid[0], mid[1], yaw])
        self._ground_z = mid[2]
        self._t0 = float(t_s)
        self._t_first = float(t_s) + float(self.cfg["start_delay_s"])
        self._steps = []

    def set_command(self, vx: float, vy: float, wz: float) -> np.ndarray:
        """Set the walk command (clamped to the max_* limits); returns the clamped command."""
        v = np.array([vx, vy, wz], dtype=float)
        if not np.all(np.isfinite(v)):
            raise ValueError(f"walk command must be finite, got {v}")
        c = self.cfg
        lim = np.array([c["max_vx_mps"], c["max_vy_mps"], c["max_wz_radps"]], dtype=float)
        v = np.clip(v, -lim, lim)
        if not np.array_equal(v, self._cmd):
            self._cmd = v
            self._drop_unstarted(self._t_now)
        return v.copy()

    @property
    def command(self) -> np.ndarray:
        return self._cmd.copy()

    _t_now = -np.inf

    def set_time(self, t_s: float) -> None:
        """Tell the planner the current time (steps starting after it may be re-planned)."""
        self._t_now = float(t_s)

    def _drop_unstarted(self, t_now: float) -> None:
        self._steps = [s for s in self._steps if s.t_start <= t_now]

    # ------------------------------------------------------------------ steps
    def _next_step(self) -> Step:
        c = self.cfg
        if self._l0 is None:
            raise ValueError("FootstepPlanner.reset() must be called first")
        standing = not self._steps or self._steps[-1].swing == STAND
        if self._steps:
            prev = self._steps[-1]
            k, t0 = prev.index + 1, prev.t_end
            frame, prev_disp = prev.frame, prev.disp
        else:
            k, t0 = 0, self._t_first
            frame, prev_disp = self._frame0, np.zeros(3)
        if standing:
            feet = ({LEFT: self._l0.copy(), RIGHT: self._r0.copy()} if not self._steps else
                    {LEFT: prev.from_pose.copy(), RIGHT: prev.support_pose.copy()})
            # first swing: the foot on the side of the lateral/turning motion, else the left
            swing = int(np.sign(self._cmd[1]) or np.sign(self._cmd[2]) or LEFT)
            prev_disp = np.zeros(3)
        else:
            swing = -prev.swing
            feet = {prev.swing: prev.to_pose, prev.support: prev.support_pose}
        T = self.T
        # stop: a zero command once the feet stand side by side (the last step did not move the
        # frame, or nothing was walked yet) gives stand "steps": both feet down, the ZMP to their
        # midpoint over one step duration and held there (the preview controller brings the CoM
        # to rest above it). A new command starts walking at the end of the current one.
        if not np.any(self._cmd) and (standing or not np.any(prev.disp)):
            step = Step(index=k, swing=STAND, t_start=t0, t_lift=t0 + T, t_end=t0 + T,
                        from_pose=np.array(feet[LEFT], dtype=float), to_pose=np.array(feet[LEFT], dtype=float),
                        support_pose=np.array(feet[RIGHT], dtype=float), frame=frame.copy(), disp=np.zeros(3))
            self._steps.append(step)
            return step
        vx, vy, wz = self._cmd
        want = np.array([vx * T,
                         2.0 * vy * T if np.sign(vy) == swing else 0.0,
                         2.0 * wz * T if np.sign(wz) == swing else 0.0])
        lim = np.array([c["max_step_x_m"], c["max_step_y_m"], c["max_step_yaw_rad"]], dtype=float)
        dlim = np.array([c["max_step_change_x_m"], c["max_step_change_y_m"],
                         c["max_step_change_yaw_rad"]], dtype=float)
        want = np.clip(want, -lim, lim)
        # acceleration limit on x (same-direction component), lateral/yaw against the last
        # displacement of the same kind (they alternate with zero steps)
        ref = prev_disp.copy()
        if self._steps and len(self._steps) >= 2:
            ref[1:] = self._steps[-2].disp[1:]
        disp = ref + np.clip(want - ref, -dlim, dlim)
        ca, sa = np.cos(frame[2]), np.sin(frame[2])
        new_frame = np.array([frame[0] + ca * disp[0] - sa * disp[1],
                              frame[1] + sa * disp[0] + ca * disp[1],
                              frame[2] + disp[2]])
        cb, sb = np.cos(new_frame[2]), np.sin(new_frame[2])
        off = swing * self.half_spacing
        to = np.array([new_frame[0] - sb * off, new_frame[1] + cb * off, self._ground_z, new_frame[2]])
        step = Step(index=k, swing=swing, t_start=t0, t_lift=t0 + self.T_ds, t_end=t0 + T,
                    from_pose=np.array(feet[swing], dtype=float), to_pose=to,
                    support_pose=np.array(feet[-swing], dtype=float), frame=new_frame, disp=disp)
        self._steps.append(step)
        return step

    def steps_until(self, t_end: float) -> List[Step]:
        """All planned steps that start before ``t_end`` (generated with the current command)."""
        if self._l0 is None:
            raise ValueError("FootstepPlanner.reset() must be called first")
        self._generate_until(t_end)
        # the steps are in time order (each starts where the one before ends), so the ones that
        # start before t_end are a prefix: found by bisection, not by a scan of the whole run
        return self._steps[:bisect.bisect_left(self._steps, t_end, key=_t_start)]

    def _generate_until(self, t_end: float) -> None:
        """Plan steps (with the current command) until one ends at or after ``t_end``."""
        while not self._steps or self._steps[-1].t_end < t_end:
            self._next_step()

    def step_at(self, t: float) -> Optional[Step]:
        """The step whose interval contains ``t`` (None while still standing): the last one that
        starts at or before ``t``."""
        if t < self._t_first:
            return None
        if self._l0 is None:
            raise ValueError("FootstepPlanner.reset() must be called first")
        self._generate_until(t + 1e-9)
        k = bisect.bisect_right(self._steps, t, key=_t_start) - 1
        return self._steps[k] if k >= 0 else None

    # ------------------------------------------------------------------ samples
    def feet_at(self, t: float) -> Tuple[np.ndarray, np.ndarray, int]:
        """Sole poses (x, y, z, yaw) of the left and right foot at ``t``, and support (+1/-1/0)."""
        s = self.step_at(t)
        if s is None:
            return self._l0.copy(), self._r0.copy(), 0
        if s.swing == STAND:
            return s.from_pose.copy(), s.support_pose.copy(), 0
        if t < s.t_lift:
            swing_p, support = s.from_pose.copy(), 0
        else:
            phase = (t - s.t_lift) / max(s.t_end - s.t_lift, 1e-12)
            swing_p = swing_pose_between(s.from_pose, s.swing_consts, phase, self.height, self.profile, self.ramp)
            support = s.support
        if s.swing == LEFT:
            return swing_p, s.support_pose.copy(), support
        return s.support_pose.copy(), swing_p, support

    def zmp_point(self, foot_pose: np.ndarray, side: int) -> np.ndarray:
        """ZMP reference point inside a foot: sole origin + (zmp_offset_x, inward offset)."""
        dx = float(self.cfg["zmp_offset_x_m"])
        dy = -side * float(self.cfg["zmp_offset_in_m"])
        c, s = np.cos(foot_pose[3]), np.sin(foot_pose[3])
        return np.array([foot_pose[0] + c * dx - s * dy, foot_pose[1] + s * dx + c * dy])

    def zmp_reference(self, ts) -> np.ndarray:
        """Piecewise-linear ZMP reference (n, 2): between the feet while standing, on the
        support foot in single support, linear from the previous support point in double support."""
        ts = np.atleast_1d(np.asarray(ts, dtype=float))
        out = np.empty((len(ts), 2))
        if len(ts) == 0:
            return out
        steps = self.steps_until(float(ts.max()) + 1e-9)
        mid = 0.5 * (self.zmp_point(self._l0, LEFT) + self.zmp_point(self._r0, RIGHT))
        # only the steps from the one before the step at min(ts) on are needed (a step's reference
        # starts from its predecessor's support point): a window, not the whole run's steps
        t_min = float(ts.min())
        first = max(bisect.bisect_right(steps, t_min, key=_t_start) - 2, 0) if math.isfinite(t_min) else 0
        window = steps[first:]
        if not window:                      # every sample before the first step
            out[:] = mid
            return out
        starts = np.array([s.t_start for s in window])
        # support point of each step and the one before it
        sup = [self.zmp_point(s.support_pose, s.support) if s.swing != STAND else
               0.5 * (self.zmp_point(s.from_pose, LEFT) + self.zmp_point(s.support_pose, RIGHT)) for s in window]
        ks = np.searchsorted(starts, ts, side="right") - 1      # index into window
        # per sample: the support point P of its step and the point Q it starts from (mid before
        # the first step); in a double support that has a duration, Q + a (P - Q), a = the fraction
        # of it elapsed; else P. Whole columns at once, the same operations per element as a loop.
        pts = np.vstack([mid[None, :], np.asarray(sup)])        # row 0: mid; row k + 1: sup[k]
        before = ks < 0                                          # before the first step (first == 0)
        kk = np.where(before, 0, ks)
        P = pts[kk + 1]
        Q = pts[kk]       # sup[k - 1], or mid for the run's first step (k == 0 only when first == 0)
        t_st = starts[kk]
        t_li = np.array([s.t_lift for s in window])[kk]
        ramp = ~before & (ts < t_li) & (t_li > t_st)   # (before: mid; a -inf sample would give nan * 0 here)
        a = (ts[ramp] - t_st[ramp]) / (t_li[ramp] - t_st[ramp])
        out[:] = P
        out[ramp] = Q[ramp] + a[:, None] * (P[ramp] - Q[ramp])
        out[before] = mid
        return out
