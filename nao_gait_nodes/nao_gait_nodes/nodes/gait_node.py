"""Gait node: the 20 ms planner tier. The gait is a parameter, nothing else.

Thin adapter around :class:`nao_gait_nodes.control.tiers.PlannerTier`:

* in:  ``/joint_states_20ms``, ``/sensors/imu_20ms``, ``/sensors/fsr/cells_20ms`` (paired by
       stamp), ``/gait/predicted_state`` (the state manager's prediction for this start),
       ``/cmd_vel`` (live walk command), ``/sensors/fsr/cells_5ms`` (the FSR at the state
       manager's rate: each plan gets the samples since the previous plan as
       ``RobotState.fsr_history``, built by ``tiers.fsr_history`` as the batch runner does;
       in lockstep the plan waits for them; only for a gait with ``uses_fsr_history``, Walk2014);
* out: ``/gait/plan`` stamped with the sample it answers.

The world frame is the stance at the bridge's start keyframe: the node takes the sole
poses of that keyframe from the robot model, as the batch runner does.
"""
from __future__ import annotations

import sys
import time

import numpy as np
from rclpy.node import Node

import nao_gait_nodes
from nao_sim_bridge.config_util import config_path, package_config, parameter_comments
from nao_sim_bridge.ros_util import ParamRule, contract_publisher, contract_subscription

from nao_gait_nodes.nodes import trajectory_codec as tc
from nao_gait_nodes.nodes.plan_cdr import plan_to_cdr
from nao_gait_nodes.nodes.marker_cdr import marker_array, markers_to_cdr
from nao_sim_bridge import contract
from nao_sim_bridge.validation import (CycleWindow, check_cmd_vel, check_fsr_cells, check_imu, check_joint_state,
                                       load_limits)

from nao_gait_nodes.nodes.node_util import (TierDiagnostics, declare_from_yaml, optional_yaml, follow_reset, run_node, sensor_frame,
                        step_index)
from nao_gait_nodes.control.sync import StampSync
from nao_gait_nodes.gaits import registered_gaits
from nao_gait_nodes.nodes.viz import plan_shapes, sole_box
from nao_gait_nodes.control.tiers import PlannerTier, fsr_history, fsr_history_times, robot_state

DEFAULTS = package_config(nao_gait_nodes.__file__, "gait_node")
DESCRIPTIONS = parameter_comments(config_path(nao_gait_nodes.__file__, "gait_node"))
PARAM_RULES = {   # sanity bounds (a step outside 10 us..1 s is a typo), not model values
    "gait": ParamRule(choices=tuple(registered_gaits())),   # with the gaits of upper packages (entry points)
    "physics_dt_s": ParamRule(range=(1e-5, 1.0)),
    "command_at_s": ParamRule(range=(0.0, 1e9)),
}
INPUTS = ("/joint_states_20ms", "/sensors/imu_20ms", "/sensors/fsr/cells_20ms")
FSR_5MS = "/sensors/fsr/cells_5ms"


def keyframe_soles(keyframe: str):
    """World sole poses (x, y, z, yaw) of ``keyframe`` from the model (the start stance)."""
    from nao_sim_bridge.sim import NaoSim
    sim = NaoSim()
    sim.reset(keyframe)
    return np.array(sim.sole_pose("left")), np.array(sim.sole_pose("right"))


class GaitNode(Node):
    def __init__(self, node_name: str = "gait_planner", defaults: dict | None = None,
                 descriptions: dict | None = None):
        super().__init__(node_name)
        p = self.p = declare_from_yaml(self, DEFAULTS if defaults is None else defaults, PARAM_RULES,
                                       DESCRIPTIONS if descriptions is None else descriptions)
        self.dt_ns = int(round(p["physics_dt_s"] * 1e9))
        if self.dt_ns <= 0:
            raise ValueError(f"physics_dt_s must be > 0, got {p['physics_dt_s']}")
        if not p["prediction_timeout_s"] > 0:
            raise ValueError(f"parameter prediction_timeout_s must be > 0, got {p['prediction_timeout_s']}")
        self.limits = load_limits()
        try:    # the scripted command gets the bounds of a /cmd_vel message (it bypassed them)
            if len(p["command"]) != 3:
                raise ValueError("expected [vx, vy, wz]")
            check_cmd_vel(*[float(v) for v in p["command"]], self.limits)
        except (TypeError, ValueError) as e:
            raise ValueError(f"parameter command = {list(p['command'])}: {e}") from None
        self.window_steps = int(round(self.limits["stamp_window_s"] * 1e9 / self.dt_ns))
        resync = 0 if p["lockstep"] else int(self.limits["realtime_resync_after"])
        self._windows = {t: CycleWindow(self.window_steps, resync) for t in INPUTS + ("/gait/predicted_state",)}
        self.l0, self.r0 = keyframe_soles(p["keyframe"])
        self._reset_state()
        self.reset_seen = 0
        self.pub_plan = contract_publisher(self, "/gait/plan")
        self.pub_markers = contract_publisher(self, "/gait/markers") if p["publish_markers"] else None
        self._sole_box = sole_box()
        self.diag = TierDiagnostics(self, contract_publisher(self, "/diagnostics"),
                                    f"gait_planner {p['gait']} (20 ms tier)", 0.02,
                                    contract_publisher(self, "/events"))
        for name in INPUTS:
            contract_subscription(self, name, lambda m, n=name: self._on_input(n, m))
        contract_subscription(self, "/gait/predicted_state", self._on_predicted)
        contract_subscription(self, "/cmd_vel", self._on_cmd_vel)
        self.n_sm = int(round(contract.STATE_MANAGER_DT_S * 1e9 / self.dt_ns))
        self.n_pl = int(round(contract.PLANNER_DT_S * 1e9 / self.dt_ns))
        # only a gait that decides on the 5 ms FSR stream (Walk2014) gets it and waits for it
        self.uses_fsr_history = bool(getattr(self.tier.gait, "uses_fsr_history", False))
        if self.uses_fsr_history:
            contract_subscription(self, FSR_5MS, self._on_fsr_5ms)
        contract_subscription(self, "/events", lambda m: follow_reset(self, m, "gait planner"))
        self.create_timer(0.1, self._check_prediction_wait)
        self.get_logger().info(f"gait planner up: gait={p['gait']} lockstep={p['lockstep']}")

    def _reset_state(self) -> None:
        p = self.p
        self.tier = PlannerTier(p["gait"], optional_yaml(p["gait_config"]), p["command"], p["command_at_s"])
        self.sync = StampSync(INPUTS)
        self.fsr_5ms = {}       # step -> 8 cells of the 5 ms stream
        self.samples = []       # [(step, SensorFrame)] waiting for their prediction
        self.predicted = {}     # step -> prediction dict
        self.started = False
        self.last_k = -1        # last sample planned
        self.last_plan = None   # its serialized message, repeated if the sample is resent
        self.waiting_since = None

    def _check_input(self, name: str, msg) -> None:
        lim = self.limits
        if name == "/joint_states_20ms":
            check_joint_state(msg, contract.JOINT_NAMES, ("position", "velocity", "effort"),
                              float(lim["joint_value_abs_max"]), name)
        elif name == "/sensors/imu_20ms":
            check_imu(msg, lim)
        else:
            check_fsr_cells(msg, contract.FSR_CELLS, lim)

    def _check_prediction_wait(self) -> None:
        """Lockstep: a planner start that waited prediction_timeout_s plans without a prediction."""
        w = self.waiting_since
        if w is None or not self.samples or self.samples[0][0] != w[0]:
            return
        if time.monotonic() - w[1] < self.p["prediction_timeout_s"]:
            return
        self.diag.count("predictions_lost")
        self.diag.event("prediction_lost", f"no valid prediction for t={w[0] * self.dt_ns * 1e-9:.3f} s within "
                        f"{self.p['prediction_timeout_s']} s: planning without it")
        self._process(skip_wait_for=w[0])

    def _markers(self, plan, stamp):
        """The plan as a MarkerArray (viz.plan_shapes): footsteps, ZMP, CoM and DCM paths."""
        return marker_array(plan_shapes(plan, self._sole_box), stamp)

    def _on_input(self, name: str, msg) -> None:
        try:
            k = step_index(msg, self.dt_ns, self.last_k, self._windows[name])
            self._check_input(name, msg)
        except ValueError as e:
            self.diag.reject(name, e)
            return
        for k_ns, parts in self.sync.add(name, k, msg):
            if k_ns == self.last_k and self.last_plan is not None:
                self.pub_plan.publish(self.last_plan)   # resent sample: our plan was lost, repeat it
                continue
            if k_ns <= self.last_k or any(k_ns == kk for kk, _ in self.samples):
                continue                        # a resent sample, already taken
            frame = sensor_frame(k_ns * self.p["physics_dt_s"], parts[INPUTS[0]], parts[INPUTS[1]],
                                 parts[INPUTS[2]])
            self.samples.append((k_ns, frame))
        self._process()

    def _on_fsr_5ms(self, msg) -> None:
        try:
            k = step_index(msg, self.dt_ns)
            check_fsr_cells(msg, contract.FSR_CELLS, self.limits)
            cells = np.array(msg.effort, dtype=float)
        except ValueError as e:
            self.diag.reject(FSR_5MS, e)
            return
        if k > self.last_k:
            self.fsr_5ms[k] = cells
        self._process()

    def _on_predicted(self, msg) -> None:
        try:
            k = step_index(msg, self.dt_ns, self.last_k, self._windows["/gait/predicted_state"])
            pred = tc.predicted_from_msg(msg)
            if k <= self.last_k:
                return                          # for a start already planned (a repeat)
            self.predicted[k] = pred
        except ValueError as e:
            self.diag.reject("/gait/predicted_state", e)
            return
        self._process()

    def _on_cmd_vel(self, msg) -> None:
        v = (msg.linear.x, msg.linear.y, msg.angular.z)
        try:
            check_cmd_vel(*v, self.limits)
        except ValueError as e:
            self.diag.reject("/cmd_vel", e)
            return
        self.tier.set_command(*v)

    def _process(self, skip_wait_for: int = -1) -> None:
        while self.samples:
            k, frame = self.samples[0]
            pred = self.predicted.pop(k, None)
            if self.started and pred is None and self.p["lockstep"] and k != skip_wait_for:
                if self.waiting_since is None or self.waiting_since[0] != k:
                    self.waiting_since = (k, time.monotonic())
                return                          # wait for the state manager's prediction
            need = fsr_history_times(k, self.n_sm, self.n_pl) if self.uses_fsr_history else []
            if self.p["lockstep"] and k != skip_wait_for and any(kj not in self.fsr_5ms for kj in need):
                if pred is not None:
                    self.predicted[k] = pred
                if self.waiting_since is None or self.waiting_since[0] != k:
                    self.waiting_since = (k, time.monotonic())   # bounded by prediction_timeout_s
                return                          # wait for the 5 ms FSR samples of this plan
            self.waiting_since = None
            self.samples.pop(0)
            self.last_k = k
            for old in [s for s in self.predicted if s < k]:
                del self.predicted[old]
            have = [kj for kj in need if kj in self.fsr_5ms]
            hist = fsr_history(self.fsr_5ms, k, self.n_sm, self.n_pl, self.p["physics_dt_s"]) \
                if need and len(have) == len(need) else None   # lost sample (not lockstep): 20 ms only
            for old in [s for s in self.fsr_5ms if s <= k]:
                del self.fsr_5ms[old]
            t0 = time.perf_counter()
            state = robot_state(frame, fsr_history=hist)
            if not self.started:
                self.tier.start(state, self.l0, self.r0)
                self.started = True
            try:
                plan = self.tier.plan(frame.t_s, state, pred)
            except ValueError as e:
                self.diag.reject("plan", e)
                continue
            # the bytes of tc.plan_to_msg's message, written without building it (plan_cdr.py)
            self.last_plan = plan_to_cdr(plan, frame.t_s)
            self.pub_plan.publish(self.last_plan)
            self.after_plan(frame.t_s)
            self.diag.cycle(time.perf_counter() - t0)
            if self.pub_markers is not None:
                # the bytes of self._markers(plan, tc.time_msg(frame.t_s)) (marker_cdr.py)
                self.pub_markers.publish(markers_to_cdr(plan_shapes(plan, self._sole_box), frame.t_s))
        self.diag.maybe_publish()


    def after_plan(self, t_s: float) -> None:
        """Hook for nodes built on this one (mode_planner_node publishes its ranking here)."""


def main(args=None) -> int:
    return run_node(GaitNode, executor="events")


if __name__ == "__main__":
    sys.exit(main())
