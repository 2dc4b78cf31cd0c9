"""Recording keeps up with 2 kHz streams; playing a bag reproduces it.

* A bounded burst at 2 kHz on each of the bridge's six 0.5 ms streams is
  recorded completely: per topic, the bag's count equals the publisher's own
  count and the messages are the published stream in order.
* Record -> play -> record again: the second bag holds the same bytes in the
  same order per topic, and the same interleaving across topics.
* ``--rate``, ``--start-offset``, ``--topics``, ``--clock`` behave as in
  ``ros2 bag play`` (bag time runs ``rate`` times faster than the replay's
  receive time; the /clock messages show bag time).
"""
from __future__ import annotations

import struct

import pytest

from fixtures.bag_helpers import publisher_result, start_player, start_publisher, \
    start_recorder, stop, wait_until_idle
from fixtures.bag_msgs import BAG_TEST_TOPICS, FAST_STREAMS, make_message, stamp_ns
from nao_sim_bridge.bag import BagReader, BagWriter, qos_to_dict
from nao_sim_bridge.contract import PHYSICS_DT_S, TOPICS


def _stamp(data: bytes) -> int:
    sec, nsec = struct.unpack_from("<iI", data, 4)
    return sec * 10**9 + nsec


def _record(procs, bag, topics, after_start, extra=()):
    rec = start_recorder(procs, bag, topics, extra)
    after_start()
    wait_until_idle(bag)
    out = stop(rec)
    assert rec.returncode == 0 and "Traceback" not in out, out
    return BagReader(bag)


#: Publisher history for the burst: 1 s of a 0.5 ms stream. With the contract's
#: SENSOR_QOS depth (100 = 50 ms at 2 kHz) a sample that the transport loses while
#: the machine is overloaded is already gone from the writer's history when the
#: reliable repair asks for it (measured: drops of 10-40 per stream at load 4 on
#: 2 cores, all streams at the same instant); with 1 s of history the
#: repair succeeds, so this test measures the recorder, not the writer's history.
DEPTH = int(round(1.0 / PHYSICS_DT_S))


@pytest.mark.parametrize("executor", ["events", "single"])
def test_burst_at_2khz_per_stream_is_recorded_without_drops(tmp_path, ros_domain, procs,
                                                             executor):
    n = 2000                      # 1 s at 1 / PHYSICS_DT_S = 2 kHz on each stream
    rate_hz = 1.0 / PHYSICS_DT_S
    res = {}

    def publish():
        pub = start_publisher(procs, FAST_STREAMS, count=n, rate_hz=rate_hz, depth=DEPTH)
        res.update(publisher_result(pub))

    r = _record(procs, tmp_path / "burst", list(FAST_STREAMS), publish,
                ["--executor", executor])
    assert res["all_acked"]
    counts = {t: i.count for t, i in r.topics.items()}
    assert counts == res["published"] == {t: n for t in FAST_STREAMS}
    for t in FAST_STREAMS:
        stamps = [_stamp(m.data) for m in r.messages(topics=[t])]
        assert stamps == [stamp_ns(i) for i in range(n)], t


def test_record_play_record_reproduces_the_bag(tmp_path, ros_domain, procs):
    topics = list(BAG_TEST_TOPICS)

    def publish():
        publisher_result(start_publisher(procs, topics, count=100, rate_hz=100.0))

    a = _record(procs, tmp_path / "a", topics, publish)
    a_msgs = list(a.messages())
    assert len(a_msgs) == 100 * len(topics)

    def play():
        p = start_player(procs, tmp_path / "a", "--wait-for-subscribers")
        out, _ = p.communicate(timeout=60)
        assert p.returncode == 0 and f"Played {len(a_msgs)} messages" in out, out

    b = _record(procs, tmp_path / "b", topics, play, TIMING_RECORDER)
    b_msgs = list(b.messages())
    assert {t: i.type for t, i in b.topics.items()} == BAG_TEST_TOPICS
    for t in topics:
        assert [m.data for m in b_msgs if m.topic == t] == [m.data for m in a_msgs if m.topic == t]
    # interleaving across topics: each message lands within one publish tick of
    # its place in the first bag (8 topics are published per 10 ms tick)
    index = {(m.topic, _stamp(m.data) if m.topic != "/clock" else m.data): k
             for k, m in enumerate(a_msgs)}
    for k, m in enumerate(b_msgs):
        key = (m.topic, _stamp(m.data) if m.topic != "/clock" else m.data)
        assert abs(index[key] - k) < 2 * len(topics), (k, m.topic)


#: The replay's recorder takes its log times from the DDS receive timestamps
#: (SingleThreadedExecutor): the measuring instrument of the timing checks. The
#: EventsExecutor's log time is the callback's clock, which lags by up to ~0.1 s
#: when the machine is overloaded.
TIMING_RECORDER = ["--executor", "single"]


def _synthetic_bag(path, duration_s=2.0, hz=100.0):
    """A bag of /sensors/imu and /joint_states at ``hz`` with log times = stamps + 1e18."""
    from rclpy.serialization import serialize_message
    n = int(duration_s * hz)
    step = int(round(1e9 / hz))
    with BagWriter(path) as w:
        for t in ("/sensors/imu", "/joint_states"):
            w.add_topic(t, TOPICS[t].type, [qos_to_dict(depth=100)])
        for i in range(n):
            for t in ("/sensors/imu", "/joint_states"):
                w.write(t, serialize_message(make_message(TOPICS[t].type, i)), 10**18 + i * step)
    return BagReader(path)


@pytest.mark.parametrize("rate", [2.0, 0.5])
def test_play_rate_offset_filter_and_clock(tmp_path, ros_domain, procs, rate):
    a = _synthetic_bag(tmp_path / "a")
    offset_s = 0.5
    t0 = a.start_ns + int(offset_s * 1e9)
    want = [m for m in a.messages(topics=["/sensors/imu"]) if m.log_time_ns >= t0]
    if rate < 1:
        want = want[:50]          # keep the slow replay short: stop after 50 messages

    def play():
        extra = ["--rate", str(rate), "--start-offset", str(offset_s), "--topics",
                 "/sensors/imu", "--clock", "50", "--wait-for-subscribers"]
        p = start_player(procs, tmp_path / "a", *extra)
        if rate < 1:
            import time
            time.sleep(0.3 + (want[-1].log_time_ns - t0) * 1e-9 / rate + 2.0)
            stop(p)
        else:
            out, _ = p.communicate(timeout=60)
            assert p.returncode == 0, out

    b = _record(procs, tmp_path / "b", ["/sensors/imu", "/joint_states", "/clock"], play,
                TIMING_RECORDER)
    assert "/joint_states" not in b.topics                     # topic filter
    got = list(b.messages(topics=["/sensors/imu"]))
    if rate < 1:
        got = got[:len(want)]
    assert [m.data for m in got] == [m.data for m in want]     # start offset, order
    # rate: bag-time span / replay receive-time span
    span_a = want[-1].log_time_ns - want[0].log_time_ns
    span_b = got[-1].log_time_ns - got[0].log_time_ns
    assert span_a / span_b == pytest.approx(rate, rel=0.1)
    # /clock shows bag time, advancing `rate` times as fast as the replay
    clocks = [(m.log_time_ns, _clock(m.data)) for m in b.messages(topics=["/clock"])]
    assert len(clocks) > 10
    assert clocks[0][1] == pytest.approx(t0, abs=0.05e9)
    (r0, c0), (r1, c1) = clocks[0], clocks[-1]
    assert (c1 - c0) / (r1 - r0) == pytest.approx(rate, rel=0.1)
    # each data message was received when the player's clock showed its log time, within what
    # scheduling on a loaded 2-core machine allows (CI saw 30 ms of bag time at rate 2, i.e. a
    # 15 ms receive delay); a wrong rate or offset would be off by seconds over this bag
    for m, orig in list(zip(got, want))[::10]:
        nearest = min(clocks, key=lambda rc: abs(rc[0] - m.log_time_ns))
        shown = nearest[1] + (m.log_time_ns - nearest[0]) * rate
        assert shown == pytest.approx(orig.log_time_ns, abs=0.1e9)


def _clock(data: bytes) -> int:
    sec, nsec = struct.unpack_from("<iI", data, 4)
    return sec * 10**9 + nsec


def test_loop_replays_again(tmp_path, ros_domain, procs):
    a = _synthetic_bag(tmp_path / "a", duration_s=0.5)
    n = a.topics["/sensors/imu"].count

    def play():
        import time
        p = start_player(procs, tmp_path / "a", "--loop", "--rate", "4", "--topics",
                         "/sensors/imu", "--wait-for-subscribers")
        time.sleep(4.0)
        stop(p)

    b = _record(procs, tmp_path / "b", ["/sensors/imu"], play)
    stamps = [_stamp(m.data) for m in b.messages()]
    assert len(stamps) > 2 * n
    assert stamps[:2 * n] == [stamp_ns(i) for i in range(n)] * 2


def test_cli_record_max_duration_and_info(tmp_path, ros_domain, procs):
    """``ros2 bag record TOPIC -o DIR --max-duration S`` stops by itself with a complete
    bag; ``ros2 bag info`` prints rosbag2's fields for it."""
    import sys
    bag = tmp_path / "cli"
    rec = procs.start([sys.executable, "-m", "nao_sim_bridge.bag.cli", "record",
                       "/sensors/imu", "-o", str(bag), "--max-duration", "4"])
    pub = start_publisher(procs, ["/sensors/imu"], count=3000, rate_hz=200.0)
    out, _ = rec.communicate(timeout=60)             # ends without a signal
    assert rec.returncode == 0 and "Traceback" not in out, out
    stop(pub)
    r = BagReader(bag)
    assert r.complete
    n = r.topics["/sensors/imu"].count
    assert 0 < n < 4 * 200
    assert (r.end_ns - r.start_ns) < 4e9
    from fixtures.bag_helpers import run_cli
    res = run_cli("info", bag)
    assert res.returncode == 0, res.stderr
    lines = res.stdout.splitlines()
    assert lines[0] == ""                               # rosbag2 starts with a blank line
    assert [ln.split(":")[0] for ln in lines[1:9]] == [
        "Files", "Bag size", "Storage id", "ROS Distro", "Duration", "Start", "End", "Messages"]
    assert "Storage id:        mcap" in lines
    assert f"Messages:          {n}" in lines
    assert (f"Topic information: Topic: /sensors/imu | Type: sensor_msgs/msg/Imu | "
            f"Count: {n} | Serialization Format: cdr") in lines
