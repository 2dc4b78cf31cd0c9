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
