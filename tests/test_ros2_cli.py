"""The fallback ``ros2`` command (ros_ws/ros2_fallback): pure parts against their
definitions, then the verbs against live nodes (talker/listener fixtures, own domain)."""
from __future__ import annotations

import math
import os
import re
import subprocess
import time
from pathlib import Path

import pytest

pytest.importorskip("ros2_fallback", reason="the fallback ros2 is installed only in the venv "
                                            "(ros_ws/setup_env.sh); a real ROS uses ros2cli")

from fixtures.graph_helpers import (FIXTURES, ROS2, START_GRAPH, LineReader, marker,  # noqa: E402
                                    ros2, ros2_for, ros2_until, wait_file_contains)
from ros2_fallback.hz import NS_PER_S, HzStats  # noqa: E402
from ros2_fallback.msg_yaml import (message_to_yaml, msg_type_class,  # noqa: E402
                                    set_message_fields, yaml_to_values)
from ros2_fallback.run import BOOTSTRAP, RunError, command_line, find_entry_point  # noqa: E402

#: Bound on waiting for a graph to come up in these tests [s].
UP_TIMEOUT_S = 60


@pytest.fixture
def cli_env(ros_domain, monkeypatch):
    """Own domain, and the fixture nodes findable by ``ros2 run nao_test_fixtures ...``."""
    old = os.environ.get("PYTHONPATH")
    monkeypatch.setenv("PYTHONPATH", str(FIXTURES) + (os.pathsep + old if old else ""))
    assert Path(ROS2).exists(), f"no fallback ros2 at {ROS2}; run ros_ws/setup_env.sh"
    return ros_domain


# ----------------------------------------------------------------- pure parts
def test_hz_stats_follow_ros2cli_definitions():
    """rate = 1/mean(dt), population std dev, window of the last N periods."""
    s = HzStats(window=3)
    t = 0
    for dt_ms in (10, 20, 30, 40):          # 4 periods, the window keeps the last 3
        s.add(NS_PER_S + t)
        t += dt_ms * 1_000_000
    s.add(NS_PER_S + t)
    r = s.result()
    dts = [0.020, 0.030, 0.040]
    mean = sum(dts) / 3
    assert r.window == 3
    assert r.rate_hz == pytest.approx(1 / mean)
    assert (r.min_s, r.max_s) == pytest.approx((0.020, 0.040))
    assert r.std_dev_s == pytest.approx(math.sqrt(sum((d - mean) ** 2 for d in dts) / 3))
    assert re.fullmatch(r"average rate: 33\.333\n\tmin: 0\.020s max: 0\.040s "
                        r"std dev: 0\.00816s window: 3", r.format())


def test_hz_stats_print_once_per_clock_second_and_reset_on_time_jump():
    s = HzStats()
    printed = []
    for k in range(1, 302):                 # 100 Hz for 3 s of this clock
        s.add(k * 10_000_000)
        if (r := s.due()) is not None:
            printed.append(r)
    assert len(printed) == 2                # the first second only starts the period
    assert all(r.rate_hz == pytest.approx(100.0) for r in printed)
    s.add(0)                                # sim clock not running: ignored
    s.add(5_000_000)                        # time went backwards: statistics restart
    assert s.resets == 1 and s.result() is None
    with pytest.raises(ValueError, match="window"):
        HzStats(window=0)


def test_message_yaml_matches_ros2_echo_layout():
    from sensor_msgs.msg import JointState
    m = JointState(name=["HeadYaw", "HeadPitch"], position=[0.5, -1.0])
    m.header.frame_id = "torso"
    assert message_to_yaml(m) == (
        "header:\n  stamp:\n    sec: 0\n    nanosec: 0\n  frame_id: torso\n"
        "name:\n- HeadYaw\n- HeadPitch\nposition:\n- 0.5\n- -1.0\nvelocity: []\neffort: []\n")
    assert message_to_yaml(m, no_arr=True).count("<sequence type") == 4


def test_set_message_fields_fills_nested_and_rejects_bad_input():
    cls = msg_type_class("geometry_msgs/msg/WrenchStamped")
    w = set_message_fields(cls(), yaml_to_values(
        "{header: {frame_id: torso}, wrench: {force: {x: 1, z: -2.5}}}"))
    assert (w.header.frame_id, w.wrench.force.x, w.wrench.force.z) == ("torso", 1.0, -2.5)
    assert isinstance(w.wrench.force.x, float)
    f = set_message_fields(msg_type_class("std_msgs/Float64MultiArray")(),
                           {"data": [1, 2], "layout": {"dim": [{"label": "cells", "size": 2}]}})
    assert list(f.data) == [1.0, 2.0] and f.layout.dim[0].label == "cells"
    for text, msg in [("{dat: x}", r"no field 'dat' \(fields: data\)"),
                      ("[1, 2]", "must be a YAML mapping"), ("{data: [1]}", "expects a string"),
                      ("{data: : :}", "not valid YAML")]:
        with pytest.raises(ValueError, match=msg):
            set_message_fields(msg_type_class("std_msgs/msg/String")(), yaml_to_values(text))
    with pytest.raises(ValueError, match="expects a number"):
        set_message_fields(cls(), {"wrench": {"force": {"x": "abc"}}})
    for bad in ("std_msgs/msg/Nope", "nope_msgs/msg/X", "String"):
        with pytest.raises(ValueError, match="invalid"):
            msg_type_class(bad)


def test_run_resolves_console_scripts_of_project_packages():
    ep = find_entry_point("nao_sim_bridge", "bridge")
    assert ep.value == "nao_sim_bridge.bridge_node:main"
    cmd = command_line("nao_sim_bridge", "bridge", ["--ros-args", "-p", "a:=1"])
    assert cmd[1:3] == ["-c", BOOTSTRAP] and cmd[-4:] == [ep.value, "--ros-args", "-p", "a:=1"]
    with pytest.raises(RunError, match="Package 'no_such_pkg' not found"):
        find_entry_point("no_such_pkg", "x")
    with pytest.raises(RunError, match="No executable found"):
        find_entry_point("nao_sim_bridge", "no_such_exe")


# ----------------------------------------------------------------- the command
def test_run_unknown_package_or_executable_fails_clearly(cli_env):
    r = ros2("run", "no_such_pkg", "talker")
    assert r.returncode != 0 and "Package 'no_such_pkg' not found" in r.stderr
    r = ros2("run", "nao_sim_bridge", "no_such_exe")
    assert r.returncode != 0 and "No executable found" in r.stderr
    assert "Traceback" not in r.stderr


def test_run_execs_the_node_itself(cli_env, procs):
    """Same pid as `ros2 run` (os.execv), and the node's exit status comes back."""
    mark = marker()
    p = procs.start([ROS2, "run", "nao_test_fixtures", "talker", "--die-after-s", "1.0",
                     "--tag", mark])
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline and p.poll() is None:
        cmd = Path(f"/proc/{p.pid}/cmdline").read_bytes().decode(errors="replace")
        if "talker:main" in cmd:
            break
        time.sleep(0.05)
    assert "talker:main" in cmd and mark in cmd
    assert p.wait(timeout=30) == 5          # talker.DIED_EXIT_CODE


def test_help_tells_each_verb(cli_env):
    r = ros2("topic", "hz", "--help")
    assert r.returncode == 0 and "--use-sim-time" in r.stdout and "--duration" in r.stdout
    r = ros2("topic", "pub", "--help")
    assert r.returncode == 0 and "--once" in r.stdout and "--rate" in r.stdout
    r = ros2("topic", "nope")
    assert r.returncode == 2 and "invalid choice" in r.stderr


def test_pub_bad_field_is_a_clear_error(cli_env):
    r = ros2("topic", "pub", "--once", "/x", "std_msgs/msg/String", "{dat: 1}")
    assert r.returncode == 1
    assert "Failed to populate field" in r.stderr and "'dat'" in r.stderr
    assert "Traceback" not in r.stderr


def test_bag_dispatches_to_the_bag_tool_or_says_it_is_missing(cli_env):
    import importlib.util
    import sys
    if importlib.util.find_spec("nao_sim_bridge.bag") is None or \
            importlib.util.find_spec("nao_sim_bridge.bag.cli") is None:
        r = ros2("bag", "info", "x")
        assert r.returncode == 1 and "nao_sim_bridge.bag.cli" in r.stderr
        return
    # same output and status as calling nao_sim_bridge.bag.cli.main(argv_after_bag)
    direct = subprocess.run([sys.executable, "-c", "import sys; from nao_sim_bridge.bag.cli "
                             "import main; sys.exit(main(['info', '--help']))"],
                            capture_output=True, text=True, timeout=60)
    r = ros2("bag", "info", "--help", timeout=60)
    assert (r.returncode, r.stdout) == (direct.returncode, direct.stdout)


def _start_graph(procs, tmp_path, *specs, extra=()):
    p = procs.start(["bash", str(START_GRAPH), "--log-dir", str(tmp_path / "log"), *extra,
                     *[a for s in specs for a in ("--node", s)]])
    out = LineReader(p)
    out.wait_for(r"all \d+ nodes up", UP_TIMEOUT_S)
    return p, out


def test_introspection_of_a_live_graph(cli_env, procs, tmp_path):
    mark = marker()
    _start_graph(procs, tmp_path,
                 f"tk: nao_test_fixtures talker --topic chatter --tag {mark} "
                 "--ros-args -r __node:=tk",
                 f"ls: nao_test_fixtures listener --topic chatter --tag {mark} "
                 "--ros-args -r __node:=ls",
                 f"ls_pub: nao_test_fixtures listener --topic pubtest --tag {mark} "
                 "--ros-args -r __node:=ls_pub")

    r = ros2_until(lambda r: {"/tk", "/ls", "/ls_pub"} <= set(r.stdout.split()), "node", "list")
    assert r.returncode == 0
    assert {"/tk", "/ls", "/ls_pub"} <= set(r.stdout.split()), r.stdout
    assert not any(n.startswith("/_") for n in r.stdout.split())   # hidden CLI nodes

    r = ros2_until(lambda r: "/pubtest [std_msgs/msg/String]" in r.stdout, "topic", "list", "-t")
    assert "/chatter [std_msgs/msg/String]" in r.stdout.splitlines(), r.stdout
    assert "/pubtest [std_msgs/msg/String]" in r.stdout.splitlines(), r.stdout

    expected = ["Type: std_msgs/msg/String", "Publisher count: 1", "Subscription count: 1"]
    r = ros2_until(lambda r: r.stdout.splitlines() == expected, "topic", "info", "/chatter")
    assert r.stdout.splitlines() == expected, r.stdout
    r = ros2_until(lambda r: "Publisher count: 1\n" in r.stdout
                   and "Subscription count: 1\n" in r.stdout, "topic", "info", "chatter", "-v")
    blocks = r.stdout.split("\n\n")
    assert blocks[:2] == ["Type: std_msgs/msg/String", "Publisher count: 1"], r.stdout
    pub = blocks[2].splitlines()
    assert pub[:3] == ["Node name: tk", "Node namespace: /", "Topic type: std_msgs/msg/String"]
    assert "Endpoint type: PUBLISHER" in pub and "QoS profile:" in pub
    assert any(re.fullmatch(r"GID: ([0-9a-f]{2}\.){15}[0-9a-f]{2}", x) for x in pub), pub
    assert "  Reliability: RELIABLE" in pub
    assert blocks[3] == "Subscription count: 1"
    assert "Node name: ls" in blocks[4] and "Endpoint type: SUBSCRIPTION" in blocks[4]

    r = ros2("topic", "info", "/no_such_topic", "--spin-time", "1")
    assert r.returncode == 1 and "Unknown topic '/no_such_topic'" in r.stderr

    r = ros2("topic", "echo", "/chatter", "--once", "--timeout", "20")
    assert r.returncode == 0, r.stderr
    assert re.fullmatch(r"data: hello \d+\n---\n", r.stdout), r.stdout

    r = ros2("topic", "pub", "--once", "/pubtest", "std_msgs/msg/String", "{data: ping}",
             "--max-wait-time-s", "20")
    assert r.returncode == 0, r.stderr
    assert "publisher: beginning loop" in r.stdout
    assert "publishing #1: std_msgs.msg.String(data='ping')" in r.stdout
    wait_file_contains(tmp_path / "log" / "ls_pub.log", "I heard: ping", 20)


def test_hz_measures_sim_time_when_asked(cli_env, procs, tmp_path):
    """The talker publishes /clock advancing 50 ms per message, so in sim time the rate
    is 1 / 0.05 s = 20 Hz whatever the wall-clock pacing (here about twice real time)."""
    mark = marker()
    _start_graph(procs, tmp_path,
                 f"tk: nao_test_fixtures talker --sim-dt-s 0.05 --period-s 0.025 --tag {mark} "
                 "--ros-args -r __node:=tk")
    out = ros2_for(7, "topic", "hz", "/chatter", "--use-sim-time")      # Ctrl-C after 7 s
    blocks = re.findall(r"average rate: ([0-9.]+)\n\tmin: ([0-9.]+)s max: ([0-9.]+)s "
                        r"std dev: ([0-9.]+)s window: (\d+)", out)
    assert blocks, out
    rate, lo, hi, _std, window = blocks[-1]
    assert int(window) >= 10
    # the window's mean period telescopes to (t_last - t_first) / n: exact up to one
    # message where /clock and the message arrive in swapped order
    assert float(rate) == pytest.approx(20.0, rel=1.0 / int(window) + 1e-3)
    assert float(lo) <= 0.05 <= float(hi)

    r = ros2("topic", "hz", "/chatter", "--messages", "15", "--window", "5", timeout=40)
    assert r.returncode == 0, r.stderr
    last = re.findall(r"window: (\d+)", r.stdout)
    assert last and last[-1] == "5", r.stdout


def test_echo_adapts_to_a_latched_publisher(cli_env, procs):
    """A message published before echo started reaches it only if echo's subscription
    takes the publisher's TRANSIENT_LOCAL durability (ros2cli's QoS adaptation)."""
    pub = procs.start([ROS2, "topic", "pub", "-t", "1", "-w", "0", "--keep-alive", "60",
                       "--qos-durability", "transient_local", "/latched",
                       "std_msgs/msg/String", "{data: latched}"])
    LineReader(pub).wait_for(r"publishing #1", 30)
    r = ros2("topic", "echo", "/latched", "--once", "--timeout", "20")
    assert r.returncode == 0, r.stderr
    assert r.stdout == "data: latched\n---\n"
    # 10 s: long enough for discovery on a loaded machine (with 3 s the fallback once found no
    # publisher at all and exited 1, "no publisher of /latched", a different path than this checks)
    r = ros2("topic", "echo", "/latched", "--once", "--timeout", "10",
             "--qos-durability", "volatile")
    # nothing reaches a volatile reader; like ros2cli, the timeout then ends it with status 0
    assert r.returncode == 0 and r.stdout == "", (r.returncode, r.stdout)


def test_defers_to_a_real_ros2cli(cli_env, tmp_path):
    """Where ros2cli is importable the fallback never answers itself."""
    fake = tmp_path / "ros2cli"
    fake.mkdir()
    (fake / "__init__.py").write_text("")
    (fake / "cli.py").write_text("import sys\n"
                                 "def main():\n    print('REAL', sys.argv[1:])\n    return 7\n")
    env = dict(os.environ, PYTHONPATH=f"{tmp_path}{os.pathsep}{os.environ['PYTHONPATH']}")
    r = subprocess.run([ROS2, "node", "list"], capture_output=True, text=True, timeout=30,
                       env=env)
    assert r.returncode == 7 and r.stdout == "REAL ['node', 'list']\n"
    assert "ros2cli is installed" in r.stderr
