"""State manager node: the 5 ms tier (Honda §II) between the planner and the stabilizer.

Thin adapter around :class:`nao_gait_nodes.tiers.StateManagerTier`:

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

from rclpy.node import Node

from nao_sim_bridge.config_util import config_path, package_config, parameter_comments
from nao_sim_bridge.ros_util import ParamRule, contract_publisher, contract_subscription

from . import trajectory_codec as tc
from .node_util import TierDiagnostics, declare_from_yaml, optional_yaml, run_node, step_index
from .tiers import StateManagerTier

DEFAULTS = package_config(__file__, "state_manager_node")
DESCRIPTIONS = parameter_comments(config_path(__file__, "state_manager_node"))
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
        self.tier = StateManagerTier(optional_yaml(p["state_manager_config"]), p["dt_s"],
                                     p["planner_dt_s"], p["physics_dt_s"])
        if p["tick_topic"].lstrip("/") != "stabilizer/state":
            raise ValueError(f"tick_topic {p['tick_topic']!r} not supported (use /stabilizer/state)")
        self.plans = {}        # step -> Plan
        self.ticks = []        # [(step, stabilizer state)] in arrival order
        self.have_plan = False
        self.last_k = -1       # last tick answered
        self.last_answer = None  # (reference msg, predicted msg or None) of last_k, for a resent tick
        # listen before announcing the answer topic: the bridge starts once it sees a publisher
        contract_subscription(self, "/gait/plan", self._on_plan)
        contract_subscription(self, "/stabilizer/state", self._on_tick)
        self.diag = TierDiagnostics(self, contract_publisher(self, "/diagnostics"),
                                    "state_manager (5 ms tier)", p["dt_s"])
        self.pub_pred = contract_publisher(self, "/gait/predicted_state")
        self.pub_ref = contract_publisher(self, "/gait/reference")
        self.get_logger().info(f"state manager up: {p['dt_s']*1e3:g} ms, lockstep={p['lockstep']}")

    def _on_plan(self, msg) -> None:
        try:
            k = step_index(msg, self.dt_ns)
            self.plans[k] = tc.plan_from_msg(msg)
        except ValueError as e:
            self.diag.reject("/gait/plan", e)
            return
        self._process()

    def _on_tick(self, msg) -> None:
        try:
            k = step_index(msg, self.dt_ns)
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

    def _process(self) -> None:
        while self.ticks:
            k, stab = self.ticks[0]
            plan = None
            if self.p["lockstep"]:
                if self.tier.is_planner_step(k):
                    plan = self.plans.pop(k, None)
                    if plan is None:
                        return                   # wait for the plan that answers this sample
                elif not self.have_plan:
                    return
            else:
                # paced by the wall clock: take the newest plan that has arrived, late or not
                ready = [s for s in self.plans if s <= k]
                if ready:
                    plan = self.plans.pop(max(ready))
                elif not self.have_plan:
                    self.ticks.pop(0)
                    continue
            self.ticks.pop(0)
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
            ref_msg = tc.references_to_msg([ref], k * self.p["physics_dt_s"])
            pred_msg = tc.predicted_to_msg(pred) if pred is not None else None
            if pred_msg is not None:
                self.pub_pred.publish(pred_msg)      # before the reference that releases the bridge
            self.pub_ref.publish(ref_msg)
            self.last_answer = (ref_msg, pred_msg)
            self.diag.cycle(time.perf_counter() - t0)
        self.diag.maybe_publish()


def main(args=None) -> int:
    return run_node(StateManagerNode)


if __name__ == "__main__":
    sys.exit(main())
