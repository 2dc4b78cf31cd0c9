"""The robot side of the bridge, without ROS: physics, the in-process 0.5 ms
controller, external commands, pushes, fall events and the rate schedule.

The bridge node is a thin adapter around :class:`BridgeCore`; the batch
runner and tests can drive the same core directly.
"""
from __future__ import annotations

import importlib
from collections import Counter, deque
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from . import contract
from .controller import HoldController, JointCommand, SensorFrame
from .validation import CommandValidator, RejectLog, Verdict, check_push, load_limits

#: MuJoCo's own warnings that mean the simulation can no longer be trusted: the integrator's
#: "Nan, Inf or huge value in QACC" (MuJoCo then resets mjData itself) and full contact /
#: constraint buffers (contacts silently dropped).
UNSTABLE_WARNINGS = ("mjWARN_BADQACC", "mjWARN_CONTACTFULL", "mjWARN_CNSTRFULL")


def load_controller(spec: str, config: Optional[dict] = None):
    """``'hold'`` or ``'package.module:Class'`` -> a controller instance.

    The class is constructed with ``config`` (a dict or None), like a
    ros2_control plugin named by a parameter.
    """
    if spec == "hold":
        return HoldController()
    module_name, sep, cls_name = spec.partition(":")
    if not sep or not module_name or not cls_name:
        raise ValueError(f"controller must be 'hold' or 'module:Class', got {spec!r}")
    try:
        cls = getattr(importlib.import_module(module_name), cls_name)
    except (ImportError, AttributeError) as e:
        raise ValueError(f"cannot load controller {spec!r}: {e}") from None
    return cls(config)


def controller_codec(controller):
    """The module that encodes a controller plugin's messages, or None.

    A plugin class may name it in ``MESSAGE_CODEC`` (``'package.module'``); the module gives
    ``controller_state_to_msg(controller, t_s)`` (the 5 ms ``/stabilizer/state``) and
    ``references_from_msg(msg)`` (``/gait/reference`` -> the controller's references), and may
    give ``controller_state_to_cdr(controller, t_s)``, the same message's wire bytes, and
    ``references_from_cdr(data)`` (``(stamped, refs)`` from the bytes, or ``(msg, None)`` for the
    ordinary path). The
    plugin names it, like the plugin itself is named by a parameter, so this package imports
    no package above it (DESIGN §5).
    """
    name = getattr(type(controller), "MESSAGE_CODEC", None)
    if not name:
        return None
    try:
        return importlib.import_module(name)
    except ImportError as e:
        raise ValueError(f"cannot load the message codec {name!r} of controller "
                         f"{type(controller).__name__}: {e}") from None


def steps_per_period(period_s: float, dt_s: float, what: str) -> int:
    """Whole number of physics steps in ``period_s``; anything else is an error."""
    if not (period_s > 0 and dt_s > 0):
        raise ValueError(f"{what} must be > 0 (got {period_s}, dt {dt_s})")
    n = round(period_s / dt_s)
    if n < 1 or abs(n * dt_s - period_s) > 1e-9:
        raise ValueError(f"{what} = {period_s} s is not a whole multiple of the physics step {dt_s} s")
    return n


@dataclass
class Event:
    """A discrete event (push applied, fall, reset, rejected command)."""
    t_s: float
    kind: str
    detail: Dict[str, str] = field(default_factory=dict)


class BridgeCore:
    """Steps the sim one physics step at a time and says which streams are due.

    ``rate_tags``: for each contract rate tag ('' = fast, '_5ms', '_20ms') the
    number of physics steps between publications.
    """

    def __init__(self, sim, controller=None, *, period_fast_s: float, period_mid_s: float,
                 period_slow_s: float, push_duration_s: float, keyframe: str = "standing",
                 clamp_out_of_range: bool = True, limits: Optional[dict] = None,
                 tier_loss_s: float = 0.0):
        """``limits``: config/validation.yaml (default: the package's); ``tier_loss_s`` > 0: when no
        reference was queued for that much sim time after the first one, the controller is told
        to bring the robot to a safe stand (``controller.safe_stand(t_s)``, realtime mode)."""
        self.sim = sim
        self.limits = load_limits() if limits is None else limits
        self.rejects = RejectLog(float(self.limits["rejected_event_period_s"]))
        self.reject_kinds: Counter = Counter()
        self.tier_loss_s = float(tier_loss_s)
        self._last_ref_t: Optional[float] = None
        self.safe_standing = False
        import mujoco
        self._warn_ids = [(n, int(getattr(mujoco.mjtWarning, n))) for n in UNSTABLE_WARNINGS]
        self.unstable: Optional[str] = None
        self.controller = controller if controller is not None else HoldController()
        dt = sim.dt
        self.steps = {
            "": steps_per_period(period_fast_s, dt, "period_fast_s"),
            "_5ms": steps_per_period(period_mid_s, dt, "period_mid_s"),
            "_20ms": steps_per_period(period_slow_s, dt, "period_slow_s"),
        }
        if self.steps["_20ms"] % self.steps["_5ms"]:
            raise ValueError("period_slow_s must be a whole multiple of period_mid_s")
        if not push_duration_s > 0:
            raise ValueError(f"push_duration_s must be > 0, got {push_duration_s}")
        self.push_duration_s = float(push_duration_s)
        self.keyframe = keyframe
        names = contract.JOINT_NAMES
        rng = np.array([sim.model.joint(n).range for n in names], dtype=float)
        self.validator = CommandValidator(names, rng[:, 0], rng[:, 1], clamp_out_of_range)
        self.counts: Counter = Counter()
        self.events: List[Event] = []
        self.step_index = 0
        self._fallen = False
        self._external_mask = np.zeros(len(names), dtype=bool)
        self._external_values = np.zeros(len(names))
        self._stiffness = np.ones(len(names))
        self.last_command: Optional[JointCommand] = None
        self._references: deque = deque()
        self._scheduled_pushes: list = []
        self.frame: Optional[SensorFrame] = None
        self.reset(keyframe)

    # ----------------------------------------------------------------- state
    @property
    def t_s(self) -> float:
        return self.sim.t_s

    def reset(self, keyframe: Optional[str] = None) -> None:
        """Reset physics to ``keyframe`` and the controller to its posture."""
        name = keyframe or self.keyframe
        self.sim.reset(name)          # raises ValueError for an unknown keyframe
        self.keyframe = name
        self.step_index = 0
        self._fallen = False
        self._external_mask[:] = False
        self._has_external = False
        self._references.clear()
        self._last_ref_t = None
        self.safe_standing = False
        self.unstable = None
        self.resets = getattr(self, "resets", -1) + 1
        self._stiffness[:] = 1.0
        self.sim.set_stiffness(self._stiffness)
        self.frame = self.sim.sensor_frame()
        q0 = self.sim.keyframe_positions(name)
        self.controller.reset(self.frame, q0)
        self.last_command = JointCommand(np.array(q0))
        self.events.append(Event(self.t_s, "reset", {"keyframe": name, "reset_id": str(self.resets)}))

    # -------------------------------------------------------------- commands
    def command_targets(self, names: Sequence[str], values: Sequence[float]) -> Verdict:
        """External joint targets [rad]; they override the controller for the named joints."""
        v = self.validator.check(names, values, self._current_targets())
        self._count(v, "joint_targets")
        if v.accepted:
            named = np.isin(np.array(contract.JOINT_NAMES), list(names) or contract.JOINT_NAMES)
            self._external_values = v.values
            self._external_mask |= named
            self._has_external = True
        return v

    def command_stiffness(self, names: Sequence[str], values: Sequence[float]) -> Verdict:
        """External stiffness 0..1 per joint (as on the real robot)."""
        n = len(contract.JOINT_NAMES)
        v = self.validator.check(names, values, self._stiffness, np.zeros(n), np.ones(n))
        self._count(v, "joint_stiffness")
        if v.accepted:
            self._stiffness = v.values
            self.sim.set_stiffness(self._stiffness)
        return v

    def push(self, body: str, force_N: Sequence[float], duration_s: Optional[float] = None,
             point_m: Optional[Sequence[float]] = None) -> None:
        """Apply ``force_N`` at ``body`` for ``duration_s`` (impulse = force x duration);
        ``point_m``: where it acts, (x, y, z) in the body's frame [m] (None = the body's CoM)."""
        dur = self.push_duration_s if duration_s is None else float(duration_s)
        force = check_push(force_N, dur, self.limits)      # finite, |F| and impulse within limits
        self.sim.apply_push(body, force, dur, point_m)   # raises ValueError for an unknown body
        info = {"body": body, "force_N": " ".join(f"{x:.6g}" for x in force),
                "duration_s": f"{dur:.6g}", "impulse_Ns": " ".join(f"{x*dur:.6g}" for x in force)}
        if point_m is not None:
            info["point_m"] = " ".join(f"{x:.6g}" for x in point_m)
        self.events.append(Event(self.t_s, "push", info))

    def reject(self, topic_kind: str, reason: str, kind: Optional[str] = None) -> None:
        """Count and record a rejected command (the simulation goes on unchanged). Every one is
        counted; a ``rejected_command`` event is recorded for the first of each (topic, kind) and
        then at most once per ``rejected_event_period_s`` of sim time (with the count suppressed)."""
        self.counts[f"{topic_kind}_rejected"] += 1
        kind = kind or reason.split(":", 1)[0]
        if kind:
            self.reject_kinds[kind] += 1
        suppressed = self.rejects.add(topic_kind, kind, self.t_s)
        if suppressed is not None:
            self.events.append(Event(self.t_s, "rejected_command", {
                "topic": topic_kind, "reason": reason, "suppressed_since_last": str(suppressed)}))

    def _count(self, v: Verdict, topic_kind: str) -> None:
        if v.accepted:
            self.counts[f"{topic_kind}_accepted"] += 1
            if v.clamped:
                self.counts[f"{topic_kind}_clamped"] += 1
        else:
            self.reject(topic_kind, v.reason)

    def _current_targets(self) -> np.ndarray:
        return np.array(self.last_command.positions)

    # ------------------------------------------------------------------ step
    def queue_references(self, references) -> None:
        """Reference samples from the 5 ms tier (objects with ``t_s``), handed to the
        controller one by one when sim time reaches each sample (zero-order hold)."""
        self._references.extend(sorted(references, key=lambda r: r.t_s))
        self._last_ref_t = self.sim.t_s
        if self.safe_standing:
            self.safe_standing = False
            self.events.append(Event(self.t_s, "tier_resumed", {
                "reason": "/gait/reference arrives again: walking resumes"}))

    def schedule_push(self, t_s: float, body: str, force_N: Sequence[float],
                      point_m: Optional[Sequence[float]] = None) -> None:
        """Push at the physics step that starts at ``t_s`` (deterministic, unlike a /push message).
        ``point_m``: where it acts, (x, y, z) in the body's frame [m] (NaoSim.apply_push); None =
        at the body's CoM (no moment)."""
        k = round(t_s / self.sim.dt)
        if k < self.step_index:
            raise ValueError(f"scripted push at {t_s} s is in the past (t = {self.t_s} s)")
        try:
            self.sim.model.body(body)
        except KeyError:
            raise ValueError(f"scripted push: no body {body!r} in the model") from None
        if point_m is not None:
            point_m = np.asarray(point_m, dtype=float)
            if point_m.shape != (3,) or not np.all(np.isfinite(point_m)):
                raise ValueError(f"scripted push: point must be 3 finite numbers [m], got {point_m!r}")
        self._scheduled_pushes.append((k, body, np.asarray(force_N, dtype=float), point_m))

    def step(self) -> Tuple[str, ...]:
        """One physics step; returns the rate tags due at the new time."""
        if self._scheduled_pushes:
            for item in [p for p in self._scheduled_pushes if p[0] == self.step_index]:
                self._scheduled_pushes.remove(item)
                self.push(item[1], item[2], point_m=item[3])
        refs = self._references
        while refs and refs[0].t_s <= self.sim.t_s + 1e-9:
            self.controller.set_reference(refs.popleft())
        cmd = self.controller.update(self.frame)
        # the 0.5 ms path: merge external targets only once some were accepted
        targets = (np.where(self._external_mask, self._external_values, cmd.positions)
                   if self._has_external else cmd.positions)
        if cmd.stiffness is not None:
            self.sim.set_stiffness(np.where(self._external_mask, self._stiffness, cmd.stiffness))
        self.sim.set_targets(targets)
        self.last_command = JointCommand(targets, cmd.stiffness)
        self.sim.step(1)
        self.step_index += 1
        self.frame = self.sim.sensor_frame()
        due = tuple(tag for tag, n in self.steps.items() if self.step_index % n == 0)
        if "_5ms" in due:
            self._check_sim_warnings()
            self._check_tier_loss()
        if "_5ms" in due and not self._fallen and self.sim.fallen():
            self._fallen = True
            pos, _ = self.sim.torso_pose()
            self.events.append(Event(self.t_s, "fall", {"torso_z_m": f"{pos[2]:.4f}"}))
        return due

    def _check_sim_warnings(self) -> None:
        """MuJoCo counts its warnings in mjData.warning (cumulative, so reading them at each 5 ms
        boundary sees every step's); a new one makes the run untrustworthy: ``unstable`` is set
        and a ``sim_unstable`` event recorded (the node then stops or resets, never goes on)."""
        w = self.sim.data.warning
        for name, i in self._warn_ids:
            n = w[i].number
            if n:
                w[i].number = 0
                if self.unstable is None:
                    self.unstable = name
                self.events.append(Event(self.t_s, "sim_unstable", {
                    "warning": name, "count": str(n), "dof_or_info": str(w[i].lastinfo),
                    "reason": f"MuJoCo {name} ({n}x): the simulation state is not trustworthy"}))

    def _check_tier_loss(self) -> None:
        if (self.tier_loss_s > 0 and not self.safe_standing and self._last_ref_t is not None
                and self.sim.t_s - self._last_ref_t > self.tier_loss_s + 1e-9):
            hold = getattr(self.controller, "safe_stand", None)
            self.safe_standing = True
            if hold is not None:
                hold(self.sim.t_s)
            self.events.append(Event(self.t_s, "tier_lost", {
                "reason": f"no /gait/reference for {self.sim.t_s - self._last_ref_t:.3f} s "
                          f"(> {self.tier_loss_s} s): " + ("safe stand (finish the step, then double "
                                                            "support)" if hold else "holding the last reference"),
                "last_reference_t_s": f"{self._last_ref_t:.4f}"}))

    @property
    def fallen(self) -> bool:
        return self._fallen

    def take_events(self) -> List[Event]:
        ev, self.events = self.events, []
        return ev
