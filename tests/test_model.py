"""The compiled NAO V6 MJCF against NAO_FACTS.md.

Expected values are literal numbers copied from /work/shared/NAO_FACTS.md (row cited
in each comment), NOT read from nao_v6_params.yaml, so a YAML error shows up here.
"""
from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from nao_sim_bridge import contract
from nao_sim_bridge.model import MODEL_XML, build_model

MM = 1e-3


@pytest.fixture(scope="module")
def model():
    return mujoco.MjModel.from_xml_path(str(MODEL_XML))


def _zero_pose(model):
    d = mujoco.MjData(model)
    d.qpos[:] = 0.0
    d.qpos[3] = 1.0          # torso at the origin, identity orientation
    mujoco.mj_kinematics(model, d)
    return d


def _body(model, d, name):
    return d.xpos[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)]


def _site(model, d, name):
    return d.site_xpos[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, name)]


def test_generated_xml_is_up_to_date():
    """The committed XML equals what build_model produces from the YAML."""
    assert build_model.build() == MODEL_XML.read_text()


def test_total_mass_is_urdf6_sum(model):
    # NAO_FACTS §3 Whole-robot mass: 5.35975 = sum of the URDF6 link masses (DS6 5.48 DIFFERS)
    assert sum(model.body_mass) == pytest.approx(5.35975, abs=1e-6)


@pytest.mark.parametrize("body,mass", [
    ("torso", 1.04956),    # NAO_FACTS §3 Torso
    ("neck", 0.07842),     # §3 Neck
    ("head", 0.65973),     # §3 Head V6 (URDF6)
    ("l_thigh", 0.38968),  # §3 LThigh
    ("r_thigh", 0.38968),  # §3 right = left
    ("l_tibia", 0.30142),  # §3 LTibia
    ("l_foot", 0.17184),   # §3 LFoot
    ("r_bicep", 0.15777),  # §3 RBicep
    ("l_pelvis", 0.06981), # §3 LPelvis
])
def test_link_masses(model, body, mass):
    assert model.body_mass[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body)] == pytest.approx(mass, abs=1e-9)


def test_wrist_plus_hand_mass(model):
    # NAO_FACTS §3 LWrist + hand 0.18533 (the hand body carries the 2 g placeholder of it)
    for s in "lr":
        m = sum(model.body_mass[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"{s}_{b}")]
                for b in ("wrist", "hand"))
        assert m == pytest.approx(0.18533, abs=1e-9)


def test_thigh_com_and_inertia(model):
    # NAO_FACTS §3 LThigh CoM (0.00138, 0.00221, -0.05373), Ixx Iyy Izz 5.09844e-4 4.65358e-4 3.01098e-4,
    # Ixz 5.64129e-5; right side mirrors y.
    d = _zero_pose(model)
    mujoco.mj_comPos(model, d)
    for s, sy in (("l", 1), ("r", -1)):
        b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"{s}_thigh")
        np.testing.assert_allclose(d.xipos[b] - d.xpos[b], [0.00138, sy * 0.00221, -0.05373], atol=1e-9)
        R = d.ximat[b].reshape(3, 3)
        I = R @ np.diag(model.body_inertia[b]) @ R.T
        np.testing.assert_allclose(np.diag(I), [5.09844e-4, 4.65358e-4, 3.01098e-4], rtol=1e-5)
        assert I[0, 2] == pytest.approx(5.64129e-5, rel=1e-4)
        assert I[0, 1] == pytest.approx(sy * 2.11296e-6, rel=1e-3)


def test_zero_pose_link_offsets(model):
    """FK at the zero pose against NAO_FACTS §1 link lengths / §2 joint origins (torso frame)."""
    d = _zero_pose(model)
    np.testing.assert_allclose(_body(model, d, "neck"), [0, 0, 0.1265], atol=1e-9)          # §1 NeckOffsetZ
    np.testing.assert_allclose(_body(model, d, "head"), [0, 0, 0.1265], atol=1e-9)          # HeadPitch at HeadYaw
    for s, sy in (("l", 1), ("r", -1)):
        np.testing.assert_allclose(_body(model, d, f"{s}_shoulder"), [0, sy * 0.098, 0.100], atol=1e-9)  # §1 ShoulderOffsetY/Z
        np.testing.assert_allclose(_body(model, d, f"{s}_elbow"), [0.105, sy * 0.113, 0.100], atol=1e-9)  # §1 UpperArmLength, ElbowOffsetY
        np.testing.assert_allclose(_body(model, d, f"{s}_wrist"), [0.16095, sy * 0.113, 0.100], atol=1e-9)  # §1 LowerArmLength 55.95
        np.testing.assert_allclose(_site(model, d, f"{s}_hand_effector"),
                                   [0.2187, sy * 0.113, 0.100 - 0.01231], atol=1e-9)  # §1 HandOffsetX 57.75, HandOffsetZ 12.31
        np.testing.assert_allclose(_body(model, d, f"{s}_pelvis"), [0, sy * 0.050, -0.085], atol=1e-9)  # §1 HipOffsetY/Z
        np.testing.assert_allclose(_body(model, d, f"{s}_thigh"), [0, sy * 0.050, -0.085], atol=1e-9)   # HipPitch at HipYawPitch
        np.testing.assert_allclose(_body(model, d, f"{s}_tibia"), [0, sy * 0.050, -0.185], atol=1e-9)   # §1 ThighLength 100
        np.testing.assert_allclose(_body(model, d, f"{s}_ankle"), [0, sy * 0.050, -0.2879], atol=1e-9)  # §1 TibiaLength 102.9
        np.testing.assert_allclose(_site(model, d, f"{s}_sole"), [0, sy * 0.050, -0.2879 - 0.04519], atol=1e-9)  # §1 FootHeight 45.19


# NAO_FACTS §2, column "URDF5 = URDF6 limit" (rad)
URDF_RANGES = {
    "HeadYaw": (-2.08567, 2.08567), "HeadPitch": (-0.671952, 0.514872),
    "LShoulderPitch": (-2.08567, 2.08567), "LShoulderRoll": (-0.314159, 1.32645),
    "LElbowYaw": (-2.08567, 2.08567), "LElbowRoll": (-1.54462, -0.0349066),
    "LWristYaw": (-1.82387, 1.82387), "LHand": (0.0, 1.0),
    "RShoulderPitch": (-2.08567, 2.08567), "RShoulderRoll": (-1.32645, 0.314159),
    "RElbowYaw": (-2.08567, 2.08567), "RElbowRoll": (0.0349066, 1.54462),
    "RWristYaw": (-1.82387, 1.82387), "RHand": (0.0, 1.0),
    "LHipYawPitch": (-1.14529, 0.740718), "RHipYawPitch": (-1.14529, 0.740718),
    "LHipRoll": (-0.379435, 0.79046), "LHipPitch": (-1.53589, 0.48398),
    "LKneePitch": (-0.0923279, 2.11255), "LAnklePitch": (-1.18944, 0.922581),
    "LAnkleRoll": (-0.397761, 0.768992), "RHipRoll": (-0.79046, 0.379435),
    "RHipPitch": (-1.53589, 0.48398), "RKneePitch": (-0.0923279, 2.11255),
    "RAnklePitch": (-1.1863, 0.932006), "RAnkleRoll": (-0.768992, 0.397761),
}


def test_joint_names_ranges_and_axes(model):
    assert sorted(URDF_RANGES) == sorted(contract.JOINT_NAMES)
    for name in contract.JOINT_NAMES:
        j = model.joint(name)
        assert j.type[0] == mujoco.mjtJoint.mjJNT_HINGE
        np.testing.assert_allclose(j.range, URDF_RANGES[name], atol=1e-9, err_msg=name)
    r = 1 / math.sqrt(2)
    # NAO_FACTS §1 HipYawPitch axis: (0, +1/√2, -1/√2) left, (0, +1/√2, +1/√2) right
    np.testing.assert_allclose(model.jnt_axis[model.joint("LHipYawPitch").id], [0, r, -r], atol=1e-6)
    np.testing.assert_allclose(model.jnt_axis[model.joint("RHipYawPitch").id], [0, r, r], atol=1e-6)
    # §2 axis column: roll = x, pitch = y, yaw = z
    for name, ax in (("HeadYaw", [0, 0, 1]), ("HeadPitch", [0, 1, 0]), ("LKneePitch", [0, 1, 0]),
                     ("RAnkleRoll", [1, 0, 0]), ("LShoulderRoll", [0, 0, 1]), ("RElbowYaw", [1, 0, 0])):
        np.testing.assert_allclose(model.jnt_axis[model.joint(name).id], ax, atol=1e-12)


def test_one_motor_for_the_hip_yaw_pitch(model):
    assert model.nu == 25   # NAO_FACTS §2: 25 DoF
    driven = {model.joint(model.actuator_trnid[i, 0]).name for i in range(model.nu)}
    assert "RHipYawPitch" not in driven and "LHipYawPitch" in driven
    assert model.neq == 1 and model.eq_type[0] == mujoco.mjtEq.mjEQ_JOINT
    assert model.joint(model.eq_obj1id[0]).name == "RHipYawPitch"
    assert model.joint(model.eq_obj2id[0]).name == "LHipYawPitch"
    np.testing.assert_allclose(model.eq_data[0, :5], [0, 1, 0, 0, 0])


def test_torque_limits_are_the_ds6_motors(model):
    """The MJCF's force range is the V6 (DS6) motor's stall torque at the joint x the assumed gear
    efficiency (nao_v6_params.yaml motors.gear_efficiency): NAO_FACTS §2 DS6 tables, literal."""
    eta = 0.656
    for name, stall_joint in (("LKneePitch", 65e-3 * 130.85), ("LHipRoll", 65e-3 * 201.3),
                              ("HeadYaw", 14.3e-3 * 150.27), ("LWristYaw", 9.4e-3 * 50.61),
                              ("RAnklePitch", 65e-3 * 130.85), ("LHipYawPitch", 65e-3 * 201.3)):
        a = model.actuator(name)
        np.testing.assert_allclose(a.forcerange, [-eta * stall_joint, eta * stall_joint], rtol=1e-8)   # the XML keeps 9 digits
    # NAO_FACTS §2 CALC column: 8.51 and 13.08 N·m before gear losses
    assert model.actuator("LKneePitch").forcerange[1] / eta == pytest.approx(8.51, abs=0.01)
    assert model.actuator("LHipRoll").forcerange[1] / eta == pytest.approx(13.08, abs=0.01)


def test_urdf_servo_model_is_selectable():
    """motor_model "urdf" gives the URDF effort column as the force limit and its velocity limit."""
    from nao_sim_bridge.sim import NaoSim
    sim = NaoSim({"motor_model": "urdf"})
    m = sim.model
    for name, eff in (("LKneePitch", 3.023), ("LHipRoll", 3.348), ("HeadYaw", 1.547),
                      ("LWristYaw", 0.4075), ("RAnklePitch", 3.0226)):
        np.testing.assert_allclose(m.actuator(name).forcerange, [-eff, eff], atol=1e-12)
    assert sim.servos["LKneePitch"].w_0 == 6.40239
    ds6 = NaoSim({"motor_model": "ds6"})
    assert ds6.servos["LKneePitch"].w_0 == pytest.approx(8700 * 2 * np.pi / 60 / 130.85)   # 6.96 rad/s
    with pytest.raises(ValueError, match="motor_model"):
        NaoSim({"motor_model": "v3"})


def test_fsr_and_imu_sites(model):
    d = _zero_pose(model)
    # NAO_FACTS §4: positions in the ankle (AnkleRoll) frame; z = sole plane -0.04511 (URDF; we use 45.19 mm)
    expected = {
        "l_foot_front_left": (0.07025, 0.0299), "l_foot_front_right": (0.07025, -0.0231),
        "l_foot_back_left": (-0.03025, 0.0299), "l_foot_back_right": (-0.02965, -0.0191),
        "r_foot_front_left": (0.07025, 0.0231), "r_foot_front_right": (0.07025, -0.0299),
        "r_foot_back_left": (-0.03025, 0.0191), "r_foot_back_right": (-0.02965, -0.0299),
    }
    for cell in contract.FSR_CELLS:
        ankle = _body(model, d, cell[0] + "_ankle")
        rel = _site(model, d, cell) - ankle
        np.testing.assert_allclose(rel[:2], expected[cell], atol=1e-9, err_msg=cell)
        assert rel[2] == pytest.approx(-0.04511, abs=1e-4)
    # NAO_FACTS §5: accelerometer (-0.008, 0.00606, 0.027), gyrometer (-0.008, 0.006, 0.029), torso frame
    np.testing.assert_allclose(_site(model, d, "imu_accel"), [-0.008, 0.00606, 0.027], atol=1e-12)
    np.testing.assert_allclose(_site(model, d, "imu_gyro"), [-0.008, 0.006, 0.029], atol=1e-12)


def test_sole_box_outline(model):
    """NAO_FACTS §1 Foot sole (HK-RD): toe +100.10, heel -54.66, outer +51.72, inner -38.77 mm (left)."""
    d = _zero_pose(model)
    for s, sy in (("l", 1), ("r", -1)):
        g = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"{s}_sole")
        rel = d.geom_xpos[g] - _body(model, d, f"{s}_ankle")
        hx, hy, hz = model.geom_size[g]
        assert rel[0] + hx == pytest.approx(100.10 * MM, abs=1e-9)
        assert rel[0] - hx == pytest.approx(-54.66 * MM, abs=1e-9)
        ys = sorted([sy * (rel[1] + hy), sy * (rel[1] - hy)])
        np.testing.assert_allclose(ys, [-38.77 * MM, 51.72 * MM], atol=1e-9)
        assert rel[2] - hz == pytest.approx(-45.19 * MM, abs=1e-9)   # bottom face = sole plane


def test_only_soles_collide_with_the_floor(model):
    floor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "floor")
    soles = {mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, n) for n in ("l_sole", "r_sole")}
    for a in range(model.ngeom):
        for b in range(a + 1, model.ngeom):
            can = (model.geom_contype[a] & model.geom_conaffinity[b]) or \
                  (model.geom_contype[b] & model.geom_conaffinity[a])
            if can:
                assert {a, b} - soles == {floor}, (model.geom(a).name, model.geom(b).name)


@pytest.mark.parametrize("key,hip_h", [("standing", 0.225),   # NAO_FACTS §6 HULKs walk height 0.225 m
                                       ("crouching", None)])
def test_keyframes_feet_flat_com_over_feet(model, key, hip_h):
    d = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, d, model.key(key).id)
    mujoco.mj_forward(model, d)
    soles = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, n) for n in ("l_sole", "r_sole")]
    for s in soles:
        assert d.site_xpos[s][2] == pytest.approx(0.0, abs=1e-9)              # sole on the floor
        np.testing.assert_allclose(d.site_xmat[s].reshape(3, 3)[:, 2], [0, 0, 1], atol=1e-7)  # flat
    torso = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "torso")
    np.testing.assert_allclose(d.xmat[torso].reshape(3, 3), np.eye(3), atol=1e-12)      # upright
    hip = _body(model, d, "l_thigh")
    if hip_h is not None:
        assert hip[2] == pytest.approx(hip_h, abs=1e-9)
    # CoM over the middle of the sole box (x), between the feet (y):
    # sole box centre x = (100.10 - 54.66) / 2 mm ahead of the ankle (NAO_FACTS §1 HK-RD)
    ankle = _body(model, d, "l_ankle")
    com = d.subtree_com[torso]
    assert com[0] - ankle[0] == pytest.approx(0.5 * (100.10 - 54.66) * MM, abs=1e-6)
    assert abs(com[1]) < 2e-3
    # standing CoM height: NAO_FACTS §3 derived ≈ 0.259 m for hip 0.225 m
    if key == "standing":
        assert com[2] == pytest.approx(0.259, abs=0.004)
    # arms down: the hands are below the shoulders
    for s in "lr":
        assert _site(model, d, f"{s}_hand_effector")[2] < _body(model, d, f"{s}_shoulder")[2] - 0.1
    # joint positions within the ranges
    for name in contract.JOINT_NAMES:
        q = d.qpos[model.jnt_qposadr[model.joint(name).id]]
        lo, hi = URDF_RANGES[name]
        assert lo <= q <= hi, name
