"""The rclpy side of the fallback ``ros2``: graph queries and topic verbs.

Each invocation creates one hidden node ``_ros2cli_fallback_<pid>`` (hidden nodes,
names starting with ``_``, are left out of ``node list`` as ros2cli does), waits for
discovery, does its work and shuts down. Functions return an exit status; an error
is printed on stderr in ros2cli's words.
"""
from __future__ import annotations

import os
import sys
import time
from typing import Callable, List, Optional, Tuple

import rclpy
from rclpy.parameter import Parameter
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy,
                       qos_profile_sensor_data)

from .hz import HzStats
from .msg_yaml import (message_to_yaml, msg_type_class, set_message_fields, value_to_yaml,
                       yaml_to_values)

#: Poll period of the graph cache while waiting for discovery [s].
GRAPH_POLL_S = 0.05


def fail(message: str, code: int = 1) -> int:
    print(message, file=sys.stderr)
    return code


def absolute_topic(name: str) -> str:
    return name if name.startswith("/") else "/" + name


class DirectNode:
    """Context manager: an initialised rclpy context with one hidden CLI node."""

    def __init__(self, use_sim_time: bool = False):
        self.use_sim_time = use_sim_time
        self.node = None

    def __enter__(self):
        overrides = [Parameter("use_sim_time", Parameter.Type.BOOL, True)] \
            if self.use_sim_time else []
        # Fast DDS logs transport errors (e.g. "Failed init_port ... open_and_lock_file
        # failed" when a shared-memory port is locked) on stdout while the participant is
        # made: send them to stderr, stdout carries only the command's output.
        sys.stdout.flush()
        saved = os.dup(1)
        try:
            os.dup2(2, 1)
            rclpy.init(args=[])
            self.node = rclpy.create_node(f"_ros2cli_fallback_{os.getpid()}",
                                          start_parameter_services=False,
                                          parameter_overrides=overrides)
        finally:
            os.dup2(saved, 1)
            os.close(saved)
        return self.node

    def __exit__(self, *exc):
        try:
            self.node.destroy_node()
        finally:
            rclpy.try_shutdown()
        return False


def spin_for(node, seconds: float):
    """Let callbacks run for ``seconds``."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=min(GRAPH_POLL_S, max(0.0, end - time.monotonic())))


def wait_until(node, predicate: Callable[[], bool], timeout_s: Optional[float]) -> bool:
    """Spin until ``predicate()`` holds or ``timeout_s`` passes (None: forever)."""
    end = None if timeout_s is None else time.monotonic() + timeout_s
    while True:
        if predicate():
            return True
        if end is not None and time.monotonic() >= end:
            return False
        rclpy.spin_once(node, timeout_sec=GRAPH_POLL_S)


def settled(node, snapshot: Callable[[], object], spin_time_s: float, settle_s: float,
            ready: Callable[[object], bool] = bool):
    """Discovery wait for listings: poll ``snapshot()`` for ``spin_time_s``; returns the
    last snapshot. With ``settle_s`` > 0, stop early once ``ready(snapshot)`` holds and
    the snapshot has not changed for ``settle_s`` (faster, but it can miss a participant
    that Fast DDS discovers late: that takes up to one announcement period)."""
    start = time.monotonic()
    last = snapshot()
    changed_at = start
    while time.monotonic() - start < spin_time_s:
        rclpy.spin_once(node, timeout_sec=GRAPH_POLL_S)
        now = snapshot()
        if now != last:
            last, changed_at = now, time.monotonic()
        elif settle_s > 0 and ready(last) and time.monotonic() - changed_at >= settle_s:
            break
    return last


def own_name(node) -> str:
    return node.get_namespace().rstrip("/") + "/" + node.get_name()


# --------------------------------------------------------------------------- node
def node_names(node, include_hidden: bool) -> List[str]:
    names = []
    for name, ns in node.get_node_names_and_namespaces():
        if not include_hidden and name.startswith("_"):
            continue
        names.append(ns.rstrip("/") + "/" + name)
    return sorted(set(names))


def node_list(args) -> int:
    with DirectNode() as node:
        me = own_name(node)
        names = settled(node, lambda: [n for n in node_names(node, args.all) if n != me],
                        args.spin_time, args.settle)
    if args.count_nodes:
        print(len(names))
    else:
        for n in names:
            print(n)
    return 0


# --------------------------------------------------------------------------- topic
def _hidden_topic(name: str) -> bool:
    return any(part.startswith("_") for part in name.split("/"))


def topics(node, include_hidden: bool) -> List[Tuple[str, List[str]]]:
    return sorted((n, list(t)) for n, t in node.get_topic_names_and_types()
                  if include_hidden or not _hidden_topic(n))


def topic_list(args) -> int:
    with DirectNode() as node:
        me = own_name(node)
        snap = settled(node, lambda: ([n for n in node_names(node, True) if n != me],
                                      topics(node, args.include_hidden_topics)),
                       args.spin_time, args.settle, ready=lambda s: bool(s[0]))
        found = snap[1]
    if args.count_topics:
        print(len(found))
        return 0
    for name, types in found:
        print(f"{name} [{', '.join(types)}]" if args.show_types else name)
    return 0


def _topic_types(node, name: str) -> Optional[List[str]]:
    for n, t in node.get_topic_names_and_types():
        if n == name:
            return list(t)
    return None


def topic_info(args) -> int:
    name = absolute_topic(args.topic_name)
    with DirectNode() as node:
        me = own_name(node)
        settled(node, lambda: ([n for n in node_names(node, True) if n != me],
                               node.count_publishers(name), node.count_subscribers(name)),
                args.spin_time, args.settle, ready=lambda s: bool(s[0]))
        types = _topic_types(node, name)
        if types is None:
            return fail(f"Unknown topic '{name}'")
        end = "\n\n" if args.verbose else "\n"
        print("Type: %s" % (types[0] if len(types) == 1 else types), end=end)
        print("Publisher count: %d" % node.count_publishers(name), end=end)
        if args.verbose:
            for info in node.get_publishers_info_by_topic(name):
                print(info, end=end)
        print("Subscription count: %d" % node.count_subscribers(name), end=end)
        if args.verbose:
            for info in node.get_subscriptions_info_by_topic(name):
                print(info, end=end)
    return 0


_RELIABILITY = {"reliable": ReliabilityPolicy.RELIABLE, "best_effort": ReliabilityPolicy.BEST_EFFORT,
                "system_default": ReliabilityPolicy.SYSTEM_DEFAULT}
_DURABILITY = {"volatile": DurabilityPolicy.VOLATILE,
               "transient_local": DurabilityPolicy.TRANSIENT_LOCAL,
               "system_default": DurabilityPolicy.SYSTEM_DEFAULT}


def adapted_qos(node, name: str, args) -> QoSProfile:
    """ros2cli's choice for subscribers: explicit --qos-* values win; otherwise
    RELIABLE if every publisher offers it (else BEST_EFFORT), TRANSIENT_LOCAL if every
    publisher offers it (else VOLATILE)."""
    pubs = node.get_publishers_info_by_topic(name)
    if args.qos_reliability:
        rel = _RELIABILITY[args.qos_reliability]
    elif pubs and all(p.qos_profile.reliability == ReliabilityPolicy.RELIABLE for p in pubs):
        rel = ReliabilityPolicy.RELIABLE
    else:
        rel = ReliabilityPolicy.BEST_EFFORT
    if args.qos_durability:
        dur = _DURABILITY[args.qos_durability]
    elif pubs and all(p.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in pubs):
        dur = DurabilityPolicy.TRANSIENT_LOCAL
    else:
        dur = DurabilityPolicy.VOLATILE
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=args.qos_depth,
                      reliability=rel, durability=dur)


def _resolve_type(node, name: str, given: Optional[str], timeout_s: Optional[float],
                  spin_time_s: float):
    """The message class of topic ``name`` (``given`` or discovered); None on timeout."""
    if given:
        return msg_type_class(given)
    found = wait_until(node, lambda: _topic_types(node, name) is not None,
                       spin_time_s if timeout_s is None else min(spin_time_s, timeout_s))
    if not found:
        print(f"WARNING: topic [{name}] does not appear to be published yet", file=sys.stderr)
        rest = None if timeout_s is None else max(0.0, timeout_s - spin_time_s)
        if not wait_until(node, lambda: _topic_types(node, name) is not None, rest):
            return None
    types = _topic_types(node, name)
    if len(types) > 1:
        raise ValueError(f"topic {name} has several types {types}; give one")
    return msg_type_class(types[0])


def _field(msg, path: Optional[str]):
    if not path:
        return msg
    for part in path.split("."):
        if not hasattr(msg, part):
            raise ValueError(f"Invalid field '{path}': no '{part}' in {type(msg).__name__}")
        msg = getattr(msg, part)
    return msg


def topic_echo(args) -> int:
    name = absolute_topic(args.topic_name)
    with DirectNode(use_sim_time=args.use_sim_time) as node:
        try:
            cls = _resolve_type(node, name, args.message_type, args.timeout, args.spin_time)
        except ValueError as exc:
            return fail(str(exc))
        if cls is None:
            return fail(f"ros2 topic echo: no publisher of {name} within {args.timeout} s")
        # Let publishers' QoS be discovered before adapting to them.
        wait_until(node, lambda: node.count_publishers(name) > 0,
                   min(args.spin_time, args.timeout or args.spin_time))
        qos = adapted_qos(node, name, args)
        state = {"n": 0, "error": None}

        def on_msg(msg):
            if args.once and state["n"] >= 1:
                return
            try:
                value = _field(msg, args.field)
            except ValueError as exc:
                state["error"] = str(exc)
                return
            state["n"] += 1
            truncate = None if args.full_length else args.truncate_length
            if hasattr(value, "get_fields_and_field_types"):
                text = message_to_yaml(value, truncate_length=truncate,
                                       no_arr=args.no_arr, no_str=args.no_str,
                                       flow_style=args.flow_style)
            else:
                text = value_to_yaml(value, truncate_length=truncate, no_arr=args.no_arr,
                                     no_str=args.no_str, flow_style=args.flow_style)
            sys.stdout.write(text + "---\n")
            sys.stdout.flush()

        node.create_subscription(cls, name, on_msg, qos)
        done = lambda: state["error"] is not None or (args.once and state["n"] >= 1)  # noqa: E731
        wait_until(node, done, args.timeout)
        if state["error"]:
            return fail(state["error"])
        # --timeout without a message is not an error for ros2cli: exit 0 with nothing printed
    return 0


def topic_hz(args) -> int:
    name = absolute_topic(args.topic_name)
    with DirectNode(use_sim_time=args.use_sim_time) as node:
        try:
            cls = _resolve_type(node, name, args.message_type, args.duration, args.spin_time)
        except ValueError as exc:
            return fail(str(exc))
        if cls is None:
            return fail(f"ros2 topic hz: no publisher of {name} within {args.duration} s")
        stats = HzStats(window=args.window)
        clock = node.get_clock()
        state = {"n": 0}

        def on_msg(_msg):
            stats.add(clock.now().nanoseconds if not args.wall_time else time.monotonic_ns())
            state["n"] += 1
            res = stats.due()
            if res is not None:
                print(res.format(), flush=True)

        node.create_subscription(cls, name, on_msg, qos_profile_sensor_data)
        enough = lambda: bool(args.messages) and state["n"] >= args.messages  # noqa: E731
        wait_until(node, enough, args.duration)
        if args.duration is not None or args.messages:
            res = stats.final()
            if res is not None:
                print(res.format(), flush=True)
            elif stats.result() is None:
                return fail(f"ros2 topic hz: fewer than two messages on {name}")
    return 0


def topic_pub(args) -> int:
    name = absolute_topic(args.topic_name)
    try:
        cls = msg_type_class(args.message_type)
        msg = set_message_fields(cls(), yaml_to_values(args.values))
    except ValueError as exc:
        return fail(f"Failed to populate field: {exc}")
    times = 1 if args.once else args.times
    wait_n = args.wait_matching_subscriptions
    if wait_n is None:
        wait_n = 1 if times else 0
    qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=args.qos_depth,
                     reliability=_RELIABILITY[args.qos_reliability or "reliable"],
                     durability=_DURABILITY[args.qos_durability or "volatile"])
    with DirectNode() as node:
        pub = node.create_publisher(cls, name, qos)
        if wait_n and not wait_until(node, lambda: pub.get_subscription_count() >= wait_n,
                                     args.max_wait_time_s):
            return fail(f"Timed out waiting for {wait_n} matching subscription(s) on {name}")
        print("publisher: beginning loop")
        n = 0
        period = 1.0 / args.rate
        next_t = time.monotonic()
        while True:
            n += 1
            pub.publish(msg)
            if args.print and (n - 1) % args.print == 0:
                print(f"publishing #{n}: {msg!r}\n", flush=True)
            if times and n >= times:
                break
            next_t += period
            spin_for(node, max(0.0, next_t - time.monotonic()))
        spin_for(node, args.keep_alive)
    return 0
