"""Small rclpy helpers shared by every node (the only place that maps the
plain-data contract onto rclpy objects)."""
from __future__ import annotations

import importlib
from dataclasses import dataclass, replace
from typing import Any, Callable, Dict, Optional, Tuple

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from .contract import Qos, Topic, topic


def msg_class(type_string: str):
    """``'sensor_msgs/msg/JointState'`` -> the message class."""
    try:
        pkg, kind, name = type_string.split("/")
    except ValueError:
        raise ValueError(f"not a ROS 2 type string (pkg/msg/Type): {type_string!r}") from None
    module = importlib.import_module(f"{pkg}.{kind}")
    return getattr(module, name)


def qos_profile(qos: Qos) -> QoSProfile:
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=qos.depth,
        reliability=ReliabilityPolicy.RELIABLE if qos.reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=(DurabilityPolicy.TRANSIENT_LOCAL if qos.transient_local
                    else DurabilityPolicy.VOLATILE),
    )


def contract_publisher(node, name: str, reliable: Optional[bool] = None):
    """A publisher for contract topic ``name`` with its type and QoS (``reliable``: override the
    contract's reliability, e.g. the bridge's ``fast_streams_reliable`` option)."""
    t: Topic = topic(name)
    qos = t.qos if reliable is None else replace(t.qos, reliable=reliable)
    return node.create_publisher(msg_class(t.type), t.node_name, qos_profile(qos))


def contract_subscription(node, name: str, callback, raw: bool = False):
    """A subscription with the contract's type and QoS; ``raw``: the callback gets the serialized bytes."""
    t: Topic = topic(name)
    return node.create_subscription(msg_class(t.type), t.node_name, callback, qos_profile(t.qos), raw=raw)


def stamp_from_seconds(t_s: float):
    """builtin_interfaces/Time from seconds (exact integer nanoseconds)."""
    from builtin_interfaces.msg import Time
    ns = int(round(t_s * 1e9))
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def seconds_from_stamp(stamp) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


def _coerce(name: str, value, default):
    """``value`` as the type of ``default`` (ints where floats are expected are fine)."""
    def bad():
        return ValueError(f"parameter {name} = {value!r}: expected {type(default).__name__}"
                          + (f" of {type(default[0]).__name__}" if isinstance(default, list) and default else ""))
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise bad()
        return value
    if isinstance(default, float):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise bad()
        return float(value)
    if isinstance(default, int):
        if isinstance(value, bool) or not isinstance(value, int):
            raise bad()
        return value
    if isinstance(default, str):
        if not isinstance(value, str):
            raise bad()
        return value
    if isinstance(default, list):
        if not isinstance(value, (list, tuple)) and not hasattr(value, "tolist"):
            raise bad()
        items = list(value)
        if default and isinstance(default[0], float):
            if any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in items):
                raise bad()
            return [float(v) for v in items]
        return items
    return value


@dataclass(frozen=True)
class ParamRule:
    """What a parameter accepts beyond its default's type (announced in its descriptor and
    checked at start and on every ``set_parameters``)."""
    range: Optional[Tuple[float, float]] = None    # inclusive bounds of a number
    choices: Optional[Tuple[str, ...]] = None      # allowed strings
    runtime: bool = False    # the node applies a change while running; otherwise read-only


def check_parameter(name: str, value, default, rule: Optional[ParamRule] = None):
    """``value`` coerced to the type of ``default`` and checked against ``rule``; ValueError
    naming the parameter and what it accepts otherwise."""
    v = _coerce(name, value, default)
    if rule is not None and rule.range is not None:
        lo, hi = rule.range
        if not (lo <= v <= hi):
            raise ValueError(f"parameter {name} = {v!r}: outside [{lo:g}, {hi:g}]")
    if rule is not None and rule.choices is not None and v not in rule.choices:
        raise ValueError(f"parameter {name} must be one of {tuple(rule.choices)}, got {v!r}")
    return v


def parameter_descriptor(default, description: str = "", rule: Optional[ParamRule] = None):
    """The ParameterDescriptor of a parameter (shown by ``ros2 param describe``)."""
    from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
    rule = rule or ParamRule()
    d = ParameterDescriptor(description=description, read_only=not rule.runtime,
                            dynamic_typing=True)   # ints are accepted where floats are expected
    if rule.range is not None and not isinstance(default, bool):
        lo, hi = rule.range
        if isinstance(default, int):
            d.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=0)]
        elif isinstance(default, float):
            d.floating_point_range = [FloatingPointRange(from_value=float(lo), to_value=float(hi),
                                                         step=0.0)]
    if rule.choices is not None:
        d.additional_constraints = "one of: " + ", ".join(rule.choices)
    if not rule.runtime:
        d.additional_constraints = (d.additional_constraints + "; " if d.additional_constraints
                                    else "") + "read at start (restart the node to change it)"
    return d


def declare_parameters_from(node, defaults: dict, rules: Optional[Dict[str, ParamRule]] = None,
                            descriptions: Optional[Dict[str, str]] = None,
                            on_change: Optional[Callable[[str, Any], None]] = None) -> dict:
    """Declare every key of ``defaults`` (a YAML mapping) as a parameter with its descriptor
    (description from ``descriptions``, range, choices, read-only unless ``rules`` marks it
    ``runtime``) and return the values in effect, coerced to the defaults' types; a wrong
    type or value is a ValueError naming it.

    Afterwards a ``set_parameters`` is refused (with the reason) when a value is of the wrong
    type or out of range, and a read-only parameter is refused by rclpy; an accepted change of
    a runtime parameter is handed to ``on_change(name, value)``.
    """
    from rclpy.exceptions import ParameterException
    rules = rules or {}
    descriptions = descriptions or {}
    out = {}
    for name, default in defaults.items():
        try:
            node.declare_parameter(name, default, parameter_descriptor(
                default, descriptions.get(name, ""), rules.get(name)))
        except ParameterException as e:        # rclpy's own range check of an override
            raise ValueError(f"parameter {name}: {e}") from None
        out[name] = check_parameter(name, node.get_parameter(name).value, default, rules.get(name))

    def validate(params):
        from rcl_interfaces.msg import SetParametersResult
        accepted = []
        for prm in params:
            if prm.name not in defaults:
                continue
            try:
                accepted.append((prm.name, check_parameter(prm.name, prm.value, defaults[prm.name],
                                                           rules.get(prm.name))))
            except ValueError as e:
                return SetParametersResult(successful=False, reason=str(e))
        for name, value in accepted:
            out[name] = value
            if on_change is not None:
                on_change(name, value)
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(validate)
    return out


#: Longest wait of one executor spin in a node's main loop [s]: a Python signal handler runs only
#: between bytecodes, so the main thread must come back from rcl_wait this often.
SPIN_POLL_S = 0.1
#: Bound of the DDS teardown after a stop [s] (Fast DDS has been seen to hang >10 s on a loaded
#: machine); past it the process exits with the status it already has.
TEARDOWN_BOUND_S = 3.0


_STOP = {"signal": None}


def stop_requested() -> bool:
    """True once SIGINT or SIGTERM arrived (see :func:`running`)."""
    return _STOP["signal"] is not None


def running() -> bool:
    """What a node's own loops check instead of ``rclpy.ok()``: the context is up and no stop
    signal arrived."""
    import rclpy
    return _STOP["signal"] is None and rclpy.ok()


def _stop_on_signals():
    """SIGINT and SIGTERM set a flag that the spin loops check (:func:`running`).

    Why not rclpy's own handlers: they shut the context down from a separate thread while the
    executor may be inside rcl_wait, which was seen to hang nodes for longer than
    start_graph.sh's grace period (issue 12 fault 11: the state manager did not stop on SIGINT
    within 10 s in 2 of 4 run.sh runs; the test fixtures had the same hang, commit 754ca2b).
    Why not raise KeyboardInterrupt from the handler: raised inside rclpy's pybind11 calls (taking
    a message) it turns into a RuntimeError and the node exits 1 (seen in
    tests/test_graph_faults.py)."""
    import signal

    def on_signal(signum, frame):
        _STOP["signal"] = signum

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)


def spin_until_stopped(executor) -> None:
    """``executor.spin()`` that comes back every ``SPIN_POLL_S`` to see whether a stop was asked."""
    while running():
        executor.spin_once(timeout_sec=SPIN_POLL_S)


def make_executor(kind: str = "single"):
    """An rclpy executor: ``single`` (SingleThreadedExecutor) or ``events`` (rclpy's
    EventsExecutor: callbacks dispatched from middleware events, so ``spin_once`` does not
    rebuild a wait set on every call, as the SingleThreadedExecutor does, about 1 ms here).
    Wall-clock timers fire on it too (measured: a 50 ms timer fired 10 times in 0.5 s of
    ``spin_once`` calls), so the bridge and the two tier nodes use it; the recorder picks its
    executor by config."""
    if kind == "events":
        from rclpy.experimental import EventsExecutor
        return EventsExecutor()
    if kind == "single":
        from rclpy.executors import SingleThreadedExecutor
        return SingleThreadedExecutor()
    raise ValueError(f"executor must be 'single' or 'events', got {kind!r}")


def node_help(make_node, argv) -> Optional[str]:
    """The usage text if the arguments before ``--ros-args`` ask for ``-h``/``--help``, else None.

    A node takes its settings as ROS parameters, so ``ros2 run PKG EXE --help`` started the node
    (the bridge a realtime simulation without end). The text lists the parameters with their
    defaults and descriptions, both from the node's parameter file (the module's ``DEFAULTS`` and
    ``DESCRIPTIONS``, what ``ros2 param describe`` shows)."""
    import os
    import sys
    argv = list(sys.argv if argv is None else argv)
    user = argv[1:argv.index("--ros-args")] if "--ros-args" in argv else argv[1:]
    if not ({"-h", "--help"} & set(user)):
        return None
    mod = sys.modules.get(getattr(make_node, "__module__", ""), None)
    pkg = (getattr(mod, "__name__", "") or "PKG").split(".")[0]
    exe = os.path.basename(argv[0]) if argv else "EXE"
    doc = ((getattr(mod, "__doc__", None) or "").strip().split("\n\n")[0]).strip()
    lines = [f"usage: ros2 run {pkg} {exe} [--ros-args -p NAME:=VALUE ... | --params-file FILE | -r FROM:=TO ...]",
             "", doc, "", "parameters (name = default: description; the node's config/*.yaml, "
             "`ros2 param describe` shows the same):"]
    defaults = getattr(mod, "DEFAULTS", {}) or {}
    desc = getattr(mod, "DESCRIPTIONS", {}) or {}
    for k, v in defaults.items():
        lines.append(f"  {k} = {v!r}: {desc.get(k, '')}".rstrip(": "))
    return "\n".join(lines)


def run_node(make_node, args=None, body=None, label: str | None = None, executor: str = "single") -> int:
    """rclpy init, the node, an executor, clean shutdown: the ``main()`` of every node.

    ``make_node()`` raising ValueError (a bad parameter) exits 2 with a one-line reason;
    ``body(node)`` (default: spin) returns the exit status; SIGINT or SIGTERM exits 0, within
    ``SPIN_POLL_S`` plus a teardown bounded by ``TEARDOWN_BOUND_S``.
    ``executor``: see :func:`make_executor`.
    """
    import os
    import sys
    import threading
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.signals import SignalHandlerOptions
    text = node_help(make_node, args)
    if text is not None:
        print(text)
        return 0
    try:
        rclpy.init(args=sys.argv if args is None else args, signal_handler_options=SignalHandlerOptions.NO)
    except Exception as e:      # rclpy's UnknownROSArgsError (not importable by a stable name): one line, exit 2
        if type(e).__name__ != "UnknownROSArgsError":
            raise
        print(f"{label or make_node.__name__}: unknown ROS arguments {e} (after --ros-args: -p NAME:=VALUE, "
              "--params-file FILE, -r FROM:=TO, ...; --help before --ros-args lists the parameters)", file=sys.stderr)
        return 2
    _stop_on_signals()
    node = None
    rc = 1
    try:
        try:
            node = make_node()
        except ValueError as e:
            print(f"{label or make_node.__name__}: bad configuration: {e}", file=sys.stderr)
            rc = 2
            return rc
        ex = make_executor(executor)
        ex.add_node(node)
        try:
            if body is None:
                spin_until_stopped(ex)
                rc = 0
                return rc
            rc = body(node)
            if stop_requested():
                rc = 0             # stopped by a signal: a clean stop, whatever the loop returned
            return rc
        except Exception:
            if not rclpy.ok() or stop_requested():
                # the context was shut down between a check and a publish: a clean stop
                rc = 0
                return rc
            raise
    except (KeyboardInterrupt, ExternalShutdownException):
        rc = 0
        return rc
    finally:
        watchdog = threading.Timer(TEARDOWN_BOUND_S, lambda: (sys.stderr.flush(), os._exit(rc)))
        watchdog.daemon = True
        watchdog.start()
        try:
            if node is not None:
                node.destroy_node()
            if rclpy.ok():
                rclpy.shutdown()
        except KeyboardInterrupt:
            pass
