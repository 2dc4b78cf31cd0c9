"""ros_ws/start_graph.sh: starts nodes with `ros2 run`, waits for discovery, stops every
process cleanly, and tells with its exit status what happened (see its --help)."""
from __future__ import annotations

import os
import re
import signal
import subprocess
import time

import pytest

from fixtures.graph_helpers import (FIXTURES, ROOT, START_GRAPH, LineReader, marker,
                                    processes_with, ros2, ros2_for, ros2_until)

UP_TIMEOUT_S = 60
#: Bound on one whole start_graph.sh run in these tests [s].
RUN_TIMEOUT_S = 90
EXIT_OK, EXIT_USAGE, EXIT_NOT_DISCOVERED, EXIT_DIED, EXIT_FORCED = 0, 2, 3, 4, 5


@pytest.fixture
def graph_env(ros_domain, monkeypatch):
    """Own domain; the fixture nodes are found by the fallback's `ros2 run` (venv only:
    a real ROS `ros2 run` looks in the ament index, where they are not)."""
    pytest.importorskip("ros2_fallback", reason="the fixture nodes need the fallback ros2 run")
    old = os.environ.get("PYTHONPATH")
    monkeypatch.setenv("PYTHONPATH", str(FIXTURES) + (os.pathsep + old if old else ""))
    return ros_domain


def run_graph(*args, timeout=RUN_TIMEOUT_S):
    return subprocess.run(["bash", str(START_GRAPH), *map(str, args)], capture_output=True,
                          text=True, timeout=timeout, cwd=ROOT)


def assert_no_leftovers(mark, timeout_s=5.0):
    end = time.monotonic() + timeout_s
    while (left := processes_with(mark)) and time.monotonic() < end:
        time.sleep(0.1)
    assert not left, f"processes left behind: {left}"


def test_help_documents_the_exit_codes():
    r = run_graph("--help")
    assert r.returncode == 0
    for code, words in [(0, "stopped by --timeout, --until or a signal"), (2, "usage error"),
                        (3, "not discovered within --discovery-timeout"),
                        (4, "exited before the graph was stopped"), (5, "SIGKILL")]:
        assert f"  {code}  " in r.stdout and words in r.stdout, (code, words)


@pytest.mark.parametrize("args, message", [
    (["--node", "no colon here"], "expected 'NODE_NAME: PKG EXE"),
    (["--node", "a: onlypkg"], "needs 'PKG EXE'"),
    (["--node", "a: p e", "--node", "a: p e"], "given twice"),
    (["--bogus"], "unknown option"),
    (["/no/such/graph.file"], "cannot read graph file"),
    (["--timeout", "soon", "--node", "a: p e"], "needs a number"),
    ([], "no nodes given"),
])
def test_usage_errors_exit_2(args, message):
    r = run_graph(*args, timeout=30)
    assert r.returncode == EXIT_USAGE and message in r.stderr, r.stderr


def test_graph_file_runs_until_timeout_and_stops_cleanly(graph_env, tmp_path):
    mark = marker()
    graph = tmp_path / "demo.graph"
    graph.write_text(
        "# talker and listener\n"
        f"tk: nao_test_fixtures talker --tag {mark} --ros-args -r __node:=tk\n"
        "\n"
        f"/ls: nao_test_fixtures listener --tag {mark} --ros-args -r __node:=ls  # comment\n")
    log_dir = tmp_path / "log"
    r = run_graph(graph, "--timeout", "2", "--log-dir", log_dir)
    assert r.returncode == EXIT_OK, r.stdout + r.stderr
    assert "all 2 nodes up" in r.stdout and "--timeout 2 s reached" in r.stdout
    assert "tk exited with status 0" in r.stdout and "/ls exited with status 0" in r.stdout
    assert "I heard: hello" in (log_dir / "ls.log").read_text()   # the graph really ran
    assert_no_leftovers(mark)


def test_node_never_discovered_exits_3_and_leaves_nothing(graph_env, tmp_path):
    mark = marker()
    r = run_graph("--discovery-timeout", "3", "--grace", "2", "--log-dir", tmp_path,
                  "--node", f"ghost: nao_test_fixtures talker --tag {mark} "
                            "--ros-args -r __node:=not_ghost")
    assert r.returncode == EXIT_NOT_DISCOVERED, r.stdout + r.stderr
    assert "not discovered within 3 s: ghost" in r.stdout
    assert_no_leftovers(mark)


def test_until_node_finishing_stops_the_graph_with_0(graph_env, tmp_path):
    mark = marker()
    r = run_graph("--log-dir", tmp_path, "--timeout", "60", "--until", "tk",
                  "--node", f"ls: nao_test_fixtures listener --tag {mark} --ros-args -r __node:=ls",
                  "--node", f"tk: nao_test_fixtures talker --count 100 --tag {mark} "
                            "--ros-args -r __node:=tk")
    assert r.returncode == 0, r.stdout + r.stderr
    assert "tk finished (exit 0)" in r.stdout
    assert "ls exited with status 0" in r.stdout
    assert_no_leftovers(mark)
    r = run_graph("--until", "nobody", "--node", "a: p e")
    assert r.returncode == 2 and "no such node" in r.stderr


def test_node_dying_early_exits_4_and_stops_the_rest(graph_env, tmp_path):
    mark = marker()
    r = run_graph("--log-dir", tmp_path, "--timeout", "60",
                  "--node", f"ls: nao_test_fixtures listener --tag {mark} --ros-args -r __node:=ls",
                  "--node", f"tk: nao_test_fixtures talker --die-after-s 4 --tag {mark} "
                            "--ros-args -r __node:=tk")
    assert r.returncode == EXIT_DIED, r.stdout + r.stderr
    assert "tk exited early with status 5" in r.stdout          # talker.DIED_EXIT_CODE
    assert "dying on purpose" in r.stdout                       # its log tail is shown
    assert_no_leftovers(mark)


def test_node_ignoring_sigint_is_terminated_exit_5(graph_env, tmp_path):
    mark = marker()
    r = run_graph("--log-dir", tmp_path, "--timeout", "1", "--grace", "1",
                  "--node", f"tk: nao_test_fixtures talker --ignore-sigint --tag {mark} "
                            "--ros-args -r __node:=tk")
    assert r.returncode == EXIT_FORCED, r.stdout + r.stderr
    assert "tk still running: sending SIGTERM" in r.stdout
    assert_no_leftovers(mark)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signal_to_the_script_stops_everything(graph_env, procs, tmp_path, sig):
    mark = marker()
    p = procs.start(["bash", str(START_GRAPH), "--log-dir", str(tmp_path),
                     "--node", f"tk: nao_test_fixtures talker --tag {mark} "
                               "--ros-args -r __node:=tk",
                     "--node", f"ls: nao_test_fixtures listener --tag {mark} "
                               "--ros-args -r __node:=ls"])
    out = LineReader(p)
    out.wait_for(r"all 2 nodes up", UP_TIMEOUT_S)
    # each node runs in its own process group, none in the script's
    # the nodes (the bootstrap's argv[1] is PKG/EXE), not the script or its subshells
    node_pids = [pid for pid, cmd in processes_with(mark) if "nao_test_fixtures/" in cmd]
    assert len(node_pids) == 2
    assert all(os.getpgid(pid) == pid != os.getpgid(p.pid) for pid in node_pids)
    os.kill(p.pid, sig)
    assert p.wait(timeout=30) == EXIT_OK, out.text()
    text = out.text()
    assert f"stopping: {sig.name}" in text
    assert "tk exited with status 0" in text and "ls exited with status 0" in text
    assert_no_leftovers(mark)


def test_real_bridge_graph_starts_and_stops(graph_env, procs, tmp_path):
    """ros_ws/graphs/bridge.graph: the project's bridge node through `ros2 run`, lighter
    for the test (no 0.5 ms copies, a quarter of real time); its 20 ms joint states
    come at 1 / 0.020 s = 50 Hz of sim time."""
    lines = [ln for ln in (ROOT / "ros_ws" / "graphs" / "bridge.graph").read_text().splitlines()
             if ln.strip() and not ln.lstrip().startswith("#")]
    assert len(lines) == 1 and "--ros-args" in lines[0]
    graph = tmp_path / "bridge_light.graph"
    graph.write_text(lines[0] + " -p publish_fast_streams:=false -p real_time_factor:=0.25\n")
    p = procs.start(["bash", str(START_GRAPH), "--log-dir", str(tmp_path / "log"), str(graph)])
    out = LineReader(p)
    out.wait_for(r"all 1 nodes up", UP_TIMEOUT_S)
    r = ros2_until(lambda r: "/clock [rosgraph_msgs/msg/Clock]" in r.stdout, "topic", "list",
                   "-t")
    assert "/clock [rosgraph_msgs/msg/Clock]" in r.stdout.splitlines(), r.stdout
    assert "/joint_states_20ms [sensor_msgs/msg/JointState]" in r.stdout.splitlines()
    # `topic hz -s` prints once per second of sim time: at a quarter of real time that is every
    # 4 s of wall time after its subscription is matched, so 6 s gave no line on a loaded machine
    hz_out = ros2_for(14, "topic", "hz", "/joint_states_20ms", "-s")   # Ctrl-C after 14 s
    rates = re.findall(r"average rate: ([0-9.]+)\n.*window: (\d+)", hz_out)
    assert rates, hz_out
    rate, window = float(rates[-1][0]), int(rates[-1][1])
    assert window >= 10
    # receive times are read from the newest /clock: a few 0.5 ms steps of jitter at the
    # window's two ends, over a window of >= 10 periods of 20 ms
    assert rate == pytest.approx(50.0, rel=0.05)
    os.kill(p.pid, signal.SIGINT)
    assert p.wait(timeout=30) == EXIT_OK, out.text()
    assert "nao_sim_bridge exited with status 0" in out.text()


def test_every_graph_file_names_nodes_and_controllers_that_exist():
    """ros_ws/graphs/*.graph (the README's start_graph.sh examples): each line's PKG EXE is a console
    script of that package, and every `controller:=module:Class` loads (walk_realtime.graph named
    nao_gait_nodes.stabilizer, a module that moved to nao_gait_nodes.control in the regrouping)."""
    from importlib.metadata import entry_points
    from nao_sim_bridge.bridge_core import load_controller
    scripts = {ep.name: ep.value.split(".")[0] for ep in entry_points(group="console_scripts")}
    graphs = sorted((ROOT / "ros_ws" / "graphs").glob("*.graph"))
    assert graphs
    for graph in graphs:
        for line in graph.read_text().splitlines():
            if not line.strip() or line.lstrip().startswith("#"):
                continue
            name, _, spec = line.partition(":")
            pkg, exe, *args = spec.split()
            assert scripts.get(exe) == pkg, f"{graph.name}: {name}: no console script {exe} in {pkg}"
            for a in args:
                if a.startswith("controller:="):
                    load_controller(a[len("controller:="):])      # raises ValueError naming the spec
