"""Validation of commands from outside the bridge (ROS-free).

A command from an external controller is checked before it reaches the
servos: unknown joint names, NaN/inf, arrays of the wrong length and values
outside the joint range are rejected or clamped, each with a reason that the
bridge counts and reports on ``/diagnostics``. A rejected command changes
nothing: the simulation keeps the last valid target.
"""
from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field
from typing import Dict, Optional, Sequence, Tuple

import numpy as np


@dataclass
class Verdict:
    """Outcome of validating one command."""
    accepted: bool
    values: Optional[np.ndarray] = None        # full 26-vector to apply when accepted
    reason: str = ""                           # why rejected, or what was clamped
    clamped: Tuple[str, ...] = ()


@dataclass
class CommandValidator:
    """Checks joint-space commands against the joint names and ranges.

    joint_names: the accepted names, in the order of the full vector.
    lower, upper: range of each joint (same order).
    clamp_out_of_range: clamp values outside the range (counted) instead of
    rejecting the whole message.
    """
    joint_names: Sequence[str]
    lower: np.ndarray
    upper: np.ndarray
    clamp_out_of_range: bool = True
    counts: Counter = field(default_factory=Counter)

    def __post_init__(self):
        self._index: Dict[str, int] = {n: i for i, n in enumerate(self.joint_names)}
        self.lower = np.asarray(self.lower, dtype=float)
        self.upper = np.asarray(self.upper, dtype=float)

    def _reject(self, kind: str, detail: str) -> Verdict:
        self.counts[kind] += 1
        return Verdict(False, reason=f"{kind}: {detail}")

    def check(self, names: Sequence[str], values: Sequence[float], current: np.ndarray,
              lower: Optional[np.ndarray] = None, upper: Optional[np.ndarray] = None) -> Verdict:
        """Validate a (names, values) command; joints not named keep ``current``.

        ``lower``/``upper`` override the joint ranges (for stiffness: 0..1).
        Empty ``names`` with a full-length ``values`` means JOINT order.
        """
        lo = self.lower if lower is None else lower
        hi = self.upper if upper is None else upper
        names = list(names)
        values = list(values)
        if not names:
            if len(values) != len(self.joint_names):
                return self._reject("wrong_length", f"{len(values)} values without names; "
                                    f"expected {len(self.joint_names)} in contract order")
            names = list(self.joint_names)
        if len(names) != len(values):
            return self._reject("wrong_length", f"{len(names)} names but {len(values)} values")
        if len(set(names)) != len(names):
            return self._reject("duplicate_joint", "a joint is named twice")
        unknown = [n for n in names if n not in self._index]
        if unknown:
            return self._reject("unknown_joint", f"{unknown[:3]} (known: {list(self.joint_names)[:3]}...)")
        arr = np.asarray(values, dtype=float)
        bad = [n for n, v in zip(names, arr) if not math.isfinite(v)]
        if bad:
            return self._reject("not_finite", f"NaN/inf for {bad[:3]}")
        out = np.array(current, dtype=float)
        idx = np.fromiter((self._index[n] for n in names), dtype=int, count=len(names))
        clipped = np.clip(arr, lo[idx], hi[idx])
        off = np.flatnonzero(clipped != arr)
        clamped = tuple(names[i] for i in off)
        if clamped:
            if not self.clamp_out_of_range:
                return self._reject("out_of_range", f"{clamped[:3]} outside the joint range")
            self.counts["clamped_out_of_range"] += 1
        out[idx] = clipped
        self.counts["accepted"] += 1
        return Verdict(True, out, reason=(f"clamped {clamped[:3]}" if clamped else ""), clamped=clamped)


# =====================================================================================
# Messages between the tiers and from outside clients (ROS-free: the checks read
# message attributes, they import no message class). Each check raises
# :class:`Rejected` (a ValueError) with a kind that the nodes count on /diagnostics and
# report in a ``rejected_command`` event; a message that passes is safe to use.
# The limits live in config/validation.yaml (see :func:`load_limits`).
# =====================================================================================
from pathlib import Path as _Path

_LIMITS_YAML = _Path(__file__).resolve().parent / "config" / "validation.yaml"


class Rejected(ValueError):
    """A message that fails validation: ``kind`` (a short counter name) and a reason."""

    def __init__(self, kind: str, detail: str):
        super().__init__(f"{kind}: {detail}")
        self.kind = kind


def load_limits(path: Optional[str] = None, overrides: Optional[dict] = None) -> dict:
    """The validation limits: config/validation.yaml (or ``path``), updated by ``overrides``;
    every value must be a positive finite number."""
    import yaml
    p = _Path(path) if path else _LIMITS_YAML
    with open(p, encoding="utf-8") as f:
        lim = dict(yaml.safe_load(f) or {})
    for k, v in (overrides or {}).items():
        if k not in lim:
            raise ValueError(f"unknown validation limit {k!r}; known: {sorted(lim)}")
        lim[k] = v
    for k, v in lim.items():
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
            raise ValueError(f"validation limit {k} must be a positive finite number, got {v!r}")
    return lim


def stamp_ns(msg) -> int:
    """``msg.header.stamp`` as integer nanoseconds; a message without a valid header is rejected."""
    try:
        st = msg.header.stamp
        sec, nsec = int(st.sec), int(st.nanosec)
    except (AttributeError, TypeError, ValueError):
        raise Rejected("no_header", f"{type(msg).__name__} has no header stamp") from None
    if sec < 0 or not 0 <= nsec < 1_000_000_000:
        raise Rejected("bad_stamp", f"stamp sec={sec} nanosec={nsec}")
    return sec * 1_000_000_000 + nsec


def check_stamp_window(ns: int, current_ns: int, window_s: float, what: str = "stamp") -> None:
    """A stamp must lie within ``window_s`` of the current cycle's sim time ``current_ns``."""
    if abs(ns - current_ns) > window_s * 1e9:
        raise Rejected("stamp_out_of_window", f"{what} {ns * 1e-9:.6f} s is more than {window_s} s "
                       f"from the current cycle {current_ns * 1e-9:.6f} s")


def _finite(values, what: str) -> None:
    for v in values:
        if not math.isfinite(v):
            raise Rejected("not_finite", f"{what} holds NaN/inf")


def _bounded(values, bound: float, what: str) -> None:
    for v in values:
        if not abs(v) <= bound:        # NaN fails too
            raise Rejected("out_of_limits", f"{what} = {v!r} outside +-{bound}")


def _vec3(v):
    return (v.x, v.y, v.z)


def check_trajectory(msg, frames: Sequence[str], lim: dict, allow_nan: bool = False,
                     min_points: int = 1) -> None:
    """A MultiDOFJointTrajectory in the layout of ``frames``: names, point count, one transform and
    one velocity per frame (accelerations: none or one per frame); no inf anywhere, NaN only where
    ``allow_nan`` (the codec's "not modelled", checked field by field by :func:`check_plan_arrays`);
    positions, velocities and accelerations within the limits."""
    try:
        names = list(msg.joint_names)
        points = list(msg.points)
    except (AttributeError, TypeError):
        raise Rejected("bad_layout", f"{type(msg).__name__} is not a trajectory") from None
    if names != list(frames):
        raise Rejected("bad_layout", f"joint_names must be {list(frames)}, got {names[:8]}")
    n_max = int(lim["trajectory_points_max"])
    if not min_points <= len(points) <= n_max:
        raise Rejected("wrong_length", f"{len(points) or 'no'} points (allowed {min_points}..{n_max})")
    nf = len(frames)
    rows, acc_rows = [], []
    for p in points:
        tfs, vels, accs = p.transforms, p.velocities, p.accelerations
        if len(tfs) != nf or len(vels) != nf or len(accs) not in (0, nf):
            raise Rejected("wrong_length", f"a point has {len(tfs)} transforms, {len(vels)} velocities, "
                           f"{len(accs)} accelerations; expected {nf}, {nf}, 0 or {nf}")
        for t, v in zip(tfs, vels):
            tr, q, li, an = t.translation, t.rotation, v.linear, v.angular
            rows.append((tr.x, tr.y, tr.z, q.w, q.x, q.y, q.z, li.x, li.y, li.z, an.x, an.y, an.z))
        for a in accs:
            acc_rows.append((a.linear.x, a.linear.y, a.linear.z, a.angular.x, a.angular.y, a.angular.z))
    vals = np.array(rows, dtype=float).reshape(-1, 13)
    bounds = np.array([lim["position_abs_max_m"]] * 3 + [1.0 + 1e-9] * 4 + [lim["velocity_abs_max"]] * 6,
                      dtype=float)
    _check_block(vals, bounds, allow_nan, frames, ("translation",) * 3 + ("rotation",) * 4
                 + ("velocity",) * 6)
    if acc_rows:
        acc = np.array(acc_rows, dtype=float)
        _check_block(acc, np.full(6, float(lim["acceleration_abs_max"])), allow_nan, frames,
                     ("acceleration",) * 6)


def _check_block(vals: np.ndarray, bounds: np.ndarray, allow_nan: bool, frames, parts) -> None:
    nan = np.isnan(vals)
    bad = ~np.isfinite(vals) & ~(nan if allow_nan else False)
    if bad.any():
        r, c = np.argwhere(bad)[0]
        raise Rejected("not_finite", f"frame {frames[r % len(frames)]} {parts[c]} holds NaN/inf")
    over = ~(np.abs(np.where(nan, 0.0, vals)) <= bounds)
    if over.any():
        r, c = np.argwhere(over)[0]
        raise Rejected("out_of_limits", f"frame {frames[r % len(frames)]} {parts[c]} = {vals[r, c]!r} "
                       f"outside +-{bounds[c]:g}")


def check_plan_arrays(required: Dict[str, np.ndarray], optional: Dict[str, np.ndarray]) -> None:
    """Decoded trajectory fields: every ``required`` array finite; every ``optional`` one (NaN =
    "not modelled") NaN in every entry or in none."""
    for name, a in required.items():
        if not np.all(np.isfinite(a)):
            raise Rejected("not_finite", f"trajectory field {name} holds NaN/inf")
    for name, a in optional.items():
        nan = np.isnan(a)
        if nan.any() and not nan.all():
            raise Rejected("not_finite", f"trajectory field {name} is NaN in some entries only")


def plan_sample_times(msg, lim: dict, time_slot: Tuple[int, str, str]) -> list:
    """The sample times carried at ``time_slot`` = (frame index, 'linear', 'y') of each point;
    they must increase strictly and lie within the window of the header stamp."""
    i, field_, comp = time_slot
    ts = [getattr(getattr(p.velocities[i], field_), comp) for p in msg.points]
    ns = stamp_ns(msg)
    horizon = float(lim["trajectory_horizon_max_s"])
    for a, b in zip(ts, ts[1:]):
        if not b > a:
            raise Rejected("bad_times", "sample times must increase strictly")
    for t in (ts[0], ts[-1]):
        if not -horizon <= t - ns * 1e-9 <= horizon:
            raise Rejected("stamp_out_of_window", f"sample time {t:.6f} s more than {horizon} s "
                           f"from the stamp {ns * 1e-9:.6f} s")
    return ts


def check_support(values, what: str = "support") -> None:
    """Support phase: +1 left, -1 right, 0 double, or in between while the gait blends."""
    for v in values:
        if not -1.0 <= v <= 1.0:
            raise Rejected("out_of_limits", f"{what} = {v!r} outside [-1, 1]")


def check_joint_state(msg, names: Sequence[str], fields: Sequence[str], bound: float, what: str) -> None:
    """A full sensor JointState: exactly ``names`` and, per field, one finite value per name."""
    got = list(msg.name)
    if got != list(names):
        raise Rejected("bad_layout", f"{what}: names must be the {len(names)} contract names in order")
    for f in fields:
        vals = list(getattr(msg, f))
        if len(vals) != len(names):
            raise Rejected("wrong_length", f"{what}: {len(vals)} {f} values for {len(names)} names")
        _finite(vals, f"{what} {f}")
        _bounded(vals, bound, f"{what} {f}")


def check_imu(msg, lim: dict) -> None:
    q = msg.orientation
    quat = (q.w, q.x, q.y, q.z)
    rates = _vec3(msg.angular_velocity)
    acc = _vec3(msg.linear_acceleration)
    _finite(quat + rates + acc, "imu")
    if abs(math.sqrt(sum(x * x for x in quat)) - 1.0) > float(lim["quaternion_norm_tol"]):
        raise Rejected("out_of_limits", "imu orientation is not a unit quaternion")
    _bounded(rates, float(lim["gyro_abs_max_radps"]), "imu angular velocity")
    _bounded(acc, float(lim["accel_abs_max_mps2"]), "imu linear acceleration")


def check_fsr_cells(msg, cells: Sequence[str], lim: dict) -> None:
    if list(msg.name) != list(cells):
        raise Rejected("bad_layout", f"fsr cells: names must be {list(cells)}")
    vals = list(msg.effort)
    if len(vals) != len(cells):
        raise Rejected("wrong_length", f"fsr cells: {len(vals)} values for {len(cells)} cells")
    _finite(vals, "fsr cells")
    for v in vals:
        if not 0.0 <= v <= float(lim["fsr_cell_max_N"]):
            raise Rejected("out_of_limits", f"fsr cell {v!r} N outside [0, {lim['fsr_cell_max_N']}]")


def check_cmd_vel(vx: float, vy: float, wz: float, lim: dict) -> None:
    _finite((vx, vy, wz), "cmd_vel")
    _bounded((vx, vy), float(lim["cmd_vel_linear_abs_max_mps"]), "cmd_vel linear")
    _bounded((wz,), float(lim["cmd_vel_angular_abs_max_radps"]), "cmd_vel angular.z")


def check_push(force_N: Sequence[float], duration_s: float, lim: dict) -> np.ndarray:
    """A push: 3 finite force components, |F| and the impulse |F|*duration within the limits."""
    f = np.asarray(force_N, dtype=float)
    if f.shape != (3,):
        raise Rejected("wrong_length", f"push force needs 3 components, got {f.shape}")
    _finite(f.tolist(), "push force")
    if not (isinstance(duration_s, (int, float)) and math.isfinite(duration_s) and duration_s > 0):
        raise Rejected("out_of_limits", f"push duration {duration_s!r} s must be > 0")
    mag = float(np.linalg.norm(f))
    if mag > float(lim["push_force_max_N"]):
        raise Rejected("out_of_limits", f"push |F| = {mag:.6g} N above push_force_max_N = {lim['push_force_max_N']}")
    if mag * duration_s > float(lim["push_impulse_max_Ns"]):
        raise Rejected("out_of_limits", f"push impulse {mag * duration_s:.6g} N s above push_impulse_max_Ns = "
                       f"{lim['push_impulse_max_Ns']}")
    return f


class RejectLog:
    """Counts rejected messages per (topic, kind) and decides which ones are reported as a
    ``rejected_command`` event: the first of each (topic, kind), then at most one per
    ``event_period_s`` (of the caller's clock), carrying how many were suppressed, so that a
    flood of bad input neither floods /events nor the log, while every message is counted."""

    def __init__(self, event_period_s: float):
        self.period = float(event_period_s)
        self.counts: Counter = Counter()
        self._last: Dict[Tuple[str, str], float] = {}
        self._suppressed: Counter = Counter()

    @property
    def total(self) -> int:
        return sum(self.counts.values())

    def add(self, topic: str, kind: str, now_s: float) -> Optional[int]:
        """Count one; returns the number suppressed since the last report when this one is to
        be reported, else None."""
        key = (topic, kind)
        self.counts[f"{topic}:{kind}"] += 1
        last = self._last.get(key)
        if last is not None and abs(now_s - last) < self.period:
            self._suppressed[key] += 1
            return None
        self._last[key] = now_s
        n = self._suppressed.pop(key, 0)
        return n


class CycleWindow:
    """The "stamps within a window of the current cycle" check of a tier that knows the current
    cycle only as the last one it answered (``last_k``, physics steps).

    A stamp more than ``window_steps`` after ``last_k`` is rejected. In lockstep that is exact
    (the bridge never runs ahead of the tiers). In realtime the robot's time moves on while a tier
    stalls (CPU starvation, a debugger): ``resync_after`` > 0 consecutive far-ahead stamps, each
    within the window after the one before, are then taken as the new current time instead of
    being rejected for ever (the messages before that are counted as rejected)."""

    def __init__(self, window_steps: int, resync_after: int = 0):
        self.window = int(window_steps)
        self.resync_after = int(resync_after)
        self._ahead: list = []

    def check(self, k: int, last_k: int, dt_ns: int) -> None:
        if self.window <= 0 or last_k < 0 or k <= last_k + self.window:
            self._ahead = []               # an in-window stamp breaks a far-ahead run
            return
        if self.resync_after > 0:
            if self._ahead and not (self._ahead[-1] < k <= self._ahead[-1] + self.window):
                self._ahead = []
            self._ahead.append(k)
            if len(self._ahead) >= self.resync_after:
                self._ahead = []
                return
        raise Rejected("stamp_out_of_window", f"stamp {k * dt_ns * 1e-9:.6f} s is more than "
                       f"{self.window * dt_ns * 1e-9:g} s after the last cycle {last_k * dt_ns * 1e-9:.6f} s")
