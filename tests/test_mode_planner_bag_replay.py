"""The mode planner node replayed against its reference bag (bags/push_mode_planner, issue #9).

The bag is the lockstep walking graph with ``ros2 run mode_planner_node mode_planner`` as the
planner: stepping on the spot, a 2.1 N s forward torso push at t = 1.7 s (the end of the 4th
step), 2.6 s (bags/regenerate.py). Replay = publish the recorded planner inputs of each
20 ms cycle (the 20 ms sensor copies and the state manager's prediction), wait for the node's
/gait/plan stamped with that cycle (tests/fixtures/replay_tier.py, as the gait node's replay in
test_bag_replay.py). The planner is deterministic (its worker processes give the serial result
bit for bit), so every /gait/plan must equal the recorded bytes and every /planner/mode ranking
the recorded message field for field (its costs are exact float reprs).
"""
from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticStatus
from rclpy.serialization import deserialize_message

from nao_sim_bridge import contract
from nao_sim_bridge.bag import BagReader
from nao_sim_bridge.bag.replay import compare, lockstep_schedule
from nao_sim_bridge.ros_util import msg_class, qos_profile

from fixtures.replay_tier import Replayer
from test_bag_replay import BAGS, DT_NS, GAIT_SENSORS, _by_step, _walk_samples

BAG = "push_mode_planner"
START_DELAY_S = 0.3          # mode_planner.yaml start_delay_s: rankings begin with the first step
PUSH_T_S = 1.7


def _recorded_modes():
    return [m.data for m in BagReader(BAGS / BAG).messages(["/planner/mode"])]


def _t_of(raw: bytes) -> float:
    st = deserialize_message(raw, DiagnosticStatus)
    return float({kv.key: kv.value for kv in st.values}["t_s"])


def test_push_bag_holds_a_recovery_the_planner_reacts_to():
    """Not vacuous: the push is in /events and the recorded ranking reacts to it (the walk
    mode's eq. 19 cost rises above the stability threshold after the push, not before)."""
    names = [deserialize_message(m.data, DiagnosticStatus).name
             for m in BagReader(BAGS / BAG).messages(["/events"])]
    assert any("push" in n for n in names), names
    cost = [(_t_of(r), float({kv.key: kv.value for kv in deserialize_message(r, DiagnosticStatus).values}
                             ["walk.stability"])) for r in _recorded_modes()]
    eps = 1.0e-4                 # mode_planner.yaml stability_eps
    assert max(c for t, c in cost if t < PUSH_T_S) <= eps
    assert max(c for t, c in cost if t >= PUSH_T_S) > eps


def test_mode_planner_node_replay_reproduces_plans_and_rankings(ros_domain, procs, tmp_path):
    rec = _walk_samples(GAIT_SENSORS + ["/gait/predicted_state", "/gait/plan"], BAG)
    schedule = lockstep_schedule(rec, rec["/gait/plan"], required=GAIT_SENSORS,
                                 optional=["/gait/predicted_state"])
    recorded_modes = _recorded_modes()
    n_cycles_stepping = sum(1 for c in schedule if c.step * DT_NS * 1e-9 >= START_DELAY_S - 1e-9)
    assert len(recorded_modes) == n_cycles_stepping > 0
    procs.start(["ros2", "run", "mode_planner_node", "mode_planner", "--ros-args",
                 "-p", "command:=[0.0,0.0,0.0]"], stdout=open(tmp_path / "mp.log", "w"))
    rp = Replayer(GAIT_SENSORS + ["/gait/predicted_state"], ["/gait/plan"])
    modes = []
    t = contract.topic("/planner/mode")
    qos = qos_profile(t.qos)
    qos.depth = 10000
    sub = rp.node.create_subscription(msg_class(t.type), "/planner/mode", modes.append, qos, raw=True)
    try:
        rp.wait_matched(60.0)
        assert rp.spin_until(lambda: sub.get_publisher_count() > 0, 30.0)
        rp.run(schedule, "/gait/plan", DT_NS, timeout_s=60.0)
        rp.spin_until(lambda: len(modes) >= len(recorded_modes), 10.0)
        replayed = _by_step(rp.outputs("/gait/plan"))
    finally:
        rp.close()
    c = compare("/gait/plan", rec["/gait/plan"], replayed, [s.step for s in schedule])
    assert c.identical, c.summary()
    assert len(modes) == len(recorded_modes)
    # /planner/mode: every field equal (the costs are exact float reprs, so bit for bit). Not the
    # raw bytes: MEASURED, the CDR alignment padding after odd-length strings (the 4 bytes
    # before a string length) is not zeroed by the serializer (b"ability\x0072\x04..." against
    # b"ability\x00\x00\x00\x04..."), so equal messages may differ there.
    rec_fields, got_fields = [[_fields(m) for m in ms] for ms in (recorded_modes, modes)]
    differ = [i for i, (a, b) in enumerate(zip(rec_fields, got_fields)) if a != b]
    assert not differ, f"/planner/mode differs at cycles {differ[:5]}: {rec_fields[differ[0]]} / {got_fields[differ[0]]}"


def _fields(raw: bytes):
    m = deserialize_message(raw, DiagnosticStatus)
    return (m.level, m.name, m.message, m.hardware_id, [(kv.key, kv.value) for kv in m.values])
