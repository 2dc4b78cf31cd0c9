"""``ros2`` entry point: ros2cli's syntax for the subset this project uses.

Where the real ros2cli is importable, this command defers to it (it never shadows a
real ROS 2 install). Exit status: 0 success, 1 error (message on stderr), 2 usage
error or interrupted by Ctrl-C (as ros2cli: SIGINT's number).
"""
from __future__ import annotations

import argparse
import importlib.util
import signal
import sys
from typing import List, Optional

#: Discovery wait of the graph verbs [s]. Fast DDS sometimes answers a new participant
#: only at its next periodic announcement (period 3 s), so a shorter wait can miss one.
DEFAULT_SPIN_TIME_S = 3.5
#: 0: always wait the whole --spin-time (complete listings).
DEFAULT_SETTLE_S = 0.0
BAG_MODULE = "nao_sim_bridge.bag.cli"


def _real_ros2cli() -> bool:
    try:
        return importlib.util.find_spec("ros2cli") is not None
    except (ImportError, ValueError):
        return False


def _discovery_args(p):
    p.add_argument("--spin-time", type=float, default=DEFAULT_SPIN_TIME_S, metavar="S",
                   help="wait this long for the discovery of the graph, seconds (default "
                        f"{DEFAULT_SPIN_TIME_S}: Fast DDS may answer a new participant only "
                        "at its next 3 s announcement)")
    p.add_argument("--settle", type=float, default=DEFAULT_SETTLE_S, metavar="S",
                   help="stop waiting early once what was discovered has not changed for S "
                        "seconds (faster; may miss a late participant; default 0: off)")
    p.add_argument("--no-daemon", action="store_true",
                   help="accepted for ros2cli compatibility (there is no daemon here)")


def _qos_args(p, depth_default):
    p.add_argument("--qos-reliability", choices=["system_default", "reliable", "best_effort"],
                   help="QoS reliability (default: adapt to the publishers for subscribers, "
                        "reliable for pub)")
    p.add_argument("--qos-durability", choices=["system_default", "volatile", "transient_local"],
                   help="QoS durability (default: adapt to the publishers for subscribers, "
                        "volatile for pub)")
    p.add_argument("--qos-depth", type=int, default=depth_default,
                   help=f"queue size (default {depth_default})")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="ros2",
        description="ros2 (fallback): a subset of ros2cli built on rclpy, for environments "
                    "without ros2cli. Verbs: run, node list, topic list|info|echo|hz|pub, "
                    "bag (delegated to nao_sim_bridge.bag.cli).")
    cmds = parser.add_subparsers(dest="command", metavar="COMMAND")
    cmds.required = True

    run = cmds.add_parser("run", help="Run a package specific executable",
                          description="Run a console_scripts entry point of an installed "
                                      "package; the process is replaced by it (exit status, "
                                      "signals and --ros-args go to the executable).")
    run.add_argument("--prefix", help="prefix command, e.g. 'gdb -ex run --args' "
                                      "(split like a shell would)")
    run.add_argument("package_name", help="name of the ROS package")
    run.add_argument("executable_name", help="name of the executable")
    run.add_argument("argv", nargs=argparse.REMAINDER,
                     help="arguments passed to the executable (including --ros-args ...)")

    node = cmds.add_parser("node", help="Various node related sub-commands")
    node_verbs = node.add_subparsers(dest="verb", metavar="VERB")
    node_verbs.required = True
    nl = node_verbs.add_parser("list", help="Output a list of available nodes")
    nl.add_argument("-a", "--all", action="store_true",
                    help="display all nodes even hidden ones (names starting with _)")
    nl.add_argument("-c", "--count-nodes", action="store_true",
                    help="only display the number of nodes discovered")
    _discovery_args(nl)

    topic = cmds.add_parser("topic", help="Various topic related sub-commands")
    tv = topic.add_subparsers(dest="verb", metavar="VERB")
    tv.required = True

    tl = tv.add_parser("list", help="Output a list of available topics")
    tl.add_argument("-t", "--show-types", action="store_true",
                    help="additionally show the topic type")
    tl.add_argument("-c", "--count-topics", action="store_true",
                    help="only display the number of topics discovered")
    tl.add_argument("--include-hidden-topics", action="store_true",
                    help="consider hidden topics as well")
    _discovery_args(tl)

    ti = tv.add_parser("info", help="Print information about a topic")
    ti.add_argument("topic_name", help="name of the ROS topic to get info (e.g. '/chatter')")
    ti.add_argument("-v", "--verbose", action="store_true",
                    help="print detailed information like node name, node namespace, "
                         "topic type, GUID and QoS profile of the publishers and "
                         "subscribers to this topic")
    _discovery_args(ti)

    te = tv.add_parser("echo", help="Output messages from a topic",
                       description="Print each message as YAML followed by '---'.")
    te.add_argument("topic_name", help="name of the ROS topic to listen to (e.g. '/chatter')")
    te.add_argument("message_type", nargs="?",
                    help="type of the ROS message (e.g. 'std_msgs/msg/String'); "
                         "default: the type the topic is published with")
    te.add_argument("--once", action="store_true", help="print the first message received "
                                                         "and then exit")
    te.add_argument("--timeout", type=float, default=None, metavar="S",
                    help="stop after S seconds, with or without a message (exit 0, as ros2cli; "
                         "default: wait forever)")
    te.add_argument("--field", help="echo only this (dotted) field of the message, "
                                    "e.g. 'header.stamp'")
    te.add_argument("--truncate-length", "-l", type=int, default=128,
                    help="the length to truncate arrays, bytes, and strings to (default: 128)")
    te.add_argument("--full-length", "-f", action="store_true",
                    help="output all elements for arrays, bytes, and strings with a length > "
                         "'--truncate-length'")
    te.add_argument("--no-arr", action="store_true", help="don't print array fields")
    te.add_argument("--no-str", action="store_true", help="don't print string fields")
    te.add_argument("--flow-style", action="store_true", help="print collections in flow style")
    te.add_argument("-s", "--use-sim-time", action="store_true",
                    help="enable ROS simulation time (/clock)")
    _qos_args(te, 10)
    _discovery_args(te)

    th = tv.add_parser("hz", help="Print the average receiving rate to screen",
                       description="Print 'average rate' and min/max/std dev of the "
                                   "inter-arrival periods over the window, once per second of "
                                   "the measuring clock. Clock: ROS time of this node (system "
                                   "time; sim time from /clock with -s), or --wall-time.")
    th.add_argument("topic_name", help="name of the ROS topic to listen to (e.g. '/chatter')")
    th.add_argument("message_type", nargs="?", help="type of the ROS message (default: "
                                                    "the type the topic is published with)")
    th.add_argument("--window", "-w", type=int, default=10000,
                    help="window size, in # of messages, for calculating rate (default 10000)")
    th.add_argument("-s", "--use-sim-time", action="store_true",
                    help="measure receive times in simulation time from /clock, so rates "
                         "are per simulated second (lockstep runs faster than real time)")
    th.add_argument("--wall-time", action="store_true",
                    help="measure receive times with the monotonic wall clock")
    th.add_argument("--duration", type=float, default=None, metavar="S",
                    help="measure for S wall-clock seconds once the topic is found (waiting "
                         "at most S for it), then print a last block if messages arrived since "
                         "the last print (exit 1 if fewer than two messages; default: run "
                         "until Ctrl-C)")
    th.add_argument("--messages", "-n", type=int, default=0, metavar="N",
                    help="stop after N messages (with a last block, as --duration)")
    th.add_argument("--spin-time", type=float, default=DEFAULT_SPIN_TIME_S, metavar="S",
                    help="wait this long for the topic before warning "
                         f"(default {DEFAULT_SPIN_TIME_S})")

    tp = tv.add_parser("pub", help="Publish a message to a topic")
    tp.add_argument("topic_name", help="name of the ROS topic to publish to (e.g. '/chatter')")
    tp.add_argument("message_type", help="type of the ROS message (e.g. 'std_msgs/msg/String')")
    tp.add_argument("values", nargs="?", default="{}",
                    help="values to fill the message with in YAML format "
                         "(e.g. 'data: Hello World'), otherwise the message will be published "
                         "with default values")
    tp.add_argument("-r", "--rate", type=float, default=1.0,
                    help="publishing rate in Hz (default: 1)")
    tp.add_argument("-p", "--print", type=int, default=1,
                    help="only print every N-th published message (default: 1; 0: none)")
    g = tp.add_mutually_exclusive_group()
    g.add_argument("-1", "--once", action="store_true", help="publish one message and exit")
    g.add_argument("-t", "--times", type=int, default=0,
                   help="publish this number of times and then exit")
    tp.add_argument("-w", "--wait-matching-subscriptions", type=int, default=None,
                    help="wait until this many matching subscriptions exist; defaults to 1 "
                         "with --once/--times, otherwise 0")
    tp.add_argument("--max-wait-time-s", type=float, default=None,
                    help="give up waiting for subscriptions after this long (exit 1)")
    tp.add_argument("--keep-alive", type=float, default=0.1, metavar="S",
                    help="keep publishing node alive for S seconds after the last message "
                         "(default 0.1)")
    _qos_args(tp, 10)

    bag = cmds.add_parser("bag", help=f"record|play|info: delegated to {BAG_MODULE}.main",
                          add_help=False)
    bag.add_argument("bag_argv", nargs=argparse.REMAINDER)
    return parser


def _bag(argv: List[str]) -> int:
    try:
        module = importlib.import_module(BAG_MODULE)
        entry = module.main
    except ImportError as exc:
        return _err(f"ros2 bag: the bag tool {BAG_MODULE} is not available here ({exc}); "
                    "no rosbag2 is installed in this environment")
    except AttributeError:
        return _err(f"ros2 bag: {BAG_MODULE} has no main(argv)")
    rc = entry(argv)
    return rc if isinstance(rc, int) else (0 if rc is None else _err(str(rc)))


def _err(message: str, code: int = 1) -> int:
    print(message, file=sys.stderr)
    return code


def main(argv: Optional[List[str]] = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if _real_ros2cli():
        print("ros2_fallback: ros2cli is installed; running the real ros2 command",
              file=sys.stderr)
        from ros2cli.cli import main as real_main  # pragma: no cover - real ROS only
        sys.argv = ["ros2"] + argv
        return real_main()
    if argv[:1] == ["bag"]:
        # Everything after "bag" belongs to the bag tool (including --help).
        return _bag(argv[1:])
    args = build_parser().parse_args(argv)
    try:
        if args.command == "run":
            from .run import RunError, exec_executable
            argv_rest = args.argv[1:] if args.argv[:1] == ["--"] else args.argv
            try:
                exec_executable(args.package_name, args.executable_name, argv_rest, args.prefix)
            except RunError as exc:
                return _err(str(exc))
            except OSError as exc:
                return _err(f"ros2 run: cannot execute: {exc}")
        from . import verbs
        handler = {("node", "list"): verbs.node_list, ("topic", "list"): verbs.topic_list,
                   ("topic", "info"): verbs.topic_info, ("topic", "echo"): verbs.topic_echo,
                   ("topic", "hz"): verbs.topic_hz, ("topic", "pub"): verbs.topic_pub}
        return handler[(args.command, args.verb)](args)
    except KeyboardInterrupt:
        return int(signal.SIGINT)


if __name__ == "__main__":
    sys.exit(main())
