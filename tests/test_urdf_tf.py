"""The URDF generated from nao_v6_params.yaml: it parses, has the NAO URDF's frame names, is
not stale, and its kinematics equal the MJCF's (forward kinematics of random poses)."""
from __future__ import annotations

import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pytest

from nao_sim_bridge import contract
from nao_sim_bridge.model import MODEL_URDF, MODEL_XML
from nao_sim_bridge.model.build_urdf import GYRO_FRAME, IMU_FRAME, LINK_NAMES, urdf_text
from nao_sim_bridge.tf_tree import UrdfTree

NAO_URDF_FRAMES = {   # frame names of the NAO URDF (ros-naoqi/nao_robot nao_description, URDF5)
    "base_link", "torso", "Neck", "Head", "LShoulder", "LBicep", "LElbow", "LForeArm", "l_wrist",
    "l_gripper", "RShoulder", "RBicep", "RElbow", "RForeArm", "r_wrist", "r_gripper", "LPelvis",
    "LHip", "LThigh", "LTibia", "LAnklePitch", "l_ankle", "l_sole", "RPelvis", "RHip", "RThigh",
    "RTibia", "RAnklePitch", "r_ankle", "r_sole", "ImuTorsoAccelerometer_frame",
    "ImuTorsoGyrometer_frame"}


def test_urdf_is_generated_from_the_params_and_not_stale():
    assert MODEL_URDF.read_text() == urdf_text(), "run: ros2 run nao_sim_bridge build_model"


def test_urdf_parses_with_nao_frame_names_and_naoqi_joints():
    robot = ET.parse(MODEL_URDF).getroot()
    links = {ln.get("name") for ln in robot.findall("link")}
    assert NAO_URDF_FRAMES <= links, NAO_URDF_FRAMES - links
    moving = {j.get("name"): j for j in robot.findall("joint") if j.get("type") == "revolute"}
    assert set(moving) == set(contract.JOINT_NAMES)
    assert moving["RHipYawPitch"].find("mimic").get("joint") == "LHipYawPitch"
    lim = moving["LKneePitch"].find("limit")
    assert (float(lim.get("lower")), float(lim.get("upper")), float(lim.get("effort"))) == \
        (-0.0923279, 2.11255, 3.023)       # NAO_FACTS §2 LKneePitch (URDF5/6)
    tree = UrdfTree.from_file(MODEL_URDF)
    assert tree.root == "base_link"
    total = sum(float(m.get("value")) for m in robot.iter("mass"))
    model = mujoco.MjModel.from_xml_path(str(MODEL_XML))
    assert total == pytest.approx(float(sum(model.body_mass)), abs=1e-9)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_urdf_forward_kinematics_equals_the_mjcf(seed):
    model = mujoco.MjModel.from_xml_path(str(MODEL_XML))
    data = mujoco.MjData(model)
    rng = np.random.default_rng(seed)
    q = {}
    for name in contract.JOINT_NAMES:
        lo, hi = model.jnt_range[model.joint(name).id]
        q[name] = float(rng.uniform(lo, hi))
    q["RHipYawPitch"] = q["LHipYawPitch"]            # the coupling (mimic in the URDF)
    root_xyz = rng.normal(size=3)
    root_quat = rng.normal(size=4)
    root_quat /= np.linalg.norm(root_quat)
    data.qpos[:3], data.qpos[3:7] = root_xyz, root_quat
    for name, v in q.items():
        data.qpos[model.jnt_qposadr[model.joint(name).id]] = v
    mujoco.mj_kinematics(model, data)
    poses = UrdfTree.from_file(MODEL_URDF).link_poses(q, root_xyz, root_quat)
    for body, link in LINK_NAMES.items():
        b = model.body(body).id
        np.testing.assert_allclose(poses[link][0], data.xpos[b], atol=1e-9, err_msg=link)
        qm, qu = data.xquat[b], poses[link][1]
        assert abs(abs(float(qm @ qu)) - 1.0) < 1e-9, link
    for site, link in (("l_sole", "l_sole"), ("r_sole", "r_sole"), ("imu_accel", IMU_FRAME),
                       ("imu_gyro", GYRO_FRAME), ("l_hand_effector", "l_gripper"),
                       ("r_hand_effector", "r_gripper")):
        np.testing.assert_allclose(poses[link][0], data.site_xpos[model.site(site).id], atol=1e-9,
                                   err_msg=link)


def test_tf_message_encoding_reads_back_with_rosbags_jazzy_typestore():
    from geometry_msgs.msg import TransformStamped
    from rclpy.serialization import deserialize_message, serialize_message
    from rosbags.typesys import Stores, get_typestore

    from nao_sim_bridge.bag.tf import _Cdr, encode_tf_message, encode_transform_stamped
    t = TransformStamped()
    t.header.stamp.sec, t.header.stamp.nanosec, t.header.frame_id = 3, 500, "world"
    t.child_frame_id = "base_link"
    t.transform.translation.x, t.transform.translation.z = 0.25, 0.3
    t.transform.rotation.w, t.transform.rotation.x = 0.6, 0.8
    c = _Cdr()
    encode_transform_stamped(c, 3, 500, "world", "base_link", (0.25, 0.0, 0.3), (0.6, 0.8, 0.0, 0.0))
    # rclpy reads it back as the same message, and the length matches rmw_fastrtps's CDR
    # (its padding bytes are not zeroed, so the bytes themselves are not compared)
    assert deserialize_message(bytes(c.buf), TransformStamped) == t
    assert len(c.buf) == len(serialize_message(t))
    tree = UrdfTree.from_file(MODEL_URDF)
    tfs = [("world", "base_link", np.array([0.1, 0.2, 0.3]), np.array([1.0, 0, 0, 0]))] \
        + tree.transforms({"LKneePitch": 0.5})
    store = get_typestore(Stores.ROS2_JAZZY)
    msg = store.deserialize_cdr(encode_tf_message(2_000_000_001, tfs), "tf2_msgs/msg/TFMessage")
    assert [(x.header.frame_id, x.child_frame_id) for x in msg.transforms] == [(p, c) for p, c, _, _ in tfs]
    knee = next(x for x in msg.transforms if x.child_frame_id == "LTibia")
    assert (knee.header.stamp.sec, knee.header.stamp.nanosec) == (2, 1)
    assert knee.transform.rotation.y == pytest.approx(np.sin(0.25), abs=1e-15)
    assert knee.transform.translation.z == pytest.approx(-0.1, abs=1e-15)


def test_recorded_bag_has_tf_robot_description_readable_by_rosbags(ros_domain, procs, tmp_path):
    """The bridge's streams recorded through the recorder: /tf is derived into the bag (no
    tf2_msgs here) and its world -> base_link equals the recorded torso pose."""
    import subprocess
    import sys
    import time

    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore
    if _has_tf2_msgs():
        pytest.skip("tf2_msgs installed: the bridge publishes /tf live (not derived)")
    bag = tmp_path / "tf_bag"
    topics = ["/joint_states_20ms", "/ground_truth/odom", "/robot_description"]
    rec = procs.start([sys.executable, "-m", "nao_sim_bridge.recorder_node", *topics, "-o", str(bag)])
    bridge = procs.start([sys.executable, "-m", "nao_sim_bridge.bridge_node", "--ros-args",
                          "-p", "publish_fast_streams:=false", "-p", "duration_s:=0.3",
                          "-p", "start_when_subscribed:=/joint_states_20ms,/ground_truth/odom",
                          "-p", "keyframe:=crouching"])
    assert bridge.wait(120) == 0, bridge.stdout.read()
    time.sleep(1.0)
    rec.send_signal(2)
    assert rec.wait(60) == 0, rec.stdout.read()
    store = get_typestore(Stores.ROS2_JAZZY)
    with Reader(bag) as r:
        conns = {c.topic: c for c in r.connections}
        assert conns["/tf"].msgtype == "tf2_msgs/msg/TFMessage"
        tf_msgs, odom = [], {}
        for c, t, raw in r.messages():
            m = store.deserialize_cdr(raw, c.msgtype)
            if c.topic == "/tf":
                tf_msgs.append(m)
            elif c.topic == "/ground_truth/odom":
                odom[(m.header.stamp.sec, m.header.stamp.nanosec)] = m.pose.pose.position
            elif c.topic == "/robot_description":
                assert m.data == MODEL_URDF.read_text()
    assert len(tf_msgs) == 16           # 0.3 s at 20 ms, both ends: every joint sample
    for m in tf_msgs:
        base = m.transforms[0]
        assert (base.header.frame_id, base.child_frame_id) == ("world", "base_link")
        p = odom[(base.header.stamp.sec, base.header.stamp.nanosec)]
        assert (base.transform.translation.x, base.transform.translation.z) == (p.x, p.z)
        assert {"l_sole", "r_sole", "ImuTorsoAccelerometer_frame"} <= {x.child_frame_id for x in m.transforms}


def _has_tf2_msgs() -> bool:
    try:
        import tf2_msgs.msg  # noqa: F401
        return True
    except ImportError:
        return False


def test_tf_from_states_pairs_by_stamp_in_any_order():
    from types import SimpleNamespace as NS

    from nao_sim_bridge.bag.tf import POSE_TOPIC, JOINTS_TOPIC, TfFromStates
    d = TfFromStates(UrdfTree.from_file(MODEL_URDF))

    def stamp(ns):
        return NS(sec=ns // 10**9, nanosec=ns % 10**9)

    def js(ns):
        return NS(header=NS(stamp=stamp(ns)), name=["LKneePitch"], position=[0.3])

    def odom(ns):
        p = NS(position=NS(x=0.0, y=0.0, z=0.3), orientation=NS(w=1.0, x=0.0, y=0.0, z=0.0))
        return NS(header=NS(stamp=stamp(ns)), pose=NS(pose=p))
    step = 5_000_000
    outs = [d.add(POSE_TOPIC, odom(k * step)) for k in range(400)]      # poses run far ahead
    assert not any(outs)
    outs = [d.add(JOINTS_TOPIC, js(k * 4 * step)) for k in range(100)]
    assert all(o is not None for o in outs) and [o[0] for o in outs] == [k * 4 * step for k in range(100)]
