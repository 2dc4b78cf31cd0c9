"""Build the NAO V6 (H25) MJCF model ``nao_v6.xml`` from ``nao_v6_params.yaml``.

Every number comes from the YAML (which cites NAO_FACTS.md row by row) or from
``config/sim.yaml`` (timestep, contact defaults); this file holds only the
structure: the kinematic tree of NAO_FACTS §2 (joint origins) and the names.

Model summary
-------------
* ``torso`` body with a free joint; 26 hinge joints named as ``contract.JOINT_NAMES``.
* RHipYawPitch is coupled to LHipYawPitch by a joint equality (q_R = q_L), the
  MuJoCo form of the URDF mimic (NAO_FACTS §2: one shared motor); only
  LHipYawPitch has an actuator (DOC-CTRL: LHipYawPitch has priority). 25 actuators.
* Position actuators ``kp = tau_s / e_sat``, ``kv = kp * t_d``, force-limited at the
  servo model's torque tau_s (``servo.motor_model``: the DS6 V6 motors or the URDF effort,
  ``motors.py``). Stiffness 0..1 is applied by :class:`nao_sim_bridge.sim.NaoSim`
  at run time by scaling gainprm/biasprm; the velocity limit is enforced there
  by slewing the targets.
* Collisions: only the two sole boxes against the floor (contype/conaffinity).
* Sensors: gyro + accelerometer at the §5 sites, and one ``contact`` sensor per
  foot (reduce="netforce": net force and its centre of pressure), from which
  NaoSim derives the 8 FSR cells.
* Keyframes ``standing`` and ``crouching`` computed here (sagittal leg IK, torso
  upright, feet flat, CoM x over the sole-box centre, soles at z = 0).

Run ``build_model`` (console entry) or ``python -m nao_sim_bridge.model.build_model``
to regenerate the XML.
"""
from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Dict, List, Sequence

import numpy as np
import yaml

from nao_sim_bridge import contract
from nao_sim_bridge.model.motors import servo

HERE = Path(__file__).resolve().parent
PARAMS_PATH = HERE / "nao_v6_params.yaml"
XML_PATH = HERE / "nao_v6.xml"
SIM_CONFIG_PATH = HERE.parent / "config" / "sim.yaml"

AXES = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}


def load_params(path: Path = PARAMS_PATH) -> dict:
    with open(path) as f:
        return yaml.safe_load(f)


def _fmt(v: Sequence[float]) -> str:
    return " ".join(f"{float(x):.9g}" for x in v)


def _mirror_inertial(entry: dict) -> dict:
    """Mirror a left link's inertial data to the right side (y -> -y: Ixy, Iyz change sign)."""
    ixx, iyy, izz, ixy, ixz, iyz = entry["I"]
    cx, cy, cz = entry["com"]
    return {"mass": entry["mass"], "com": [cx, -cy, cz], "I": [ixx, iyy, izz, -ixy, ixz, -iyz]}


def _inertial(p: dict, key: str, mass_override: float | None = None) -> str:
    side = key[:2]
    if key in p["inertia"]:
        e = p["inertia"][key]
    elif side == "r_":
        e = _mirror_inertial(p["inertia"]["l_" + key[2:]])
    else:
        raise KeyError(key)
    mass = e["mass"] if mass_override is None else mass_override
    return (f'<inertial pos="{_fmt(e["com"])}" mass="{mass:.9g}" '
            f'fullinertia="{_fmt(e["I"])}"/>')


def _joint(p: dict, name: str) -> str:
    j = p["joints"][name]
    axis = AXES[j["axis"]] if isinstance(j["axis"], str) else j["axis"]
    return (f'<joint name="{name}" axis="{_fmt(axis)}" range="{_fmt(j["range"])}"/>')


def _body_xml(p: dict) -> str:
    """The kinematic tree (NAO_FACTS §2 joint origins) as MJCF text."""
    L = p["links"]
    V = p["visual"]
    sole = p["sole"]
    out: List[str] = []
    w = out.append
    w(f'<body name="torso" pos="0 0 {p["initial_torso_z"]:.9g}">')
    w('<freejoint name="root"/>')
    w(_inertial(p, "torso"))
    w(f'<site name="torso" pos="0 0 0" size="{V["site_size"]}"/>')
    w(f'<site name="imu_gyro" pos="{_fmt(p["imu"]["gyrometer"])}" size="{V["site_size"]}"/>')
    w(f'<site name="imu_accel" pos="{_fmt(p["imu"]["accelerometer"])}" size="{V["site_size"]}"/>')
    w(f'<geom class="visual" type="box" size="{_fmt(V["torso_box_half"])}" pos="{_fmt(V["torso_box_pos"])}"/>')
    # head
    w(f'<body name="neck" pos="0 0 {L["NeckOffsetZ"]:.9g}">')
    w(_joint(p, "HeadYaw")); w(_inertial(p, "neck"))
    w('<body name="head" pos="0 0 0">')
    w(_joint(p, "HeadPitch")); w(_inertial(p, "head"))
    w(f'<geom class="visual" type="sphere" size="{V["head_radius"]}" pos="0 0 {V["head_pos_z"]}"/>')
    w('</body></body>')
    # arms
    for side, sgn in (("l", 1.0), ("r", -1.0)):
        S = side.upper()
        hand_mass = p["hand_mass"]
        wrist_key = f"{side}_wrist"
        wrist_e = p["inertia"]["l_wrist"]
        wrist_com = wrist_e["com"] if side == "l" else _mirror_inertial(wrist_e)["com"]
        w(f'<body name="{side}_shoulder" pos="0 {sgn * L["ShoulderOffsetY"]:.9g} {L["ShoulderOffsetZ"]:.9g}">')
        w(_joint(p, f"{S}ShoulderPitch")); w(_inertial(p, f"{side}_shoulder"))
        w(f'<body name="{side}_bicep" pos="0 0 0">')
        w(_joint(p, f"{S}ShoulderRoll")); w(_inertial(p, f"{side}_bicep"))
        w(f'<geom class="visual" type="capsule" size="{V["upper_arm_radius"]}" fromto="0 0 0 {L["UpperArmLength"]:.9g} 0 0"/>')
        w(f'<body name="{side}_elbow" pos="{L["UpperArmLength"]:.9g} {sgn * L["ElbowOffsetY"]:.9g} 0">')
        w(_joint(p, f"{S}ElbowYaw")); w(_inertial(p, f"{side}_elbow"))
        w(f'<body name="{side}_forearm" pos="0 0 0">')
        w(_joint(p, f"{S}ElbowRoll")); w(_inertial(p, f"{side}_forearm"))
        w(f'<geom class="visual" type="capsule" size="{V["lower_arm_radius"]}" fromto="0 0 0 {L["LowerArmLength"]:.9g} 0 0"/>')
        w(f'<body name="{side}_wrist" pos="{L["LowerArmLength"]:.9g} 0 0">')
        w(_joint(p, f"{S}WristYaw"))
        w(_inertial(p, wrist_key, mass_override=wrist_e["mass"] - hand_mass))
        w(f'<body name="{side}_hand" pos="0 0 0">')
        w(_joint(p, f"{S}Hand"))
        hi = p["hand_inertia"]
        w(f'<inertial pos="{_fmt(wrist_com)}" mass="{hand_mass:.9g}" diaginertia="{hi} {hi} {hi}"/>')
        w(f'<site name="{side}_hand_effector" pos="{L["HandOffsetX"]:.9g} 0 {-L["HandOffsetZ"]:.9g}" size="{V["site_size"]}"/>')
        w(f'<geom class="visual" type="sphere" size="{V["hand_radius"]}" pos="{L["HandOffsetX"] / 2:.9g} 0 0"/>')
        w('</body></body></body></body></body></body>')
    # legs
    hx = 0.5 * (sole["toe_x"] + sole["heel_x"])
    hlx = 0.5 * (sole["toe_x"] - sole["heel_x"])
    hly = 0.5 * (sole["outer_y"] - sole["inner_y"])
    t = sole["box_half_thickness"]
    for side, sgn in (("l", 1.0), ("r", -1.0)):
        S = side.upper()
        hy = sgn * 0.5 * (sole["outer_y"] + sole["inner_y"])
        w(f'<body name="{side}_pelvis" pos="0 {sgn * L["HipOffsetY"]:.9g} {-L["HipOffsetZ"]:.9g}">')
        w(_joint(p, f"{S}HipYawPitch")); w(_inertial(p, f"{side}_pelvis"))
        w(f'<body name="{side}_hip" pos="0 0 0">')
        w(_joint(p, f"{S}HipRoll")); w(_inertial(p, f"{side}_hip"))
        w(f'<body name="{side}_thigh" pos="0 0 0">')
        w(_joint(p, f"{S}HipPitch")); w(_inertial(p, f"{side}_thigh"))
        w(f'<geom class="visual" type="capsule" size="{V["thigh_radius"]}" fromto="0 0 0 0 0 {-L["ThighLength"]:.9g}"/>')
        w(f'<body name="{side}_tibia" pos="0 0 {-L["ThighLength"]:.9g}">')
        w(_joint(p, f"{S}KneePitch")); w(_inertial(p, f"{side}_tibia"))
        w(f'<geom class="visual" type="capsule" size="{V["tibia_radius"]}" fromto="0 0 0 0 0 {-L["TibiaLength"]:.9g}"/>')
        w(f'<body name="{side}_ankle" pos="0 0 {-L["TibiaLength"]:.9g}">')
        w(_joint(p, f"{S}AnklePitch")); w(_inertial(p, f"{side}_ankle"))
        w(f'<body name="{side}_foot" pos="0 0 0">')
        w(_joint(p, f"{S}AnkleRoll")); w(_inertial(p, f"{side}_foot"))
        zs = -L["FootHeight"]
        w(f'<geom name="{side}_sole" class="sole" type="box" size="{hlx:.9g} {hly:.9g} {t:.9g}" '
          f'pos="{hx:.9g} {hy:.9g} {zs + t:.9g}"/>')
        w(f'<site name="{side}_sole" pos="0 0 {zs:.9g}" size="{V["site_size"]}"/>')
        for cell in (contract.FSR_CELLS_LEFT if side == "l" else contract.FSR_CELLS_RIGHT):
            x, y = p["fsr"][cell]
            w(f'<site name="{cell}" pos="{x:.9g} {y:.9g} {zs:.9g}" size="{V["site_size"]}"/>')
        w('</body></body></body></body></body></body>')
    w('</body>')
    return "\n".join(out)


def _actuators_xml(p: dict) -> str:
    s = p["servo"]
    out = []
    for name in contract.JOINT_NAMES:
        if name == contract.COUPLED_JOINT[0]:
            continue  # RHipYawPitch: driven through the equality constraint
        j = p["joints"][name]
        tau = servo(p, name, s["motor_model"]).tau_s
        kp = tau / s["e_sat_rad"]
        kv = kp * s["t_d_s"]
        out.append(f'<position name="{name}" joint="{name}" kp="{kp:.9g}" kv="{kv:.9g}" '
                   f'forcelimited="true" forcerange="{-tau:.9g} {tau:.9g}" '
                   f'ctrllimited="true" ctrlrange="{_fmt(j["range"])}"/>')
    return "\n".join(out)


def _xml(p: dict, sim_cfg: dict, keyframes: Dict[str, np.ndarray] | None,
         contact: dict | None = None) -> str:
    s = p["servo"]
    c_attr = ""
    if contact is not None:   # the thesis's foot spring, as NaoSim applies it (sim.contact_parameters)
        c_attr = (f' solref="{_fmt(contact["solref"])}" solimp="{_fmt(contact["solimp"])}"'
                  f' friction="{_fmt(contact["friction"])}"')
    follower, leader = contract.COUPLED_JOINT
    key_xml = ""
    if keyframes:
        key_xml = "<keyframe>\n" + "\n".join(
            f'<key name="{k}" qpos="{_fmt(q)}" ctrl="{_fmt(c)}"/>' for k, (q, c) in keyframes.items()
        ) + "\n</keyframe>"
    sensors = [
        '<gyro name="gyro" site="imu_gyro"/>',
        '<accelerometer name="accel" site="imu_accel"/>',
        '<contact name="l_foot_contact" geom1="floor" geom2="l_sole" data="force pos" reduce="netforce"/>',
        '<contact name="r_foot_contact" geom1="floor" geom2="r_sole" data="force pos" reduce="netforce"/>',
    ]
    return f"""<!-- GENERATED by nao_sim_bridge/model/build_model.py from nao_v6_params.yaml: do not edit. -->
<mujoco model="nao_v6">
<compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
<option timestep="{sim_cfg['timestep_s']}" integrator="implicitfast" cone="elliptic" impratio="{sim_cfg['contact']['impratio']}"/>
<size memory="8M"/>
<default>
  <joint armature="{s['armature']}" damping="{s['damping']}" limited="true"/>
  <geom contype="0" conaffinity="0"/>
  <default class="visual"><geom group="1" rgba="0.85 0.85 0.9 1" density="0"/></default>
  <default class="sole"><geom contype="1" conaffinity="0" condim="3" group="2" rgba="0.2 0.2 0.8 1"{c_attr}/></default>
</default>
<worldbody>
<light pos="0 0 3" dir="0 0 -1"/>
<geom name="floor" type="plane" size="0 0 0.05" contype="0" conaffinity="1" condim="3" rgba="0.6 0.7 0.6 1"{c_attr}/>
{_body_xml(p)}
</worldbody>
<equality>
<joint name="hip_yaw_pitch_coupling" joint1="{follower}" joint2="{leader}" polycoef="0 1 0 0 0" solref="{sim_cfg['coupling_solref'][0]} {sim_cfg['coupling_solref'][1]}"/>
</equality>
<actuator>
{_actuators_xml(p)}
</actuator>
<sensor>
{chr(10).join(sensors)}
</sensor>
{key_xml}
</mujoco>
"""


def _leg_pitch_ik(hip_above_ankle_m: float, hip_ahead_of_ankle_m: float, thigh: float, tibia: float):
    """Planar leg IK with torso upright and foot flat: returns (hip_pitch, knee_pitch, ankle_pitch).

    A pitch rotation by q about y maps (0, 0, -l) to (-l sin q, 0, -l cos q). The
    ankle lies at (-dx, -H) from the hip; the law of cosines gives the knee angle and
    ankle_pitch = -(hip_pitch + knee_pitch) keeps the sole parallel to the torso.
    """
    dx, H = hip_ahead_of_ankle_m, hip_above_ankle_m
    d = math.hypot(dx, H)
    if d > thigh + tibia:
        raise ValueError(f"hip height {H} out of reach of the leg ({thigh + tibia})")
    knee = math.pi - math.acos((thigh ** 2 + tibia ** 2 - d ** 2) / (2 * thigh * tibia))
    # direction of the hip->ankle vector, measured like a pitch angle: (-sin a, -cos a) = (-dx, -H)/d
    a = math.atan2(dx, H)
    # thigh at angle q1, tibia at q1+knee; the chord makes angle q1 + beta with beta from the triangle
    beta = math.atan2(tibia * math.sin(knee), thigh + tibia * math.cos(knee))
    hip = a - beta
    return hip, knee, -(hip + knee)


def compute_keyframes(model_xml: str, p: dict) -> Dict[str, tuple]:
    """Keyframe qpos/ctrl: hip height over the sole (NAO_FACTS §6), CoM x over the sole-box centre.

    The hip fore-aft offset is found by bisection so that the whole-body CoM lies
    over the centre of the sole box (the centre of the support rectangle); the
    free-joint height puts the sole planes at z = 0.
    """
    import mujoco
    m = mujoco.MjModel.from_xml_string(model_xml)
    d = mujoco.MjData(m)
    L = p["links"]
    sole = p["sole"]
    x_support = 0.5 * (sole["toe_x"] + sole["heel_x"])
    qadr = {n: m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)] for n in contract.JOINT_NAMES}
    out = {}
    for key, kf in p["keyframes"].items():
        H = kf["hip_height"] - L["FootHeight"]

        def pose(dx):
            q = np.zeros(m.nq)
            q[3] = 1.0
            hip, knee, ankle = _leg_pitch_ik(H, dx, L["ThighLength"], L["TibiaLength"])
            for S in "LR":
                q[qadr[f"{S}HipPitch"]] = hip
                q[qadr[f"{S}KneePitch"]] = knee
                q[qadr[f"{S}AnklePitch"]] = ankle
                sg = 1.0 if S == "L" else -1.0
                a = kf["arms"]
                q[qadr[f"{S}ShoulderPitch"]] = a["ShoulderPitch"]
                q[qadr[f"{S}ShoulderRoll"]] = sg * a["ShoulderRoll"]
                q[qadr[f"{S}ElbowYaw"]] = sg * a["ElbowYaw"]
                q[qadr[f"{S}ElbowRoll"]] = sg * a["ElbowRoll"]
            # torso above the origin; ankles at x = -dx from the hip line
            q[0] = dx
            q[2] = kf["hip_height"] + L["HipOffsetZ"]
            return q

        def com_err(dx):
            d.qpos[:] = pose(dx)
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)
            return d.subtree_com[1][0] - x_support   # subtree of torso = whole robot

        lo, hi = -p["keyframe_search_dx"], p["keyframe_search_dx"]
        f_lo = com_err(lo)
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            f_mid = com_err(mid)
            if (f_mid > 0) == (f_lo > 0):
                lo, f_lo = mid, f_mid
            else:
                hi = mid
        q = pose(0.5 * (lo + hi))
        ctrl = np.array([q[m.jnt_qposadr[m.actuator_trnid[i, 0]]] for i in range(m.nu)])
        out[key] = (q, ctrl)
    return out


def build(params_path: Path = PARAMS_PATH) -> str:
    p = load_params(params_path)
    with open(SIM_CONFIG_PATH) as f:
        sim_cfg = yaml.safe_load(f)
    xml0 = _xml(p, sim_cfg, None)
    import mujoco
    from nao_sim_bridge.sim import contact_parameters
    m0 = mujoco.MjModel.from_xml_string(xml0)
    c = sim_cfg["contact"]
    contact = contact_parameters(float(sum(m0.body_mass)), float(np.linalg.norm(m0.opt.gravity)),
                                 c["r_s_m"], c["mu_s"], c["mu_k"], c["impedance_d"],
                                 c["damping_ratio"], c["friction_used"])
    return _xml(p, sim_cfg, compute_keyframes(xml0, p), contact)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-o", "--output", type=Path, default=XML_PATH)
    args = ap.parse_args(argv)
    xml = build()
    args.output.write_text(xml)
    import mujoco
    m = mujoco.MjModel.from_xml_path(str(args.output))
    print(f"wrote {args.output}: nq={m.nq} nv={m.nv} nu={m.nu} mass={sum(m.body_mass):.5f} kg")
    if args.output == XML_PATH:          # the URDF of the same tree, for RViz / Foxglove / TF
        from .build_urdf import write
        print(f"wrote {write()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
