"""The bags are real rosbag2 MCAP bags: readers the project did not write open them.

* ROS-free: the writer's layout (metadata.yaml v9, schemas, channel metadata,
  chunking, publish time from header stamps) checked on bags written directly.
* With ROS: the recorder records the 8 contract types from the test publisher;
  ``rosbags`` (own typestore, Jazzy) and ``mcap`` + ``mcap_ros2`` read every
  message back, with the right schemas, types, counts and contents.
"""
from __future__ import annotations

import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from fixtures.bag_helpers import publisher_result, start_publisher, start_recorder, stop, \
    wait_until_idle
from fixtures.bag_msgs import BAG_TEST_TOPICS, BAG_TEST_TYPES, make_message, stamp_ns
from nao_sim_bridge.bag import BagError, BagReader, BagWriter, message_definition, qos_to_dict, \
    type_hash
from nao_sim_bridge.bag import msgdefs, yamlfmt

N_PER_TOPIC = 40


def plain(obj):
    """rclpy or rosbags message -> nested dicts/lists of numbers and strings."""
    if hasattr(obj, "get_fields_and_field_types"):          # rclpy message
        return {k: plain(getattr(obj, k)) for k in obj.get_fields_and_field_types()}
    if hasattr(obj, "__dataclass_fields__"):                # rosbags message
        return {k: plain(getattr(obj, k)) for k in obj.__dataclass_fields__
                if k != "__msgtype__" and not k.isupper()}   # constants are not fields
    if isinstance(obj, bytes) and len(obj) == 1:
        return obj[0]
    if isinstance(obj, (str, int, float, bool)):
        return obj
    return [plain(x) for x in obj]


def _serialize(type_string, i):
    from rclpy.serialization import serialize_message
    return serialize_message(make_message(type_string, i))


# ----------------------------------------------------------------- ROS-free
def test_message_definition_concatenates_dependencies_once():
    text = message_definition("nav_msgs/msg/Odometry")
    parts = text.split("\n" + "=" * 80 + "\n")
    assert parts[0] == msgdefs.msg_text("nav_msgs/msg/Odometry")
    names = [p.splitlines()[0] for p in parts[1:]]
    assert all(n.startswith("MSG: ") for n in names)
    deps = [n[5:] for n in names]
    assert len(deps) == len(set(deps))
    # every nested type of every definition is in the text (transitive closure)
    assert set(deps) == {"geometry_msgs/PoseWithCovariance", "geometry_msgs/Pose",
                         "geometry_msgs/Point", "geometry_msgs/Quaternion",
                         "geometry_msgs/TwistWithCovariance", "geometry_msgs/Twist",
                         "geometry_msgs/Vector3", "std_msgs/Header", "builtin_interfaces/Time"}
    for dep, part in zip(deps, parts[1:]):
        assert part.split("\n", 1)[1] == msgdefs.msg_text(dep)


def test_type_hash_and_bad_types():
    assert type_hash("sensor_msgs/msg/Imu").startswith("RIHS01_")
    assert len(type_hash("sensor_msgs/msg/Imu")) == len("RIHS01_") + 64
    with pytest.raises(ValueError, match="pkg/msg/Type"):
        msgdefs.split_type("Imu")
    with pytest.raises(BagError, match="no .msg file"):
        message_definition("sensor_msgs/msg/NoSuchType")


def test_yaml_emitter_round_trips():
    doc = {"a": [{"b": 1, "c": {"d": ""}}, "x"], "e": None, "f": False, "g": "RIHS01_ab",
           "h": "10", "i": "true", "j": []}
    assert yaml.safe_load(yamlfmt.dump(doc)) == doc


def test_writer_layout_chunks_and_publish_time(tmp_path):
    bag = tmp_path / "layout"
    qos = [qos_to_dict(depth=100)]
    n = 3000
    with BagWriter(bag, chunk_size_bytes=64 * 1024, chunk_max_s=10.0) as w:
        w.add_topic("/sensors/imu", "sensor_msgs/msg/Imu", qos)
        w.add_topic("/clock", "rosgraph_msgs/msg/Clock", qos)
        for i in range(n):
            t = 1_700_000_000_000_000_000 + i * 500_000
            w.write("/sensors/imu", _serialize("sensor_msgs/msg/Imu", i), t)
            w.write("/clock", _serialize("rosgraph_msgs/msg/Clock", i), t + 1)
    with pytest.raises(BagError, match="already exists"):
        BagWriter(bag)
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9 and meta["storage_identifier"] == "mcap"
    assert meta["relative_file_paths"] == ["layout_0.mcap"]
    assert meta["compression_format"] == "" and meta["compression_mode"] == ""
    assert meta["message_count"] == 2 * n
    assert meta["starting_time"]["nanoseconds_since_epoch"] == 1_700_000_000_000_000_000
    assert meta["duration"]["nanoseconds"] == (n - 1) * 500_000 + 1
    counts = {t["topic_metadata"]["name"]: t["message_count"]
              for t in meta["topics_with_message_count"]}
    assert counts == {"/sensors/imu": n, "/clock": n}
    assert meta["topics_with_message_count"][0]["topic_metadata"]["offered_qos_profiles"] == qos
    with open(bag / "layout_0.mcap", "rb") as f:
        r = make_reader(f)
        summary = r.get_summary()
        assert r.get_header().profile == "ros2"
        assert len(summary.chunk_indexes) > 3          # 64 KiB chunks
        assert {c.compression for c in summary.chunk_indexes} == {"zstd"}
        assert all(c.compressed_size < c.uncompressed_size for c in summary.chunk_indexes)
        for sch, ch, msg in r.iter_messages(topics=["/sensors/imu"]):
            i = msg.sequence - 1
            assert msg.publish_time == stamp_ns(i)     # header stamp
            assert msg.log_time == 1_700_000_000_000_000_000 + i * 500_000
        for sch, ch, msg in r.iter_messages(topics=["/clock"]):
            assert msg.publish_time == msg.log_time     # no header: receive time
        metas = {m.name: m.metadata for m in r.iter_metadata()}
        assert yaml.safe_load(metas["rosbag2"]["serialized_metadata"]) == meta


def test_all_types_written_directly_open_with_rosbags(tmp_path):
    """Every type of issue 4 (Float64MultiArray too, which no contract topic uses now)."""
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore
    store = get_typestore(Stores.ROS2_JAZZY)
    bag = tmp_path / "all_types"
    with BagWriter(bag) as w:
        for k, typ in enumerate(BAG_TEST_TYPES):
            w.add_topic(f"/t{k}", typ, [qos_to_dict()])
            for i in range(5):
                w.write(f"/t{k}", _serialize(typ, i), 1000 + 10 * i + k)
    with Reader(bag) as reader:
        assert sorted(c.msgtype for c in reader.connections) == sorted(BAG_TEST_TYPES)
        n = 0
        for conn, t, raw in reader.messages():
            i = (t - 1000) // 10
            msg = store.deserialize_cdr(raw, conn.msgtype)
            assert plain(msg) == plain(make_message(conn.msgtype, i))
            n += 1
    assert n == 5 * len(BAG_TEST_TYPES)


def test_writer_rejects_bad_input(tmp_path):
    with pytest.raises(ValueError, match="chunk_size_bytes"):
        BagWriter(tmp_path / "a", chunk_size_bytes=0)
    with pytest.raises(ValueError, match="compression"):
        BagWriter(tmp_path / "b", compression="bz2")
    w = BagWriter(tmp_path / "c")
    with pytest.raises(BagError, match="was not added"):
        w.write("/nope", b"\x00\x01\x00\x00", 1)
    w.add_topic("/x", "std_msgs/msg/Float64MultiArray")
    with pytest.raises(BagError, match="already recorded as"):
        w.add_topic("/x", "sensor_msgs/msg/Imu")
    w.close()


# ---------------------------------------------------------------- with ROS
@pytest.fixture
def recorded_bag(tmp_path, ros_domain, procs):
    """The recorder's bag of N_PER_TOPIC messages on each of the 8 contract types."""
    bag = tmp_path / "contract_types"
    topics = list(BAG_TEST_TOPICS)
    rec = start_recorder(procs, bag, topics)
    pub = start_publisher(procs, topics, N_PER_TOPIC, rate_hz=200.0)
    res = publisher_result(pub)
    wait_until_idle(bag)
    out = stop(rec)
    assert rec.returncode == 0, out
    assert "Traceback" not in out, out
    return bag, res


def test_recorded_bag_opens_with_rosbags(recorded_bag):
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore
    bag, res = recorded_bag
    store = get_typestore(Stores.ROS2_JAZZY)
    seen = {t: 0 for t in BAG_TEST_TOPICS}
    with Reader(bag) as reader:
        conns = {c.topic: c for c in reader.connections}
        assert {t: c.msgtype for t, c in conns.items()} == BAG_TEST_TOPICS
        assert {t: c.msgcount for t, c in conns.items()} == res["published"]
        for c in conns.values():
            assert c.ext.serialization_format == "cdr"
            assert c.ext.offered_qos_profiles, c.topic       # the publisher's offer
            assert c.digest == type_hash(c.msgtype)
        for conn, _t, raw in reader.messages():
            i = seen[conn.topic]
            seen[conn.topic] += 1
            msg = store.deserialize_cdr(raw, conn.msgtype)
            # exactly what was published (CDR padding bytes are not defined: compare content)
            assert plain(msg) == plain(make_message(conn.msgtype, i))
            if hasattr(msg, "header"):
                assert msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec == stamp_ns(i)
    assert seen == res["published"]


def test_recorded_bag_opens_with_mcap_reader(recorded_bag):
    bag, res = recorded_bag
    files = list(bag.glob("*.mcap"))
    assert len(files) == 1
    counts = {}
    with open(files[0], "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert reader.get_header().profile == "ros2"
        for sch in summary.schemas.values():
            assert sch.encoding == "ros2msg"
            assert sch.data.decode() == message_definition(sch.name)
        for ch in summary.channels.values():
            assert ch.message_encoding == "cdr"
            assert summary.schemas[ch.schema_id].name == BAG_TEST_TOPICS[ch.topic]
            offered = yaml.safe_load(ch.metadata["offered_qos_profiles"])
            assert offered[0]["reliability"] == "reliable"
            assert ch.metadata["topic_type_hash"] == type_hash(BAG_TEST_TOPICS[ch.topic])
        for sch, ch, msg, dec in reader.iter_decoded_messages(log_time_order=False):
            i = counts.get(ch.topic, 0)
            counts[ch.topic] = i + 1
            if ch.topic == "/clock":
                assert dec.clock.sec * 10**9 + dec.clock.nanosec == stamp_ns(i)
            elif sch.name == "sensor_msgs/msg/JointState":
                assert list(dec.position) == [i * 1e-3 + k for k in range(26)]
                assert msg.publish_time == stamp_ns(i)
            elif ch.topic == "/gait/plan":
                assert dec.points[2].transforms[4].translation.x == pytest.approx(i + 2 + 0.4)
            elif ch.topic == "/diagnostics":
                assert dec.status[0].values[0].value == str(i)
            else:
                assert dec.header.stamp.sec * 10**9 + dec.header.stamp.nanosec == stamp_ns(i)
                assert msg.publish_time == stamp_ns(i)
        assert summary.statistics.message_count == sum(res["published"].values())
    assert counts == res["published"]
    # the project's reader agrees
    r = BagReader(bag)
    assert r.complete and {t: i.count for t, i in r.topics.items()} == res["published"]


# ------------------------------------------------- ROS-free decisions and text
def test_recorder_topic_selection_and_qos_adaptation():
    from nao_sim_bridge.bag.recording import adapt_request_to_offers, request_qos, select_topics
    from nao_sim_bridge.contract import TOPICS
    avail = {"/a": ["std_msgs/msg/String"], "/_hidden/x": ["std_msgs/msg/String"],
             "/b": ["std_msgs/msg/String", "std_msgs/msg/Int32"], "/c": []}
    assert select_topics(avail, None) == {"/a": "std_msgs/msg/String", "/b": "std_msgs/msg/String"}
    assert "/_hidden/x" in select_topics(avail, None, include_hidden=True)
    assert select_topics(avail, ["/b", "/zz"]) == {"/b": "std_msgs/msg/String"}
    assert select_topics(avail, None, exclude=["/a"]) == {"/b": "std_msgs/msg/String"}
    rel = qos_to_dict(reliability="reliable", durability="transient_local")
    be = qos_to_dict(reliability="best_effort")
    q = adapt_request_to_offers([rel, rel], depth=7)
    assert (q.reliable, q.transient_local, q.depth) == (True, True, 7)
    q = adapt_request_to_offers([rel, be], depth=7)            # mixed: connect to all
    assert (q.reliable, q.transient_local) == (False, False)
    sensor = request_qos("/sensors/imu", [qos_to_dict()], depth=20000)
    assert sensor.reliable and sensor.depth == 20000
    assert request_qos("/events", [rel], 5).transient_local == TOPICS["/events"].qos.transient_local
    assert request_qos("/unknown", [be], 5).reliable is False


def test_playback_clock_equations():
    from nao_sim_bridge.bag.playback import PlaybackClock
    c = PlaybackClock(bag_start_ns=10**18, rate=2.0, start_offset_s=0.5)
    assert c.t0_ns == 10**18 + 500_000_000
    assert c.wall_offset_s(10**18 + 1_500_000_000) == pytest.approx(0.5)   # 1 s of bag / 2
    assert c.bag_time_ns(0.25) == 10**18 + 1_000_000_000
    assert not c.plays(10**18) and c.plays(c.t0_ns)
    with pytest.raises(ValueError, match="rate"):
        PlaybackClock(0, rate=0.0)
    with pytest.raises(ValueError, match="offset"):
        PlaybackClock(0, start_offset_s=-1.0)


def test_info_text_helpers():
    from nao_sim_bridge.bag.info import format_duration, format_file_size
    assert format_file_size(0) == "0 B"
    assert format_file_size(1000) == "1000 B"
    assert format_file_size(1536) == "1.5 KiB"
    assert format_file_size(2 * 1024 ** 2) == "2.0 MiB"        # rosbag2: fixed one decimal
    assert format_file_size(1024 ** 2 - 1) == "1024.0 KiB"     # rosbag2 rounds after dividing
    assert format_file_size(5 * 1024 ** 3) == "5.0 GiB"
    assert format_duration(1_002_003_004) == "1.002003004"


def test_threaded_writer_keeps_order_and_reports_errors(tmp_path):
    from nao_sim_bridge.bag import ThreadedBagWriter
    w = ThreadedBagWriter(BagWriter(tmp_path / "threaded", chunk_size_bytes=4096), nice=5)
    w.add_topic("/clock", "rosgraph_msgs/msg/Clock", [qos_to_dict()])
    data = [_serialize("rosgraph_msgs/msg/Clock", i) for i in range(2000)]
    for i, d in enumerate(data):
        w.write("/clock", d, 10**18 + i)
    w.close()
    r = BagReader(tmp_path / "threaded")
    assert r.complete and r.topics["/clock"].count == 2000
    assert [m.data for m in r.messages()] == data
    with pytest.raises(BagError, match="no .msg file"):
        w.add_topic("/x", "sensor_msgs/msg/NoSuchType")
    bad = ThreadedBagWriter(BagWriter(tmp_path / "bad"))
    bad.write("/never_added", b"\x00\x01\x00\x00", 1)
    with pytest.raises(BagError, match="was not added"):
        bad.close()
    assert (tmp_path / "bad" / "metadata.yaml").is_file()    # the bag is still closed
