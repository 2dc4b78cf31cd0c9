"""State manager node: the 5 ms tier (Honda §II) between the planner and the stabilizer.

Thin adapter around :class:`nao_gait_nodes.control.tiers.StateManagerTier`:

* in:  ``/stabilizer/state`` (the 0.5 ms tier's report at each 5 ms boundary: the cycle's tick),
       ``/gait/plan`` (20 ms);
* out: ``/gait/reference`` stamped with the tick it answers (the bridge's lockstep waits for it),
       ``/gait/predicted_state`` (the desired-model state at the planner's next start).

In lockstep (default) a tick at a planner boundary waits for the plan that answers the
same sample, so the whole graph computes what the batch runner computes.
"""
from __future__ import annotations

import sys
import time

from diagnostic_msgs.msg import DiagnosticStatus
from rclpy.node import Node

import nao_gait_nodes
from nao_sim_bridge.config_util import config_path, package_config, parameter_comments
from nao_sim_bridge.ros_util import ParamRule, contract_publisher, contract_subscription

from rclpy.serialization import deserialize_message
from trajectory_msgs.msg import MultiDOFJointTrajectory

from nao_gait_nodes.nodes import trajectory_codec as tc
from nao_gait_nodes.nodes.plan_cdr import (NotPlain, plan_from_cdr, predicted_to_cdr, references_to_cdr,
                                           stabilizer_state_from_cdr)
from nao_gait_nodes.nodes.node_util import TierDiagnostics, declare_from_yaml, optional_yaml, follow_reset, run_node, step_index
from nao_gait_nodes.control.tiers import StateManagerTier

DEFAULTS = package_config(nao_gait_nodes.__file__, "state_manager_node")
DESCRIPTIONS = parameter_comments(config_path(nao_gait_nodes.__file__, "state_manager_node"))
PARAM_RULES = {   # sanity bounds (a period outside 10 us..1 s is a typo), not model values
    "physics_dt_s": ParamRule(range=(1e-5, 1.0)),
    "dt_s": ParamRule(range=(1e-5, 1.0)),
    "planner_dt_s": ParamRule(range=(1e-5, 1.0)),
}


class StateManagerNode(Node):
    def __init__(self):
        super().__init__("state_manager")
        p = self.p = declare_from_yaml(self, DEFAULTS, PARAM_RULES, DESCRIPTIONS)
        self.dt_ns = int(round(p["physics_dt_s"] * 1e9))
        if self.dt_ns <= 0:
            raise ValueError(f"physics_dt_s must be > 0, got {p['physics_dt_s']}")
        if p["tick_topic"].lstrip("/") != "stabilizer/state":
            raise ValueError(f"tick_topic {p['tick_topic']!r} not supported (use /stabilizer/state)")
        for name in ("plan_timeout_s", "planner_lost_s"):
            if not p[name] > 0:
                raise ValueError(f"parameter {name} must be > 0, got {p[name]}")
        if p["plans_lost_max"] < 1:
            raise ValueError(f"parameter plans_lost_max must be >= 1, got {p['plans_lost_max']}")
        from nao_sim_bridge.validation import CycleWindow, load_limits
        lim = load_limits()
        self.window_steps = int(round(lim["stamp_window_s"] * 1e9 / self.dt_ns))
        self._windows = {t: CycleWindow(self.window_steps, 0 if p["lockstep"] else int(lim["realtime_resync_after"]))
                         for t in ("/gait/plan", "/stabilizer/state")}
        self._reset_state()
        self.reset_seen = 0    # the bridge's start is reset 0
        # listen before announcing the answer topic: the bridge starts once it sees a publisher
        # the plan as bytes: plan_cdr decodes the plain layout without building message objects
        contract_subscription(self, "/gait/plan", self._on_plan, raw=True)
        # the tick as bytes too: the bridge's layout is decoded without message objects
        contract_subscription(self, "/stabilizer/state", self._on_tick, raw=True)
        contract_subscription(self, "/events", lambda m: follow_reset(self, m, "state manager"))
        self.diag = TierDiagnostics(self, contract_publisher(self, "/diagnostics"),
                                    "state_manager (5 ms tier)", p["dt_s"], contract_publisher(self, "/events"))
        self.pub_pred = contract_publisher(self, "/gait/predicted_state")
        self.pub_ref = contract_publisher(self, "/gait/reference")
        self.create_timer(0.1, self._check_plan_wait)
        self.get_logger().info(f"state manager up: {p['dt_s']*1e3:g} ms, lockstep={p['lockstep']}")

    def _reset_state(self) -> None:
        p = self.p
        self.tier = StateManagerTier(optional_yaml(p["state_manager_config"]), p["dt_s"],
                                     p["planner_dt_s"], p["physics_dt_s"])
        self.plans = {}        # step -> Plan
        self.ticks = []        # [(step, stabilizer state)] in arrival order
        self.have_plan = False
        self.last_k = -1       # last tick answered
        self.last_answer = None  # (reference msg, predicted msg or None) of last_k, for a resent tick
        self.waiting_since = None   # (tick, wall time) a planner-boundary tick began waiting for its plan
        self.lost_in_row = 0
        self.last_plan_k = -1  # stamp (step) of the newest plan taken
        self.planner_lost = False

    def _check_plan_wait(self) -> None:
        """Lockstep: a tick that waited plan_timeout_s for its plan goes on with the last good one."""
        w = self.waiting_since
        if w is None or not self.ticks or self.ticks[0][0] != w[0]:
            return
        if time.monotonic() - w[1] < self.p["plan_timeout_s"] or not self.have_plan:
            return
        if self.lost_in_row >= self.p["plans_lost_max"]:
            return                               # the planner is dead: the bridge ends the run
        self.lost_in_row += 1
        self.diag.count("plans_lost")
        self.diag.event("plan_lost", f"no valid plan for t={w[0] * self.dt_ns * 1e-9:.3f} s within "
                        f"{self.p['plan_timeout_s']} s: interpolating the last good plan "
                        f"({self.lost_in_row} in a row)")
        if self.lost_in_row >= self.p["plans_lost_max"]:
            self.diag.event("planner_lost", f"{self.lost_in_row} plans lost in a row: not answering any more",
                            level=DiagnosticStatus.ERROR)
            return
        self._process(skip_plan_for=w[0])


    def _on_plan(self, data: bytes) -> None:
        try:
            try:      # the plain layout, checked as plan_from_msg checks it (plan_cdr.py)
                msg, plan = plan_from_cdr(data)
            except NotPlain:   # anything else: the message objects, which also give the reason
                msg, plan = deserialize_message(data, MultiDOFJointTrajectory), None
            k = step_index(msg, self.dt_ns, self.last_k, self._windows["/gait/plan"])
            if self.last_k >= 0 and k < self.last_k - self.window_steps:
                raise tc.Rejected("stamp_out_of_window", f"plan for t={k * self.dt_ns * 1e-9:.6f} s is "
                                  f"older than the window before the last cycle")
            self.plans[k] = plan if plan is not None else tc.plan_from_msg(msg)
        except ValueError as e:
            self.diag.reject("/gait/plan", e)
            return
        self._process()

    def _on_tick(self, data: bytes) -> None:
        try:
            try:      # the bridge's exact layout, checked as stabilizer_state_from_msg checks it
                msg, state = stabilizer_state_from_cdr(data)
            except NotPlain:   # anything else: the message objects, which also give the reason
                msg, state = deserialize_message(data, MultiDOFJointTrajectory), None
            k = step_index(msg, self.dt_ns, self.last_k, self._windows["/stabilizer/state"])
            if state is None:
                state = tc.stabilizer_state_from_msg(msg)
        except ValueError as e:
            self.diag.reject("/stabilizer/state", e)
            return
        if k == self.last_k and self.last_answer is not None:
            # the bridge sent this sample again: our answer was lost (a late match); repeat it
            ref_msg, pred_msg = self.last_answer
            if pred_msg is not None:
                self.pub_pred.publish(pred_msg)
            self.pub_ref.publish(ref_msg)
            return
        if any(k == kk for kk, _ in self.ticks):
            # resent while we wait for its plan: the planner may be waiting for our prediction
            if self.last_answer is not None and self.last_answer[1] is not None:
                self.pub_pred.publish(self.last_answer[1])
            return
        if k <= self.last_k:
            return                               # an old resent sample, already answered
        self.ticks.append((k, state))
        self._process()

    def _process(self, skip_plan_for: int = -1) -> None:
        while self.ticks:
            k, stab = self.ticks[0]
            plan = None
            if self.p["lockstep"]:
                if self.tier.is_planner_step(k):
                    plan = self.plans.pop(k, None)
                    if plan is None and k != skip_plan_for:
                        if self.waiting_since is None or self.waiting_since[0] != k:
                            self.waiting_since = (k, time.monotonic())
                        return                   # wait for the plan that answers this sample
                    if plan is not None:
                        self.lost_in_row = 0
                elif not self.have_plan:
                    return
            else:
                # paced by the wall clock: take the newest plan that has arrived, late or not
                ready = [s for s in self.plans if s <= k]
                if ready:
                    self.last_plan_k = max(ready)
                    plan = self.plans.pop(self.last_plan_k)
                    if self.planner_lost:
                        self.planner_lost = False
                        self.diag.event("planner_resumed", "plans arrive again: answering again", level=DiagnosticStatus.OK)
                elif not self.have_plan:
                    self.ticks.pop(0)
                    continue
                elif (k - self.last_plan_k) * self.dt_ns * 1e-9 > self.p["planner_lost_s"]:
                    # the planner is gone: stop answering, the 0.5 ms tier brings the robot to a stand
                    self.ticks.pop(0)
                    self.last_k = k
                    if not self.planner_lost:
                        self.planner_lost = True
                        self.diag.count("planner_lost")
                        self.diag.event("planner_lost", f"no plan for {self.p['planner_lost_s']} s of sim "
                                        f"time: not answering until plans arrive again", level=DiagnosticStatus.ERROR)
                    continue
            self.ticks.pop(0)
            self.waiting_since = None
            self.last_k = k
            for old in [s for s in self.plans if s < k]:
                del self.plans[old]
            t0 = time.perf_counter()
            try:
                ref, pred = self.tier.tick(k, plan, stab)
            except ValueError as e:
                self.diag.reject("tick", e)
                continue
            self.have_plan = True
            # the bytes of tc.references_to_msg / tc.predicted_to_msg, written without building
            # the messages (plan_cdr.py; publish(bytes) skips rclpy's conversion)
            ref_msg = references_to_cdr([ref], k * self.p["physics_dt_s"])
            pred_msg = predicted_to_cdr(pred) if pred is not None else None
            if pred_msg is not None:
                self.pub_pred.publish(pred_msg)      # before the reference that releases the bridge
            self.pub_ref.publish(ref_msg)
            self.last_answer = (ref_msg, pred_msg)
            self.diag.cycle(time.perf_counter() - t0)
        self.diag.maybe_publish()


def main(args=None) -> int:
    return run_node(StateManagerNode, executor="events")


if __name__ == "__main__":
    sys.exit(main())
