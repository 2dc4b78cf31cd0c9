"""The bridge's two options for the 0.5 ms streams' DDS cost (issue 11, part Q):
``fast_streams_reliable:=false`` offers the 0.5 ms streams best-effort (the recorder adapts its
subscription to the offer and records them; the 5 ms copies stay reliable), and
``clock_every_step:=false`` publishes /clock only at the 5 ms cycles. Both default to the
contract (reliable, /clock every step); the replay tests pin the defaults' bytes.
"""
from __future__ import annotations

import sys

from nao_sim_bridge import contract
from nao_sim_bridge.bag import BagReader

from fixtures.bag_helpers import start_recorder, stop, wait_until_idle

BRIDGE = [sys.executable, "-m", "nao_sim_bridge.bridge_node", "--ros-args"]
#: a slow pace, so that best-effort loses nothing on 2 shared cores (not asserted: best effort)
FACTOR = 0.25
DURATION_S = 0.5
TOPICS = ["/clock", "/joint_states", "/joint_states_5ms", "/controller/joint_targets"]


def _clock_ns(data: bytes) -> int:
    from rclpy.serialization import deserialize_message
    from rosgraph_msgs.msg import Clock
    c = deserialize_message(data, Clock).clock
    return c.sec * 10**9 + c.nanosec


def test_best_effort_fast_streams_and_clock_at_5ms_are_recorded(ros_domain, procs, tmp_path):
    bag = tmp_path / "fast_qos"
    rec = start_recorder(procs, bag, TOPICS)
    bridge = procs.start(BRIDGE + ["-p", "mode:=realtime", "-p", f"real_time_factor:={FACTOR!r}",
                                   "-p", f"duration_s:={DURATION_S!r}",
                                   "-p", "fast_streams_reliable:=false", "-p", "clock_every_step:=false",
                                   "-p", "start_when_subscribed:=" + ",".join(TOPICS)])
    out, _ = bridge.communicate(timeout=120)
    assert bridge.returncode == 0, out
    wait_until_idle(bag)
    stop(rec)
    r = BagReader(bag)
    qos = {t: r.topics[t].offered_qos_profiles for t in TOPICS}
    for t in ("/clock", "/joint_states", "/controller/joint_targets"):
        assert "best_effort" in qos[t] and "reliable" not in qos[t], (t, qos[t])
    assert "reliable" in qos["/joint_states_5ms"], qos["/joint_states_5ms"]
    # the recorder matched the best-effort writers: the 0.5 ms stream is in the bag
    assert r.topics["/joint_states"].count > r.topics["/joint_states_5ms"].count
    step_5ms = int(round(contract.STATE_MANAGER_DT_S * 1e9))
    clocks = [_clock_ns(m.data) for m in r.messages(["/clock"])]
    assert len(clocks) > 1
    assert all(ns % step_5ms == 0 for ns in clocks), "a /clock sample off the 5 ms cycles"
    assert len(set(clocks)) == len(clocks)
