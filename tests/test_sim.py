"""NaoSim behaviour against physics: standing, impulse-momentum, coupled hip, sensors, contact, bad input."""
from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from nao_sim_bridge import contract
from nao_sim_bridge.controller import HoldController
from nao_sim_bridge.sim import NaoSim, contact_parameters

G = 9.81


@pytest.fixture(scope="module")
def standing_run():
    """10 s of standing from the standing keyframe under the HoldController (20000 steps)."""
    sim = NaoSim()
    sim.reset("standing")
    ctl = HoldController()
    ctl.reset(sim.sensor_frame(), sim.keyframe_positions("standing"))
    samples = []
    n = int(round(10.0 / sim.dt))
    for k in range(n):
        frame = sim.sensor_frame()
        sim.set_targets(ctl.update(frame).positions)
        sim.step()
        if k % 100 == 99:
            samples.append((sim.t_s, sim.fsr(), [sim.foot_wrench(s) for s in ("left", "right")],
                            [sim.sole_pose(s) for s in ("left", "right")], sim.fallen(),
                            sim.torso_pose()[0].copy(), sim.tilt_rad()))
    return sim, samples


def _floating(sim: NaoSim, height_m: float = 1.0):
    """Gravity off, robot lifted clear of the floor and at rest."""
    sim.model.opt.gravity[:] = 0.0
    sim.data.qpos[2] += height_m
    sim.data.qvel[:] = 0.0
    mujoco.mj_forward(sim.model, sim.data)


def _momentum(sim: NaoSim) -> np.ndarray:
    return sim.total_mass() * sim.com_velocity()


def test_stands_ten_seconds(standing_run):
    sim, samples = standing_run
    assert sim.t_s == pytest.approx(10.0, abs=1e-9)
    mg = sim.total_mass() * G
    for t, fsr, wrenches, soles, fallen, torso, tilt in samples:
        assert not fallen, t
        if t < 0.5:
            continue   # settling into the 1 mm contact spring
        # Σ FSR ≈ m g within 5 %
        assert abs(fsr.sum() - mg) < 0.05 * mg, (t, fsr.sum(), mg)
        assert np.all(fsr >= 0) and np.all(fsr <= 25.0)
        # CoP of both feet (world) inside the support polygon (the two sole rectangles' hull)
        cop = np.zeros(2)
        ftot = 0.0
        corners = []
        for (fz, cx, cy), (x, y, z, yaw), side in zip(wrenches, soles, ("left", "right")):
            c, s_ = math.cos(yaw), math.sin(yaw)
            cop += fz * np.array([x + c * cx - s_ * cy, y + s_ * cx + c * cy])
            ftot += fz
            # sole outline, NAO_FACTS §1 HK-RD (left; right mirrors y): x -54.66..100.10, y -38.77..51.72 mm
            ys = (-0.03877, 0.05172) if side == "left" else (-0.05172, 0.03877)
            for lx in (-0.05466, 0.10010):
                for ly in ys:
                    corners.append((x + c * lx - s_ * ly, y + s_ * lx + c * ly))
        cop /= ftot
        corners = np.array(corners)
        assert corners[:, 0].min() < cop[0] < corners[:, 0].max()
        assert corners[:, 1].min() < cop[1] < corners[:, 1].max()
        assert torso[2] > 0.3 and tilt < math.radians(2.0), (t, torso, tilt)
    # the feet did not move
    s0, s1 = np.array(samples[5][3]), np.array(samples[-1][3])
    np.testing.assert_allclose(s0[:, :2], s1[:, :2], atol=2e-4)


def test_fsr_reproduce_contact_force_and_cop(standing_run):
    sim, _ = standing_run
    for side in ("left", "right"):
        f_true, x_true, y_true = sim.contact_wrench(side)
        f_fsr, x_fsr, y_fsr = sim.foot_wrench(side)
        assert f_true > 10.0
        assert f_fsr == pytest.approx(f_true, rel=1e-9)
        assert x_fsr == pytest.approx(x_true, abs=1e-9)
        assert y_fsr == pytest.approx(y_true, abs=1e-9)


def test_fsr_cells_saturate():
    """Cells clip at fsr_max_N (25 N, NAO_FACTS §4); shown with the limit lowered below the
    standing load per cell (~6.6 N), since pressing the real robot to 25 N per cell makes
    its 3 N m knees buckle."""
    sim = NaoSim()
    assert sim.fsr_max_N == 25.0
    sim.step(1000)
    loose = sim.fsr()
    assert loose.max() < 25.0 and loose.sum() > 50.0
    sim.fsr_max_N = 6.0
    f = sim.fsr()
    np.testing.assert_allclose(f, np.minimum(loose, 6.0))
    assert np.sum(f == 6.0) >= 2 and f.sum() < loose.sum() - 1.0


def test_fsr_order_matches_contract():
    """Shifting the load forward and to the left raises the front-left cells (contract.FSR_CELLS order)."""
    sim = NaoSim()
    sim.step(400)
    base = sim.fsr()
    sim.apply_push("torso", [4.0, 4.0, 0.0], 0.6)
    sim.step(1000)
    f = sim.fsr()
    i = {n: k for k, n in enumerate(contract.FSR_CELLS)}
    assert f[i["l_foot_front_left"]] > base[i["l_foot_front_left"]]
    assert f[i["r_foot_back_right"]] < base[i["r_foot_back_right"]]
    # off-centre CoP, still inside the cell quad: the cells reproduce force and CoP exactly
    for side in ("left", "right"):
        true, cells = sim.contact_wrench(side), sim.foot_wrench(side)
        assert abs(true[1]) > 0.01 or abs(true[2]) > 0.01
        np.testing.assert_allclose(cells, true, rtol=1e-9, atol=1e-7)   # 2 Newton steps: nm error


def test_push_impulse_changes_momentum_by_J():
    sim = NaoSim()
    _floating(sim)
    p0 = _momentum(sim)
    F = np.array([12.0, -7.0, 5.0])
    duration = 0.1
    n = sim.apply_push("torso", F, duration)
    assert n == round(duration / sim.dt)
    sim.step(n + 50)             # the push ends after n steps; momentum is conserved afterwards
    J = F * duration
    dp = _momentum(sim) - p0
    assert np.linalg.norm(dp - J) < 0.02 * np.linalg.norm(J), (dp, J)
    # and at another body, while the servos move the limbs (internal forces)
    sim.set_targets(sim.keyframe_positions("crouching"))
    p1 = _momentum(sim)
    sim.apply_push("head", -F, 0.05)
    sim.step(400)
    np.testing.assert_allclose(_momentum(sim) - p1, -F * 0.05, atol=0.02 * np.linalg.norm(F * 0.05))


def test_push_at_a_point_adds_its_moment():
    """apply_push(point_m=...): the force acts at a point of the body (here the torso frame's hip
    pitch axis, 0.128 m below the torso CoM): the momentum still changes by J, the angular momentum
    about the robot's CoM by (x_point - x_CoM) x J (the CoM push: (x_torso_CoM - x_CoM) x J)."""
    def kick(point):
        sim = NaoSim()
        _floating(sim)
        bid = sim.model.body("torso").id
        d = sim.data
        arm = (d.xipos[bid] if point is None else d.xpos[bid] + d.xmat[bid].reshape(3, 3) @ point) - sim.com()
        def ang():
            mujoco.mj_subtreeVel(sim.model, d)
            return d.subtree_angmom[bid].copy()    # the torso is the robot's root: about its CoM
        L0, p0 = ang(), _momentum(sim)
        F = np.array([30.0, 0.0, 0.0])
        n = sim.apply_push("torso", F, 0.01, point_m=point)
        sim.step(n + 20)
        J = F * n * sim.dt
        np.testing.assert_allclose(_momentum(sim) - p0, J, atol=0.02 * np.linalg.norm(J))
        return ang() - L0, np.cross(arm, J)
    for point in (None, np.array([0.0, 0.0, -0.085])):
        dL, want = kick(point)
        np.testing.assert_allclose(dL, want, atol=0.03 * np.linalg.norm(want))
    hip, com = kick(np.array([0.0, 0.0, -0.085]))[0], kick(None)[0]
    assert hip[1] < 0.5 * com[1]                      # the hip push turns the robot far less forward
    with pytest.raises(ValueError, match="push point"):
        NaoSim().apply_push("torso", [1.0, 0.0, 0.0], 0.1, point_m=[0.0, 0.0])


def test_coupled_hip_yaw_pitch_follows_left():
    sim = NaoSim()
    _floating(sim)
    q = sim.keyframe_positions("standing")
    iL = contract.JOINT_NAMES.index("LHipYawPitch")
    iR = contract.JOINT_NAMES.index("RHipYawPitch")
    q[iL] = -0.4
    q[iR] = 0.3            # conflicting order: LHipYawPitch has priority (DOC-CTRL)
    sim.set_targets(q)
    sim.step(2000)
    qj = sim.joint_positions()
    assert qj[iL] == pytest.approx(-0.4, abs=0.02)
    assert qj[iR] == pytest.approx(qj[iL], abs=2e-3)
    assert sim.joint_efforts()[iR] == sim.joint_efforts()[iL]


@pytest.mark.parametrize("name,target,vmax,model", [
    ("HeadYaw", 1.5, 8.26797, "urdf"),       # NAO_FACTS §2 HeadYaw velocity limit (URDF5/6)
    ("LKneePitch", 1.8, 6.40239, "urdf"),    # NAO_FACTS §2 LKneePitch
    ("LKneePitch", 1.8, 8700 * 2 * math.pi / 60 / 130.85, "ds6"),   # DS6: 8700 rpm / 130.85
])
def test_velocity_limit(name, target, vmax, model):
    """With setpoint slewing and the motor torque-speed line, a large step moves the joint
    no faster than vmax (5 % margin for inertial coupling); without them it is faster."""
    def peak_speed(cfg):
        sim = NaoSim({**(cfg or {}), "motor_model": model})
        _floating(sim)
        q = sim.keyframe_positions("standing")
        i = contract.JOINT_NAMES.index(name)
        q[i] = target
        sim.set_targets(q)
        peak = 0.0
        for _ in range(1500):
            sim.step()
            peak = max(peak, abs(sim.joint_velocities()[i]))
        return peak, sim.joint_positions()[i]
    peak, q_end = peak_speed(None)
    assert 0.7 * vmax < peak < 1.05 * vmax
    assert q_end == pytest.approx(target, abs=0.02)
    peak_free, _ = peak_speed({"setpoint_slew": False, "motor_torque_speed": False})
    assert peak_free > 1.2 * vmax


def test_setpoint_slews_at_vmax_dt():
    sim = NaoSim({"motor_torque_speed": False, "motor_model": "urdf"})
    q = sim.keyframe_positions("standing")
    i = contract.JOINT_NAMES.index("HeadYaw")
    q[i] = 1.0
    sim.set_targets(q)
    a = [sim.model.actuator(k).name for k in range(sim.model.nu)].index("HeadYaw")
    c0 = sim.data.ctrl[a]
    sim.step(10)
    assert sim.data.ctrl[a] - c0 == pytest.approx(10 * 8.26797 * sim.dt, rel=1e-9)


def test_stiffness_zero_lets_the_arm_hang():
    sim = NaoSim()
    i = contract.JOINT_NAMES.index("LShoulderPitch")
    s = np.ones(26)
    s[i] = 0.0
    sim.set_stiffness(s)
    q = sim.keyframe_positions("standing")
    q[i] = 0.0                                   # command the arm forward
    sim.set_targets(q)
    sim.step(1000)
    assert sim.joint_positions()[i] > 1.2        # limp: the arm hangs down (pitch ~ +pi/2)
    assert abs(sim.joint_efforts()[i]) < 1e-9
    sim.set_stiffness(np.ones(26))
    sim.step(1000)
    assert abs(sim.joint_positions()[i]) < 0.05  # stiff: it goes to the target


def test_static_sink_matches_r_s():
    """Thesis spring k_s = m_r g / r_s: the sink under the robot's weight is ≈ r_s and linear in r_s."""
    sinks = []
    for r_s in (0.001, 0.002):
        sim = NaoSim({"contact": {"r_s_m": r_s}})
        sim.step(3000)
        sink = -0.5 * (sim.sole_pose("left")[2] + sim.sole_pose("right")[2])
        sinks.append(sink)
        assert 0.8 * r_s < sink < 1.4 * r_s   # MuJoCo's diagonal approximation: see contact_parameters
    assert sinks[1] / sinks[0] == pytest.approx(2.0, rel=0.05)


def test_contact_parameters_mapping():
    c = contact_parameters(5.0, 9.81, 0.002, 1000.0, 1000.0, impedance_d=0.9, damping_ratio=1.0)
    K = 0.1 * 9.81 / 0.002
    np.testing.assert_allclose(c["solref"], [-K, -2 * math.sqrt(K)])
    assert c["k_s"] == pytest.approx(5.0 * 9.81 / 0.002)
    assert c["friction"][0] == 1000.0
    with pytest.raises(ValueError, match="r_s_m"):
        contact_parameters(5.0, 9.81, -0.001, 1.0, 1.0)


def test_thesis_friction_holds_the_foot():
    """mu = 1000 (thesis) under a sustained 6 N sideways push: the soles stick (no creep);
    a low mu = 0.05 (< 6 N / 52.6 N) lets the robot slide: friction is really in effect."""
    def slide(mu):
        sim = NaoSim({"contact": {"friction_used": mu}})
        sim.step(1000)
        x0 = np.array(sim.sole_pose("left")[:2])
        sim.apply_push("torso", [0.0, 6.0, 0.0], 2.0)
        sim.step(4000)
        assert np.all(np.isfinite(sim.data.qpos))
        assert sim.data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number == 0
        return np.linalg.norm(np.array(sim.sole_pose("left")[:2]) - x0)
    assert slide(None) < 1e-3
    assert slide(0.05) > 0.02


def test_fallen_detection():
    sim = NaoSim()
    assert not sim.fallen()
    sim.apply_push("torso", [40.0, 0.0, 0.0], 0.3)
    sim.step(4000)
    assert sim.fallen()
    sim.reset("crouching")
    assert not sim.fallen()
    np.testing.assert_allclose(sim.joint_positions(), sim.keyframe_positions("crouching"), atol=1e-9)


def test_sensor_frame_contents():
    sim = NaoSim()
    sim.step(2000)
    f = sim.sensor_frame()
    assert f.joint_pos.shape == (26,) and f.fsr.shape == (8,)
    assert f.t_s == pytest.approx(1.0)
    # at rest the accelerometer reads +g up in the torso frame (specific force)
    np.testing.assert_allclose(f.accel, [0, 0, G], atol=0.3)
    np.testing.assert_allclose(f.gyro, 0.0, atol=0.05)
    np.testing.assert_allclose(f.torso_quat, sim.torso_pose()[1])


@pytest.mark.parametrize("call,match", [
    (lambda s: s.set_targets(np.full(26, np.nan)), "NaN"),
    (lambda s: s.set_targets(np.zeros(25)), "shape"),
    (lambda s: s.set_stiffness(np.zeros(27)), "shape"),
    (lambda s: s.set_stiffness(np.full(26, 1.5)), r"\[0, 1\]"),
    (lambda s: s.reset("sitting"), "known keyframes"),
    (lambda s: s.keyframe_positions("nope"), "known keyframes"),
    (lambda s: s.apply_push("tail", [1, 0, 0], 0.1), "unknown body"),
    (lambda s: s.apply_push("torso", [1, 0], 0.1), "3 finite"),
    (lambda s: s.apply_push("torso", [1, 0, 0], -1.0), "duration"),
    (lambda s: s.foot_wrench("middle"), "side"),
])
def test_bad_input_raises_value_error(call, match):
    sim = NaoSim()
    with pytest.raises(ValueError, match=match):
        call(sim)


def test_bad_config_raises_value_error():
    with pytest.raises(ValueError, match="unknown config key"):
        NaoSim({"timestep": 0.001})
    with pytest.raises(ValueError, match="unknown config key"):
        NaoSim({"contact": {"mu": 1.0}})
    with pytest.raises(ValueError, match="r_s_m"):
        NaoSim({"contact": {"r_s_m": 0.0}})


def test_foot_wrenches_equal_foot_wrench():
    """NaoSim.foot_wrenches() (one FSR split for both feet, the batch runner's log) returns exactly
    (foot_wrench("left"), foot_wrench("right")): standing, pushed sideways and back (the CoP
    moves over the soles, one foot unloads) and lifted clear of the floor (no contact)."""
    sim = NaoSim()
    sim.reset("standing")
    q0 = sim.keyframe_positions("standing")
    seen_unloaded = seen_loaded = 0
    for k in range(1200):
        if k == 200:
            sim.apply_push("torso", np.array([0.0, 25.0, 0.0]), 0.1)
        if k == 600:
            sim.apply_push("torso", np.array([-20.0, -25.0, 0.0]), 0.1)
        if k == 1100:
            sim.data.qpos[2] += 0.5        # lifted: both feet off the floor
            mujoco.mj_forward(sim.model, sim.data)
        sim.set_targets(q0)
        sim.step()
        if k % 5 == 0:
            both = sim.foot_wrenches()
            assert both == (sim.foot_wrench("left"), sim.foot_wrench("right")), k
            seen_unloaded += sum(w[0] == 0.0 for w in both)
            seen_loaded += sum(w[0] > 0.0 for w in both)
    assert seen_loaded > 100 and seen_unloaded >= 2, (seen_loaded, seen_unloaded)
