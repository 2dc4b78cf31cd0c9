"""Figures of a recorded walking run, read back from its rosbag2 MCAP bag.

    python -m nao_gait_nodes.evaluation.bag_report BAG --command VX VY [WZ] [--gait NAME | --step-duration S]

Uses the evaluation topics (/ground_truth/odom, /ground_truth/com, /events; /joint_states_5ms for
the servo saturation and thermal lines) and the
definitions of DESIGN.md §7 through :mod:`nao_gait_nodes.evaluation.metrics`, so a graph run and a
batch run are measured the same way.
"""
from __future__ import annotations

import argparse
import sys

import numpy as np

from nao_sim_bridge.bag.errors import BagError
from nao_sim_bridge.bag.reader import BagReader

from nao_gait_nodes.evaluation import metrics


def _deserialize(type_string: str, data: bytes):
    from rclpy.serialization import deserialize_message
    from nao_sim_bridge.ros_util import msg_class
    return deserialize_message(data, msg_class(type_string))


def read_ground_truth(bag_dir: str) -> dict:
    """{"t", "torso_pos", "com", "events"} from a bag (arrays sorted by stamp)."""
    reader = BagReader(bag_dir, partial_ok=True)
    want = ("/ground_truth/odom", "/ground_truth/com", "/events")
    missing = [t for t in want[:2] if t not in reader.topics]
    if missing:
        raise BagError(f"{bag_dir}: the bag has no {missing} (record them to measure a run)")
    odom, com, events = {}, {}, []
    for m in reader.messages(topics=list(want)):
        msg = _deserialize(m.type, m.data)
        if m.topic == "/events":
            events.append(msg)
            continue
        ns = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
        if m.topic == "/ground_truth/odom":
            p, q = msg.pose.pose.position, msg.pose.pose.orientation
            odom[ns] = (p.x, p.y, p.z, q.w, q.x, q.y, q.z)
        else:
            com[ns] = (msg.point.x, msg.point.y, msg.point.z)
    stamps = sorted(set(odom) & set(com))
    if len(stamps) < 2:
        raise BagError(f"{bag_dir}: fewer than 2 ground-truth samples")
    od = np.array([odom[s] for s in stamps])
    w, x, y, z = od[:, 3], od[:, 4], od[:, 5], od[:, 6]
    rpy = np.column_stack([np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y)),
                           np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0)),
                           np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))])
    return {"t": np.array(stamps) * 1e-9, "torso_pos": od[:, :3], "torso_rpy": rpy,
            "com": np.array([com[s] for s in stamps]), "events": events}


def read_joint_states(bag_dir: str, topic: str = "/joint_states_5ms"):
    """(t (n,), names, effort (n, J), velocity (n, J)) from a bag's joint states, or None where the
    bag has no such topic."""
    reader = BagReader(bag_dir, partial_ok=True)
    if topic not in reader.topics:
        return None
    rows, names = {}, None
    for m in reader.messages(topics=[topic]):
        msg = _deserialize(m.type, m.data)
        if names is None:
            names = list(msg.name)
        if list(msg.name) != names or len(msg.effort) != len(names) or len(msg.velocity) != len(names):
            continue
        rows[msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec] = (list(msg.effort), list(msg.velocity))
    if len(rows) < 2:
        return None
    st = sorted(rows)
    return (np.array(st) * 1e-9, names, np.array([rows[s][0] for s in st]), np.array([rows[s][1] for s in st]))


def servo_lines(bag_dir: str, motor_model: str = "") -> list:
    """metrics.servo_report_lines of the bag's /joint_states_5ms against the servo model
    (motor_model "" = the model's default, nao_v6_params.yaml servo.motor_model: the bag does not
    record which one the bridge ran)."""
    js = read_joint_states(bag_dir)
    if js is None:
        return ["servo saturation / thermal: — (no /joint_states_5ms with efforts in the bag)"]
    import yaml
    from nao_sim_bridge import contract
    from nao_sim_bridge.model import PARAMS_YAML
    from nao_sim_bridge.model.motors import servo_table
    t, names, effort, vel = js
    with open(PARAMS_YAML) as f:
        params = yaml.safe_load(f)
    model = motor_model or params["servo"]["motor_model"]
    lead = {contract.COUPLED_JOINT[0]: contract.COUPLED_JOINT[1]}
    sv = servo_table(params, model, sorted({lead.get(n, n) for n in names}))
    row = [sv[lead.get(n, n)] for n in names]
    lines = metrics.servo_report_lines(t, effort, vel, np.array([x.tau_s for x in row]), np.array([x.w_0 for x in row]),
                                       np.array([x.tau_cont for x in row]), names)
    return [f"{ln} [servo model {model}]" if i == 0 else ln for i, ln in enumerate(lines)]


def report(bag_dir: str, command, step_duration_s: float = 0.5 * metrics.THESIS_CYCLE_S) -> dict:
    """The run's figures (metrics.py). command: (vx, vy[, wz]); step_duration_s: the nominal step,
    whose cycle (2 x) the measured one is checked against (the thesis's 0.2 s by default)."""
    gt = read_ground_truth(bag_dir)
    out = {"sim_s": float(gt["t"][-1] - gt["t"][0])}
    falls = [e for e in gt["events"] if e.name == "fall"]
    out["fell"] = bool(falls)
    out.update(metrics.run_figures(gt["t"], gt["torso_pos"], gt["torso_rpy"], gt["com"], command, step_duration_s))
    out["pushes"] = sum(1 for e in gt["events"] if e.name == "push")
    out["servo_lines"] = servo_lines(bag_dir)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="Figures (DESIGN.md §7) of a recorded walking run.")
    ap.add_argument("bag", help="rosbag2 bag directory")
    ap.add_argument("--command", nargs="+", type=float, default=(0.0, 0.0), metavar="V",
                    help="the command: VX VY [WZ] [m/s, m/s, rad/s] (direction of the speed figure)")
    ap.add_argument("--step-duration", type=float, default=0.5 * metrics.THESIS_CYCLE_S,
                    help="nominal step duration [s]: the CoM swinging offset is the thesis's figure only "
                         "where the measured cycle is within 5 %% of twice this (default 0.2 s, the thesis's)")
    ap.add_argument("--gait", default=None, help="the gait that walked: its configured step duration is "
                    "the nominal one (overrides --step-duration)")
    a = ap.parse_args(argv)
    if a.gait is not None:
        from nao_gait_nodes.evaluation.scenarios import default_step_duration
        a.step_duration = default_step_duration(a.gait)
    if len(a.command) not in (2, 3):
        ap.error("--command takes VX VY [WZ]")
    try:
        r = report(a.bag, a.command, a.step_duration)
    except BagError as e:
        print(f"bag_report: {e}", file=sys.stderr)
        return 1
    for line in metrics.report_lines(r, a.command, a.step_duration):
        print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
