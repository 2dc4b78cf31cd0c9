"""Recorder node: ``ros2 bag record`` into a rosbag2 MCAP bag (thin adapter).

Subscribes to every topic (``-a``, re-discovering new topics every
``discovery_period_s``) or to a list, as serialized CDR (``raw=True``), and
writes through :class:`nao_sim_bridge.bag.BagWriter` driven by a lower-priority
thread (:class:`nao_sim_bridge.bag.threaded.ThreadedBagWriter`). Log time = the
receive time: the callback's wall clock with the EventsExecutor (default), the
DDS receive timestamp with ``--executor single``. QoS: the contract's for
contract topics, adapted to the publishers' offers for others (see
:mod:`nao_sim_bridge.bag.recording`).

SIGINT / SIGTERM close the bag (summary + metadata.yaml) after writing what
was received. Chunks are closed by size and age (config/recorder.yaml), so
after SIGKILL all closed chunks are readable (``ros2 bag reindex`` makes the
bag whole); what was queued or in the open chunk is lost.

    ros2 run nao_sim_bridge recorder [-a | TOPIC ...] [-o DIR] [--max-duration S]
"""
from __future__ import annotations

import argparse
import datetime as _dt
import sys
import time
from pathlib import Path
from typing import Dict, List, Optional

import yaml

from .bag import BagError, BagWriter, qos_to_dict
from .bag import tf
from .bag.recording import request_qos, select_topics

CONFIG = Path(__file__).parent / "config" / "recorder.yaml"


def load_config(path: Optional[Path] = None) -> dict:
    path = Path(path) if path else CONFIG
    try:
        cfg = yaml.safe_load(path.read_text())["recorder"]
    except (OSError, KeyError, TypeError, yaml.YAMLError) as exc:
        raise ValueError(f"recorder config {path} unreadable: {exc}") from None
    if cfg.get("executor") not in ("events", "single"):
        raise ValueError(f"recorder config {path}: executor must be 'events' or 'single', "
                         f"not {cfg.get('executor')!r}")
    return cfg


def default_output(prefix: str) -> str:
    return f"{prefix}_{_dt.datetime.now():%Y_%m_%d-%H_%M_%S}"


def qos_dict_from_rclpy(profile) -> dict:
    """An rclpy QoSProfile (e.g. a publisher's offered one) as rosbag2 writes it."""
    def name(policy):
        return policy.name.lower()

    def ns(duration):
        return duration.nanoseconds

    return qos_to_dict(
        history=name(profile.history), depth=profile.depth,
        reliability=name(profile.reliability), durability=name(profile.durability),
        deadline_ns=ns(profile.deadline), lifespan_ns=ns(profile.lifespan),
        liveliness=name(profile.liveliness),
        liveliness_lease_duration_ns=ns(profile.liveliness_lease_duration),
        avoid_ros_namespace_conventions=profile.avoid_ros_namespace_conventions)


def build_arg_parser(prog: str = "recorder") -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog=prog, description="Record topics to a rosbag2 MCAP bag.")
    ap.add_argument("topics", nargs="*", metavar="TOPIC", help="topics to record")
    ap.add_argument("-a", "--all", action="store_true", help="record all topics")
    ap.add_argument("-o", "--output", help="bag folder to create")
    ap.add_argument("-s", "--storage", default="mcap", help="storage id (only mcap)")
    ap.add_argument("--max-duration", type=float, default=0.0,
                    help="stop after this many seconds (0 = until Ctrl-C)")
    ap.add_argument("--include-hidden-topics", action="store_true")
    ap.add_argument("--exclude-topics", nargs="*", default=[], metavar="TOPIC")
    ap.add_argument("--executor", choices=("events", "single"), default=None,
                    help="override the configured executor")
    ap.add_argument("--config", default=None, help="recorder YAML (default: package config)")
    return ap


class Recorder:
    """The node part: graph discovery, raw subscriptions, writer calls."""

    def __init__(self, node, writer, requested: Optional[List[str]], cfg: dict,
                 include_hidden: bool, exclude: List[str], message_info: bool = True):
        self.node = node
        self.writer = writer
        self.requested = requested
        self.cfg = cfg
        self.include_hidden = include_hidden
        self.exclude = exclude
        self.message_info = message_info
        self.subs: Dict[str, object] = {}
        self.tf = None          # TfFromStates once /tf is derived (see _maybe_derive_tf)
        self.discover()

    def discover(self):
        """Subscribe to every selected topic that has a publisher and no subscription yet."""
        from .ros_util import msg_class, qos_profile
        available = dict(self.node.get_topic_names_and_types())
        chosen = select_topics(available, self.requested, self.include_hidden, self.exclude)
        for name, type_string in chosen.items():
            if name in self.subs:
                continue
            infos = self.node.get_publishers_info_by_topic(name)
            if not infos:
                continue  # record a topic once somebody publishes it (as rosbag2)
            offers = [qos_dict_from_rclpy(i.qos_profile) for i in infos]
            try:
                cls = msg_class(type_string)
                self.writer.add_topic(name, type_string, offers)
            except Exception as exc:  # noqa: BLE001 - an unknown type must not stop recording
                self.node.get_logger().warning(f"not recording {name} ({type_string}): {exc}")
                self.subs[name] = None
                continue
            qos = qos_profile(request_qos(name, offers, int(self.cfg["queue_depth"])))
            self._maybe_derive_tf(available)
            callback = self._callback(name)
            if self.tf is not None and name in (tf.JOINTS_TOPIC, tf.POSE_TOPIC):
                callback = self._tf_feeding(name, cls, callback)
            self.subs[name] = self.node.create_subscription(cls, name, callback, qos, raw=True)
            self.node.get_logger().info(f"Subscribed to topic '{name}'")

    def _maybe_derive_tf(self, available) -> None:
        """Write /tf from the joint states and the torso pose (bag/tf.py) when nobody publishes
        /tf live (no tf2_msgs in this install) and both streams are being recorded."""
        if self.tf is not None or not self.cfg.get("derive_tf", True) or tf.TF_TOPIC in available:
            return
        both = (tf.JOINTS_TOPIC, tf.POSE_TOPIC)
        if self.requested is not None:
            if not all(t in self.requested for t in both) or tf.TF_TOPIC in self.requested:
                return
        elif not all(t in available for t in both) or any(t in self.subs for t in both):
            return      # -a: decided when both streams appear first (the bridge offers them together)
        from .model import MODEL_URDF
        from .tf_tree import UrdfTree
        self.writer.add_topic(tf.TF_TOPIC, tf.TF_TYPE, [qos_to_dict(depth=100)])
        self.tf = tf.TfFromStates(UrdfTree.from_file(MODEL_URDF))
        self.node.get_logger().info(f"Writing {tf.TF_TOPIC} from {tf.JOINTS_TOPIC} + {tf.POSE_TOPIC} "
                                    "(URDF forward kinematics)")

    def _tf_feeding(self, name: str, cls, record):
        """The recording callback of ``name``, which also feeds the /tf deriver."""
        from rclpy.serialization import deserialize_message
        write, derive, time_ns = self.writer.write, self.tf.add, time.time_ns

        def feed(data, t_ns):
            out = derive(name, deserialize_message(data, cls))
            if out is not None:
                write(tf.TF_TOPIC, out[1], t_ns)
        if not self.message_info:
            def on_message_only(data):
                record(data)
                feed(data, time_ns())
            return on_message_only

        def on_message(data, info):
            record(data, info)
            t = info.get("received_timestamp", 0) if info else 0
            feed(data, t or time_ns())
        return on_message

    def _callback(self, name: str):
        """Log time = the DDS receive time from the message info where the executor
        passes it (SingleThreadedExecutor); else the time the callback runs (the
        EventsExecutor of this rclpy build fails on two-argument callbacks)."""
        write = self.writer.write
        time_ns = time.time_ns
        if not self.message_info:
            def on_message_only(data):
                write(name, data, time_ns())
            return on_message_only

        def on_message(data, info):
            t = info.get("received_timestamp", 0) if info else 0
            write(name, data, t or time_ns())
        return on_message


def run(argv: Optional[List[str]] = None, prog: str = "recorder") -> int:
    """Parse ``ros2 bag record`` style arguments and record until stopped."""
    a = build_arg_parser(prog).parse_args(argv)
    if a.storage != "mcap":
        print(f"error: storage {a.storage!r} not supported (only mcap)", file=sys.stderr)
        return 2
    if not a.all and not a.topics:
        print("error: give topics to record or -a / --all", file=sys.stderr)
        return 2
    if a.all and a.topics:
        print("error: -a / --all and a topic list exclude each other", file=sys.stderr)
        return 2
    try:
        cfg = load_config(a.config)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    executor_kind = a.executor or cfg["executor"]
    try:
        writer = BagWriter(a.output or default_output(cfg["output_prefix"]),
                           chunk_size_bytes=int(cfg["chunk_size_bytes"]),
                           chunk_max_s=float(cfg["chunk_max_s"]),
                           compression=str(cfg["compression"]))
    except (BagError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    from .bag.threaded import ThreadedBagWriter
    writer = ThreadedBagWriter(writer, nice=int(cfg["writer_thread_nice"]),
                               idle_wait_s=float(cfg["writer_idle_wait_s"]),
                               max_queued=int(cfg.get("writer_queue_max", 0)))

    import signal
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions
    # plain Python handlers (see ros_util._stop_on_signals): stop the loop, then close the bag
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    stop = {"signal": None}

    def on_signal(signum, frame):
        stop["signal"] = signum

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    node = rclpy.create_node("rosbag2_recorder")
    failure = None
    requested = None if a.all else [n if n.startswith("/") else "/" + n for n in a.topics]
    try:
        recorder = Recorder(node, writer, requested, cfg, a.include_hidden_topics,
                            a.exclude_topics, message_info=executor_kind == "single")
        if executor_kind == "events":
            from rclpy.experimental import EventsExecutor
            executor = EventsExecutor()
        else:
            executor = SingleThreadedExecutor()
        executor.add_node(node)
        node.get_logger().info(f"Recording to '{writer.path}' ({executor_kind} executor)")
        # spin_once in a loop, with discovery and the duration limit between the
        # calls: one loop for both executors, so neither depends on executor timers.
        poll_s = float(cfg["spin_poll_s"])
        period_s = float(cfg["discovery_period_s"])
        t_end = time.monotonic() + a.max_duration if a.max_duration > 0 else None
        next_discovery = time.monotonic() + period_s
        dropped_reported = 0
        try:
            while rclpy.ok() and stop["signal"] is None:
                executor.spin_once(timeout_sec=poll_s)
                if writer.error is not None:
                    failure = f"bag writer failed: {writer.error}"
                    break
                if writer.dropped > dropped_reported:
                    node.get_logger().warning(
                        f"writer queue full ({writer.max_queued}): {writer.dropped - dropped_reported} "
                        f"messages dropped ({writer.dropped} in all)")
                    dropped_reported = writer.dropped
                now = time.monotonic()
                if now >= next_discovery:
                    recorder.discover()
                    next_discovery = now + period_s
                if t_end is not None and now >= t_end:
                    break
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
    except Exception as exc:  # noqa: BLE001 - any failure: close what we can, exit 1 with the reason
        failure = f"{type(exc).__name__}: {exc}"
    finally:
        try:
            writer.close()
            counts = {t: writer.count(t) for t in writer.topics}
            print(f"Recorded {writer.message_count} messages to '{writer.path}': {counts} "
                  f"(writer queue peak {writer.queued_max}, dropped {writer.dropped})", flush=True)
        except Exception as exc:  # noqa: BLE001 - BagError, or the OS refusing a write
            failure = failure or f"closing the bag failed: {exc}"
        try:
            node.destroy_node()
        except Exception:  # noqa: BLE001 - shutting down anyway
            pass
        rclpy.try_shutdown()
    if failure:
        print(f"recorder: error: {failure}", file=sys.stderr, flush=True)
        return 1
    return 0


def main(args=None) -> int:
    """Console entry point ``recorder``."""
    argv = sys.argv[1:] if args is None else args
    from rclpy.utilities import remove_ros_args
    return run(remove_ros_args(["recorder"] + list(argv))[1:])


if __name__ == "__main__":
    sys.exit(main())
