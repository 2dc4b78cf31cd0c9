"""The walking graph (bridge + state manager + gait node, three processes over DDS, lockstep)
computes what the batch runner computes: the same trajectories, bit for bit."""
from __future__ import annotations

import numpy as np
import pytest

from nao_gait_nodes.evaluation.batch import run_scenario
from ros_probe import RosProbe

STAMP_STEPS = 500_000          # ns per physics step (0.5 ms)


def start_walk_graph(procs, log_dir, gait: str, command, duration_s: float, push=None):
    """The three tiers with `ros2 run`, as a user starts them (logs in ``log_dir``)."""
    cmd = float_list(command)
    procs.start(["ros2", "run", "nao_gait_nodes", "state_manager"], stdout=log_file(log_dir, "sm"))
    procs.start(["ros2", "run", "nao_gait_nodes", "gait_node", "--ros-args", "-p", f"gait:={gait}",
                 "-p", f"command:={cmd}"], stdout=log_file(log_dir, "gait"))
    args = ["ros2", "run", "nao_sim_bridge", "bridge", "--ros-args", "-p", "mode:=lockstep",
            "-p", "lockstep_wait_topic:=/gait/reference",
            "-p", "controller:=nao_gait_nodes.control.stabilizer:Stabilizer", "-p", f"controller_gait:={gait}",
            "-p", f"duration_s:={duration_s}", "-p", "publish_fast_streams:=false",
            "-p", "start_when_subscribed:=/ground_truth/com"]      # the probe listens first
    if push:
        args += ["-p", f"push_at_s:={float(push['t_s'])!r}", "-p", f"push_body:={push['body']}",
                 "-p", f"push_force_N:={float_list(push['force_N'])}",
                 "-p", f"push_duration_s:={float(push['duration_s'])!r}"]
        if push.get("point_m") is not None:
            args += ["-p", "push_point_m:=" + ",".join(repr(float(v)) for v in push["point_m"])]
    return procs.start(args, stdout=log_file(log_dir, "bridge"))


def float_list(values) -> str:
    """A ROS parameter list of doubles (rcl wants one element type: 0.0, not 0)."""
    return "[" + ",".join(repr(float(v)) for v in values) + "]"


def log_file(log_dir, name):
    return open(log_dir / f"{name}.log", "w")


def graph_com(procs, log_dir, gait, command, duration_s, push=None) -> dict:
    probe = RosProbe()
    try:
        probe.subscribe("/ground_truth/com", depth=5000)
        bridge = start_walk_graph(procs, log_dir, gait, command, duration_s, push)
        assert probe.spin_until(lambda: bridge.poll() is not None, 60 + 30 * duration_s), "graph run hung"
        probe.spin_for(0.5)
        out = (log_dir / "bridge.log").read_text()
        assert bridge.returncode == 0, out
        assert "lockstep timeouts 0" in out, out
        return {round((m.header.stamp.sec * 10**9 + m.header.stamp.nanosec) / STAMP_STEPS):
                np.array([m.point.x, m.point.y, m.point.z]) for m in probe.messages["/ground_truth/com"]}
    finally:
        probe.close()


# the push acts at the torso's CoM (walk2014) or at a point of the torso (the Section VI
# experiments push at the hip / shoulder): the bridge's push_point_m = the batch scenario's point_m
@pytest.mark.parametrize("gait, point_m", [("zmp_preview", [0.01, -0.02, 0.12]), ("lipm3d", [0.0, 0.05, -0.04]),
                                           ("walk2014", None)])
def test_lockstep_graph_equals_batch_bit_for_bit(gait, point_m, ros_domain, procs, tmp_path):
    command, duration = (0.1, 0.0, 0.0), 1.0
    push = {"t_s": 0.6, "body": "torso", "force_N": [3.0, 1.0, 0.0], "duration_s": 0.1, "point_m": point_m}
    g = graph_com(procs, tmp_path, gait, command, duration, push)
    assert_com_equals_batch(g, gait, command, duration, push, "graph and batch CoM")


def assert_com_equals_batch(g: dict, gait: str, command, duration: float, push, what: str) -> None:
    """``g`` (physics step -> CoM of a graph run's /ground_truth/com) equals the batch run of the
    same scenario bit for bit on at least 95 % of the 5 ms samples, and the robot moved (else the
    comparison would be vacuous)."""
    log = run_scenario({"command": list(command), "duration_s": duration, "push": push},
                       {"gait": gait, "log_every_n": 1})
    b = {round(t / 0.0005): c for t, c in zip(log.t, log.com)}
    common = sorted(set(g) & set(b))
    assert len(common) >= 0.95 * duration / 0.005, f"only {len(common)} common samples"
    diff = max(float(np.abs(g[k] - b[k]).max()) for k in common)
    assert diff == 0.0, f"{what} differ by up to {diff:.3e} m"
    moved = b[common[-1]][0] - b[common[0]][0]
    assert abs(moved) > 1e-3, "the robot did not move: the comparison would be vacuous"


@pytest.mark.parametrize("order", [("bridge", "gait", "sm"), ("sm", "bridge", "gait")])
def test_start_order_does_not_matter(order, ros_domain, procs, tmp_path):
    """Whichever tier comes up first, the lockstep graph starts and runs through (resent
    samples are answered again, so a message lost to a late match cannot stall it)."""
    import time
    cmds = {
        "sm": ["ros2", "run", "nao_gait_nodes", "state_manager"],
        "gait": ["ros2", "run", "nao_gait_nodes", "gait_node", "--ros-args", "-p", "command:=[0.1,0.0,0.0]"],
        "bridge": ["ros2", "run", "nao_sim_bridge", "bridge", "--ros-args", "-p", "mode:=lockstep",
                   "-p", "lockstep_wait_topic:=/gait/reference",
                   "-p", "controller:=nao_gait_nodes.control.stabilizer:Stabilizer",
                   "-p", "controller_gait:=zmp_preview", "-p", "duration_s:=0.3",
                   "-p", "publish_fast_streams:=false", "-p", "lockstep_timeout_s:=20.0"],
    }
    started = {}
    for name in order:
        started[name] = procs.start(cmds[name], stdout=log_file(tmp_path, name))
        time.sleep(2.0)
    bridge = started["bridge"]
    bridge.wait(timeout=120)
    out = (tmp_path / "bridge.log").read_text()
    assert bridge.returncode == 0, out
    assert "duration_s reached" in out and "lockstep timeouts 0" in out, out
