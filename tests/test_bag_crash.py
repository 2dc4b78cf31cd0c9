"""Crash safety: SIGINT gives a complete bag; SIGKILL leaves every finished chunk
readable and ``ros2 bag info`` says the file was cut short; truncated or corrupt
files give a clear error (BagError naming the file; CLI: one line, no traceback)."""
from __future__ import annotations

import signal
import struct
import time

import pytest
from mcap.reader import make_reader

from fixtures.bag_helpers import run_cli, start_publisher, start_recorder, stop, \
    wait_for_chunks
from fixtures.bag_msgs import stamp_ns
from nao_sim_bridge.bag import BagError, BagReader, BagWriter, qos_to_dict
from nao_sim_bridge.bag.info import bag_info

TOPICS = ["/sensors/imu", "/joint_states"]


def _stamp(data: bytes) -> int:
    sec, nsec = struct.unpack_from("<iI", data, 4)
    return sec * 10**9 + nsec


def _assert_prefix(reader: BagReader, topic: str) -> int:
    """The recovered messages of ``topic`` are the published stream 0..n-1, in order."""
    stamps = [_stamp(m.data) for m in reader.messages(topics=[topic])]
    assert stamps == [stamp_ns(i) for i in range(len(stamps))]
    return len(stamps)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_sigint_gives_complete_bag(tmp_path, ros_domain, procs, sig):
    bag = tmp_path / "sigint"
    rec = start_recorder(procs, bag, TOPICS)
    pub = start_publisher(procs, TOPICS, count=4000, rate_hz=500.0)   # 8 s of data
    wait_for_chunks(bag)                  # data flows
    time.sleep(2.0)
    out = stop(rec, sig)
    assert rec.returncode == 0 and "Traceback" not in out, out
    stop(pub, signal.SIGINT)
    r = BagReader(bag)
    assert r.complete, r.problems
    counts = {t: i.count for t, i in r.topics.items()}
    assert all(c > 100 for c in counts.values()), counts
    for t in TOPICS:
        assert _assert_prefix(r, t) == counts[t]
    from rosbags.rosbag2 import Reader
    with Reader(bag) as rb:
        assert {c.topic: c.msgcount for c in rb.connections} == counts
    assert "cut short" not in bag_info(bag)


def test_sigkill_keeps_finished_chunks(tmp_path, ros_domain, procs):
    bag = tmp_path / "sigkill"
    rec = start_recorder(procs, bag, TOPICS)
    pub = start_publisher(procs, TOPICS, count=4000, rate_hz=500.0)
    f = wait_for_chunks(bag)              # data flows
    time.sleep(2.0)                       # several 0.5 s chunks are finished
    stop(rec, signal.SIGKILL)
    stop(pub, signal.SIGINT)
    assert not (bag / "metadata.yaml").exists()
    with pytest.raises(BagError, match="cut short"):
        list(BagReader(bag).messages())
    r = BagReader(bag, partial_ok=True)
    assert not r.complete
    n = {t: _assert_prefix(r, t) for t in TOPICS}
    assert all(c > 100 for c in n.values()), n   # ~2 s at 500 Hz minus the open chunk
    res = run_cli("info", bag)
    assert res.returncode == 0 and "Traceback" not in res.stderr + res.stdout
    assert "cut short" in res.stdout
    assert f"Messages:          {sum(n.values())}" in res.stdout
    for t in TOPICS:
        assert f"Topic: {t} | Type: " in res.stdout and f"Count: {n[t]} |" in res.stdout
    # ros2 bag reindex makes it whole: rosbags (which needs metadata.yaml) opens it
    res = run_cli("reindex", bag)
    assert res.returncode == 0 and f"{sum(n.values())} messages" in res.stdout, res.stderr
    assert f.with_name(f.name + ".cut_short").is_file()
    whole = BagReader(bag)
    assert whole.complete and {t: i.count for t, i in whole.topics.items()} == n
    assert [m.data for m in whole.messages()] == [m.data for m in r.messages()]
    from rosbags.rosbag2 import Reader
    with Reader(bag) as rb:
        assert {c.topic: c.msgcount for c in rb.connections} == n
    assert "cut short" not in run_cli("info", bag).stdout


def _written_bag(tmp_path, n=3000):
    from rclpy.serialization import serialize_message
    from fixtures.bag_msgs import make_message
    bag = tmp_path / "written"
    with BagWriter(bag, chunk_size_bytes=32 * 1024) as w:
        w.add_topic("/sensors/imu", "sensor_msgs/msg/Imu", [qos_to_dict(depth=100)])
        for i in range(n):
            w.write("/sensors/imu", serialize_message(make_message("sensor_msgs/msg/Imu", i)),
                    10**18 + i * 500_000)
    return bag, next(bag.glob("*.mcap"))


def test_truncated_file_reads_up_to_last_chunk(tmp_path):
    bag, f = _written_bag(tmp_path)
    with open(f, "rb") as fh:
        chunks = sorted(make_reader(fh).get_summary().chunk_indexes,
                        key=lambda c: c.chunk_start_offset)
    assert len(chunks) >= 4
    cut = chunks[3].chunk_start_offset + chunks[3].chunk_length // 2   # inside chunk 4
    data = f.read_bytes()[:cut]
    f.write_bytes(data)
    (bag / "metadata.yaml").unlink()
    with pytest.raises(BagError) as err:
        list(BagReader(bag).messages())
    assert str(f) in str(err.value) and "cut short" in str(err.value)
    r = BagReader(bag, partial_ok=True)
    # exactly the messages of the three finished chunks, none of the cut one
    with_msgs = _assert_prefix(r, "/sensors/imu")
    assert with_msgs == r.message_count > 0
    assert stamp_ns(with_msgs) > 0
    assert r.end_ns < chunks[3].message_start_time
    assert r.end_ns == chunks[2].message_end_time
    text = bag_info(bag)
    assert "cut short" in text and f"Count: {with_msgs} |" in text


def test_corrupt_chunk_is_a_clear_error(tmp_path):
    bag, f = _written_bag(tmp_path)
    with open(f, "rb") as fh:
        chunk = sorted(make_reader(fh).get_summary().chunk_indexes,
                       key=lambda c: c.chunk_start_offset)[1]
    data = bytearray(f.read_bytes())
    mid = chunk.chunk_start_offset + chunk.chunk_length // 2
    data[mid:mid + 64] = bytes(64)          # zero 64 bytes of compressed data
    f.write_bytes(bytes(data))
    with pytest.raises(BagError) as err:
        list(BagReader(bag).messages())
    assert str(f) in str(err.value) and "corrupt" in str(err.value)
    res = run_cli("play", bag)   # any failure must be one line, not a traceback
    assert "Traceback" not in res.stderr + res.stdout


@pytest.mark.parametrize("content, what", [(b"", "not an MCAP file"),
                                           (b"garbage" * 50, "not an MCAP file")])
def test_not_mcap_is_a_clear_error(tmp_path, content, what):
    bag = tmp_path / "bad"
    bag.mkdir()
    (bag / "bad_0.mcap").write_bytes(content)
    with pytest.raises(BagError, match=what):
        BagReader(bag)
    res = run_cli("info", bag)
    assert res.returncode == 1
    assert "Traceback" not in res.stderr and what in res.stderr
    assert str(bag / "bad_0.mcap") in res.stderr


def test_missing_bag_is_a_clear_error(tmp_path):
    res = run_cli("info", tmp_path / "nope")
    assert res.returncode == 1 and "does not exist" in res.stderr and "Traceback" not in res.stderr


def _small_file_limit():
    """In the child: files may not grow past 64 kB (a disk that fills up); writes past it fail
    with EFBIG instead of killing the process with SIGXFSZ."""
    import resource
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (64 * 1024, 64 * 1024))


def test_writer_failure_is_loud(tmp_path, ros_domain, procs):
    """Issue 12 fault 9: a writer failure was hidden and the recorder exited 0."""
    import sys
    bag = tmp_path / "full"
    rec = procs.start([sys.executable, "-m", "nao_sim_bridge.recorder_node", *TOPICS, "-o", str(bag)],
                      preexec_fn=_small_file_limit)
    pub = start_publisher(procs, TOPICS, count=4000, rate_hz=500.0)
    try:
        out, _ = rec.communicate(timeout=60)
    finally:
        stop(pub, signal.SIGINT)
    assert rec.returncode == 1, out
    errors = [ln for ln in out.splitlines() if ln.startswith("recorder: error:")]
    assert len(errors) == 1 and "File too large" in errors[0], out
    assert "Traceback" not in out, out


def test_writer_queue_is_bounded_and_counts_drops(tmp_path):
    from rclpy.serialization import serialize_message
    from fixtures.bag_msgs import make_message
    from nao_sim_bridge.bag.threaded import ThreadedBagWriter
    w = ThreadedBagWriter(BagWriter(tmp_path / "b"), idle_wait_s=30.0, max_queued=5)
    w.add_topic("/sensors/imu", "sensor_msgs/msg/Imu")
    time.sleep(0.5)                      # the thread took the topic and sleeps: nothing drains now
    for i in range(20):
        w.write("/sensors/imu", serialize_message(make_message("sensor_msgs/msg/Imu", i)), stamp_ns(i))
    assert w.dropped == 15
    w.close()
    assert w.message_count == 5
