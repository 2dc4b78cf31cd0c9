"""The bridge node over real DDS: parameters, services, bad input, pushes, lockstep."""
from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from geometry_msgs.msg import WrenchStamped
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool, Trigger

from nao_gait_nodes.gaits.gait_api import Reference
from nao_gait_nodes.nodes.trajectory_codec import references_to_msg
from nao_sim_bridge import contract
from ros_probe import RosProbe

BRIDGE = [sys.executable, "-m", "nao_sim_bridge.bridge_node", "--ros-args"]


def bridge_args(**params) -> list:
    out = list(BRIDGE)
    for k, v in params.items():
        out += ["-p", f"{k}:={v}"]
    return out


def stamp_s(msg) -> float:
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def diag_values(probe: RosProbe) -> dict:
    msgs = probe.messages["/diagnostics"]
    assert msgs, "no /diagnostics received"
    return {kv.key: kv.value for kv in msgs[-1].status[0].values}


def test_bad_parameter_is_a_clear_error(ros_domain):
    r = subprocess.run(bridge_args(mode="warp"), capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert "mode must be one of" in r.stderr
    r = subprocess.run(bridge_args(period_mid_s=0.0042), capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "whole multiple" in r.stderr


def test_fuzzed_commands_over_dds_are_counted_and_robot_stands(ros_domain, procs):
    bridge = procs.start(bridge_args(mode="realtime", publish_fast_streams="false",
                                     diagnostics_period_s=0.2))
    probe = RosProbe()
    try:
        for name in ("/diagnostics", "/ground_truth/odom"):
            probe.subscribe(name)
        probe.subscribe("/events", depth=100)      # one rejected_command event per reason and second
        assert probe.spin_until(lambda: probe.messages["/ground_truth/odom"], 30), "bridge silent"
        msg_bad = []
        names = list(contract.JOINT_NAMES)
        msg_bad.append(JointState(name=["NoSuchJoint"], position=[0.1]))
        msg_bad.append(JointState(name=["HeadYaw", "LKneePitch"], position=[0.0, math.nan]))
        msg_bad.append(JointState(name=["HeadYaw"], position=[math.inf]))
        msg_bad.append(JointState(name=names[:4], position=[0.0, 0.0, 0.0]))
        msg_bad.append(JointState(name=[], position=[0.0] * 3))
        msg_bad.append(JointState(name=["HeadYaw", "HeadYaw"], position=[0.0, 0.0]))
        probe.publish("/joint_targets", msg_bad[0])
        assert probe.wait_for_subscribers("/joint_targets")
        sent = 1
        for _ in range(5):
            for m in msg_bad[1:] + msg_bad[:1]:
                probe.publish("/joint_targets", m)
                sent += 1
                probe.spin_for(0.01)
        bad_push = WrenchStamped()
        bad_push.header.frame_id = "no_such_body"
        bad_push.wrench.force.x = 5.0
        probe.publish("/push", bad_push)
        probe.spin_for(1.5)
        d = diag_values(probe)
        assert int(d["commands_joint_targets_rejected"]) == sent
        assert int(d["commands_push_rejected"]) == 1
        assert int(d["rejected_unknown_joint"]) == 6
        assert int(d["rejected_not_finite"]) == 10
        assert int(d["rejected_wrong_length"]) == 10
        assert int(d["rejected_duplicate_joint"]) == 5
        assert bridge.poll() is None, "bridge died"
        z = probe.messages["/ground_truth/odom"][-1].pose.pose.position.z
        assert z > 0.28, f"robot no longer standing (torso z = {z:.3f} m)"
        reasons = [e.message for e in probe.messages["/events"] if e.name == "rejected_command"]
        assert any(r.startswith("unknown_joint") for r in reasons)
    finally:
        probe.close()


def test_push_topic_applies_a_recorded_impulse(ros_domain, procs):
    procs.start(bridge_args(mode="realtime", publish_fast_streams="false", push_duration_s=0.1))
    probe = RosProbe()
    try:
        probe.subscribe("/events")
        probe.subscribe("/ground_truth/odom")
        assert probe.spin_until(lambda: probe.messages["/ground_truth/odom"], 30)
        push = WrenchStamped()
        push.header.frame_id = "torso"
        push.wrench.force.x = 8.0
        probe.publish("/push", push)
        assert probe.wait_for_subscribers("/push")
        probe.publish("/push", push)
        assert probe.spin_until(lambda: any(e.name == "push" for e in probe.messages["/events"]), 10)
        ev = next(e for e in probe.messages["/events"] if e.name == "push")
        values = {kv.key: kv.value for kv in ev.values}
        assert values["body"] == "torso"
        assert float(values["impulse_Ns"].split()[0]) == pytest.approx(0.8)
    finally:
        probe.close()


def test_pause_step_reset_services(ros_domain, procs):
    procs.start(bridge_args(mode="realtime", publish_fast_streams="false"))
    probe = RosProbe()
    try:
        probe.subscribe("/clock", depth=1000)
        probe.subscribe("/events")
        assert probe.spin_until(lambda: probe.messages["/clock"], 30)
        assert probe.call(SetBool, "/sim/pause", SetBool.Request(data=True)).success
        probe.spin_for(0.3)
        t_paused = stamp_clock(probe.messages["/clock"][-1])
        probe.spin_for(0.5)
        assert stamp_clock(probe.messages["/clock"][-1]) == t_paused, "clock moved while paused"
        res = probe.call(Trigger, "/sim/step", Trigger.Request())
        assert res.success, res.message
        probe.spin_for(0.3)
        assert stamp_clock(probe.messages["/clock"][-1]) == pytest.approx(t_paused + 0.0005, abs=1e-9)
        res = probe.call(Trigger, "/sim/reset", Trigger.Request())
        assert res.success and "standing" in res.message
        assert probe.spin_until(lambda: any(e.name == "reset" for e in probe.messages["/events"]), 5)
        assert probe.call(SetBool, "/sim/pause", SetBool.Request(data=False)).success
        assert probe.spin_until(lambda: stamp_clock(probe.messages["/clock"][-1]) > 0.2, 10)
    finally:
        probe.close()


def stamp_clock(msg) -> float:
    return msg.clock.sec + msg.clock.nanosec * 1e-9


def play_5ms_tier(probe: RosProbe, on_sample) -> None:
    """The probe plays the 5 ms tier: it announces its /gait/reference publisher, then answers every
    /joint_states_5ms sample (after ``on_sample(t_s, msg)``) with a zero reference for that time."""
    from nao_sim_bridge.ros_util import qos_profile

    def answer(msg):
        t = stamp_s(msg)
        on_sample(t, msg)
        ref = Reference(t_s=t, com=np.zeros(3), com_vel=np.zeros(3), zmp=np.zeros(2),
                        l_sole=np.zeros(4), r_sole=np.zeros(4), support=0.0)
        probe.publish("/gait/reference", references_to_msg([ref], t))

    t = contract.topic("/joint_states_5ms")
    probe.node.create_subscription(JointState, t.name, answer, qos_profile(t.qos))
    probe.publish("/gait/reference", references_to_msg(    # announce the tier's publisher
        [Reference(0.0, np.zeros(3), np.zeros(3), np.zeros(2), np.zeros(4), np.zeros(4), 0.0)], -1.0))


def _lockstep_run(duration_s: float, procs) -> tuple:
    """The probe plays the 5 ms tier: it answers every /joint_states_5ms sample."""
    bridge = procs.start(bridge_args(mode="lockstep", lockstep_wait_topic="/gait/reference",
                                     duration_s=duration_s, publish_fast_streams="false"))
    probe = RosProbe()
    samples = []

    try:
        play_5ms_tier(probe, lambda t, msg: samples.append((t, np.array(msg.position), np.array(msg.velocity))))
        ok = probe.spin_until(lambda: bridge.poll() is not None, 120)
        assert ok, "lockstep run did not finish"
        out = bridge.stdout.read()
        assert bridge.returncode == 0, out
        assert "no answer" not in out, out
        return samples, out
    finally:
        probe.close()


def test_lockstep_waits_for_the_tier_and_repeats_bit_for_bit(ros_domain, procs):
    a, _ = _lockstep_run(0.5, procs)
    b, _ = _lockstep_run(0.5, procs)
    n = round(0.5 / 0.005) + 1                 # t = 0, 0.005, ..., 0.5
    assert len(a) == len(b) == n, (len(a), len(b))
    assert [s[0] for s in a] == pytest.approx([0.005 * k for k in range(n)], abs=1e-9)
    for (ta, pa, va), (tb, pb, vb) in zip(a, b):
        assert ta == tb and np.array_equal(pa, pb) and np.array_equal(va, vb)


def test_lockstep_without_a_tier_fails_clearly(ros_domain):
    r = subprocess.run(bridge_args(mode="lockstep", lockstep_wait_topic="/gait/reference",
                                   lockstep_timeout_s=1.0), capture_output=True, text=True, timeout=60)
    assert r.returncode == 3
    assert "no tier publishes /gait/reference" in r.stdout + r.stderr


def test_parameter_types_are_checked_with_a_clear_message(ros_domain):
    r = subprocess.run(bridge_args(real_time_factor="fast"), capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "parameter real_time_factor" in r.stderr and "expected float" in r.stderr
    r = subprocess.run(bridge_args(push_force_N="[1,2]"), capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "push_force_N needs 3 values" in r.stderr


def test_bad_parameters_of_issue_12_are_clear_errors(ros_domain):
    """Fault 8: NaN push force crashed at push time, NaN duration ran forever, lockstep_* unchecked,
    a wait topic without a header raised AttributeError."""
    for params, text in (({"push_at_s": 0.5, "push_force_N": "[.nan,0.0,0.0]"}, "push_force_N"),
                         ({"push_at_s": 0.5, "push_force_N": "[1.0e7,0.0,0.0]"}, "push_force_max_N"),
                         ({"duration_s": ".nan"}, "duration_s"),
                         ({"lockstep_timeout_s": "-1.0"}, "lockstep_timeout_s"),
                         ({"lockstep_max_timeouts": 0}, "lockstep_max_timeouts"),
                         ({"lockstep_wait_topic": "/cmd_vel"}, "has no header"),
                         ({"push_at_s": 0.5, "push_point_m": "0.1,x,0.2"}, "push_point_m must be ''"),
                         ({"push_at_s": 0.5, "push_point_m": "'0.1,0.2'"}, "push_point_m must be ''")):
        r = subprocess.run(bridge_args(**params), capture_output=True, text=True, timeout=60)
        assert r.returncode == 2 and text in r.stderr, (params, r.returncode, r.stderr[-500:])


def test_reset_in_lockstep_restarts_the_cycles_and_the_run_goes_on(ros_domain, procs):
    """Fault 7: /sim/reset left lockstep waiting on the old stamps. After the reset the bridge
    publishes the new t = 0 sample, waits for its answer and runs its duration again."""
    bridge = procs.start(bridge_args(mode="lockstep", lockstep_wait_topic="/gait/reference",
                                     duration_s=0.3, publish_fast_streams="false", lockstep_timeout_s=20.0))
    probe = RosProbe()
    probe.client(Trigger, "/sim/reset")        # early, so discovery has matched it both ways by the call
    stamps = []

    try:
        play_5ms_tier(probe, lambda t, msg: stamps.append(t))
        assert probe.spin_until(lambda: stamps and stamps[-1] >= 0.1, 60)
        res = probe.call(Trigger, "/sim/reset", Trigger.Request())
        assert res.success, res.message
        assert probe.spin_until(lambda: bridge.poll() is not None, 120), "lockstep stalled after the reset"
        out = bridge.stdout.read()
        assert bridge.returncode == 0, out
        assert "lockstep timeouts 0" in out, out
        i = next(i for i in range(1, len(stamps)) if stamps[i] < stamps[i - 1])   # the reset
        after = stamps[i:]
        assert after[0] == 0.0 and after[-1] == pytest.approx(0.3)
        assert sorted(set(after)) == pytest.approx([0.005 * k for k in range(61)])
    finally:
        probe.close()


def test_reset_in_realtime_keeps_the_pacing(ros_domain, procs):
    """Fault 7, realtime half: after /sim/reset the bridge paces the new run from the reset on.
    Before the fix the step count restarted at 0 while the pacing kept its old origin, so the
    bridge ran unpaced (as fast as it could) after a reset. At a factor of 0.1 a paced bridge
    advances 0.1 s of sim time per wall second at most; a loaded machine can only make it slower,
    so the upper bound is safe (a 30 % margin plus one 5 ms pacing slice), and the lower bound only
    asks that it runs at all."""
    import time
    factor = 0.1
    procs.start(bridge_args(mode="realtime", publish_fast_streams="false", real_time_factor=factor))
    probe = RosProbe()
    try:
        probe.subscribe("/clock", depth=1000)
        probe.subscribe("/events")
        assert probe.spin_until(lambda: probe.messages["/clock"]
                                and stamp_clock(probe.messages["/clock"][-1]) > 0.2, 60), "no clock"
        res = probe.call(Trigger, "/sim/reset", Trigger.Request())
        assert res.success, res.message
        assert probe.spin_until(lambda: any(e.name == "reset" for e in probe.messages["/events"]), 5)
        assert probe.spin_until(lambda: stamp_clock(probe.messages["/clock"][-1]) < 0.2, 5), \
            "the clock did not restart after the reset"
        t0_sim, t0_wall = stamp_clock(probe.messages["/clock"][-1]), time.monotonic()
        probe.spin_for(2.0)
        t1_sim, t1_wall = stamp_clock(probe.messages["/clock"][-1]), time.monotonic()
        advanced, paced_max = t1_sim - t0_sim, factor * (t1_wall - t0_wall) * 1.3 + 0.005
        assert 0.02 < advanced <= paced_max, \
            f"after the reset the bridge advanced {advanced:.3f} s of sim time in {t1_wall - t0_wall:.2f} s wall " \
            f"(paced at {factor}: at most {paced_max:.3f} s)"
    finally:
        probe.close()
