"""Honda's virtual-torque hand-off (issue 8 item 2): the stabilizer hands on only its own unrealised
torque, and ZMP preview bounds the model displacement it folds in (virtual_dcm_limit_m)."""
import itertools
import math

import numpy as np
import pytest

from nao_gait_nodes.gaits.gait_api import RobotState
from nao_gait_nodes.gaits.zmp_preview import ZmpPreviewGait
from test_stabilizer import frame, ref, stab


def test_handoff_virtual_torque_excludes_the_plans_own_zmp_outside_the_polygon():
    """A plan ZMP 10 cm outside the left sole with no balance error: the local model counts the
    clamp back into the polygon as virtual torque, the hand-off does not; with the plan's ZMP
    inside the polygon both give the same τ_virt (the commanded ZMP is the same in both)."""
    for (zmp, outside), compiled in itertools.product((((0.02, 0.15), True), ((0.02, 0.05), False)),
                                                      (True, False)):
        out = {}
        for model in ("local", "handoff"):
            s = stab(virtual_model=model)
            s.jit = s.jit and compiled          # the Numba step (stabilizer_jit) and the Python one
            s.set_reference(ref(support=1.0, zmp=zmp))
            q = s.update(frame(pitch=0.0 if outside else 0.3)).positions
            out[model] = (np.array(s.status["tau_virt"]), np.array(s.status["zmp_cmd"]), q)
        np.testing.assert_array_equal(out["local"][1], out["handoff"][1])
        if outside:
            assert abs(out["local"][0][1]) > 1.0          # m g x ~5.5 cm of clamp = ~2.9 N m
            np.testing.assert_allclose(out["handoff"][0], 0.0, atol=1e-12)
        else:
            assert abs(out["local"][0][0]) > 0.1           # the tilt's torque saturates at the toe
            np.testing.assert_allclose(out["handoff"][0], out["local"][0], rtol=1e-12, atol=1e-12)


def _state(t, virt_acc=None):
    z = np.zeros
    st = RobotState(t, z(26), z(26), z(8), z(3), z(3), z(3))
    st.predicted = None if virt_acc is None else {"virt_acc": np.array(virt_acc, float), "virt_dt_s": 0.02}
    return st


@pytest.mark.parametrize("limit", [0.01, 0.0])
def test_zmp_preview_folds_the_virtual_acceleration_with_a_bounded_dcm_displacement(limit):
    """use_virtual_torque: the shadow model x_nom is the model of a gait that gets no virtual
    acceleration, and the DCM displacement ξ_d = δc + δċ/ω of the folded model from it stays within
    virtual_dcm_limit_m (0 = unbounded: a steady 3 m/s² lateral push runs past it)."""
    l0, r0 = np.array([0.0, 0.05, 0.0, 0.0]), np.array([0.0, -0.05, 0.0, 0.0])
    ho = ZmpPreviewGait({"use_virtual_torque": True, "virtual_dcm_limit_m": limit})
    plain = ZmpPreviewGait()
    for g in (ho, plain):
        g.reset(_state(0.0), l0, r0)
        g.set_command(0.1, 0.0, 0.0)
    w = math.sqrt(9.81 / 0.26)
    xi_max = 0.0
    for i in range(50):
        t = 0.02 * i
        ho.plan(t, _state(t, (0.0, 3.0)))
        plain.plan(t, _state(t))
        np.testing.assert_allclose(ho._x_nom, plain._x, atol=1e-12)
        d = ho._x - ho._x_nom
        xi = d[0] + d[1] / w
        assert abs(xi[0]) < 1e-12                          # nothing handed on in x
        xi_max = max(xi_max, abs(xi[1]))
    if limit:
        assert xi_max == pytest.approx(limit, rel=1e-9)
    else:
        assert xi_max > 0.02


def test_per_gait_virtual_model_defaults():
    """issue 8 item 2's measured choice: 3D-LIPM takes the hand-off (its closed loop from the
    observed CoM); ZMP preview takes it too, folded into its model, together with the swing blend
    that removes the touch-down vault (p8x; without the blend the hand-off had no margin);
    Walk2014 folds the hand-off into its next foothold with the local pull-back kept on top (local_handoff,
    part H2), with the swing blend (part J); dmp (no online footsteps) and the mode planner keep local. The
    gait's fold and the stabilizer's model go together (else virt_acc is counted twice or not at all)."""
    from nao_gait_nodes.gaits.footsteps import load_config
    from nao_gait_nodes.control.stabilizer import Stabilizer
    assert load_config("zmp_preview")["use_virtual_torque"] is True
    assert load_config("walk2014")["use_virtual_torque"] is True
    want = {"lipm3d": (True, False), "zmp_preview": (True, False), "walk2014": (False, True),
            "dmp": (False, False), "mode_planner": (False, False), "": (False, False)}
    for gait, (handoff, local_handoff) in want.items():
        s = Stabilizer({"gait": gait})
        assert (s._handoff, s._return_handoff) == (handoff, local_handoff), gait
    for gait in ("zmp_preview", "walk2014"):       # Walk2014 takes the blend too (issue 8 part J)
        assert Stabilizer({"gait": gait})._blend_h == 0.02, gait
    for gait in ("lipm3d", ""):
        assert Stabilizer({"gait": gait})._blend_h is None, gait
    assert Stabilizer({"gait": "lipm3d", "virtual_model": "local"})._handoff is False


def test_preview_servo_answers_a_dcm_displacement_with_a_larger_zmp_peak():
    """Why the hand-off needs virtual_dcm_limit_m on fixed footsteps: the thesis's preview servo
    (Q_e 50500, Q_x 0, R 0.59, N 35, T_s 0.02) brings a model kicked by δċ back with a ZMP peak of
    3.76 ξ (ξ = δċ/ω) 40 ms later, which leaves the sole for ξ beyond ~1 cm."""
    from nao_gait_nodes.gaits.zmp_preview import PreviewController
    c = PreviewController(0.02, 0.26, 9.81, 50500.0, 0.0, 0.59, 35)
    w = math.sqrt(9.81 / 0.26)
    x, e, ps = np.array([[0.0], [0.1], [0.0]]), np.zeros(1), []
    for _ in range(50):
        p = (c.C @ x)[0]
        e = e + p
        ps.append(p[0])
        x = c.A @ x + c.B @ c.control(x, e, np.zeros((35, 1)))[None, :]
    assert max(ps) / (0.1 / w) == pytest.approx(3.76, abs=0.01)
    assert int(np.argmax(ps)) == 2


@pytest.mark.parametrize("integral, lo, hi", [(False, -0.16, -0.12), (True, -0.91, -0.87)])
def test_zmp_preview_hand_off_displacement_returns_without_the_integral_overshoot(integral, lo, hi):
    """Issue 8 p8z, the cause of the start drift: one virtual acceleration kick (no bound) makes a
    DCM displacement ξ0 of the folded model; the preview servo brings it back. With the servo's
    integral error Σe integrating the displacement's ZMP too (virtual_integral true) it overshoots
    to -0.89 ξ0 within 0.2 s, close to the 0.3 s step, so alternating per-step kicks pile up; with
    Σe kept on the undisplaced model (the default) the return undershoots only -0.14 ξ0."""
    l0, r0 = np.array([0.0, 0.05, 0.0, 0.0]), np.array([0.0, -0.05, 0.0, 0.0])
    g = ZmpPreviewGait({"use_virtual_torque": True, "virtual_dcm_limit_m": 0.0, "virtual_integral": integral})
    g.reset(_state(0.0), l0, r0)
    g.set_command(0.1, 0.0, 0.0)
    w = math.sqrt(9.81 / 0.26)
    xis = []
    for i in range(40):
        t = 0.02 * i
        plan = g.plan(t, _state(t, (0.0, 0.5) if i == 1 else None))
        d = g._x - g._x_nom
        xis.append(float(d[0, 1] + d[1, 1] / w))
        np.testing.assert_allclose(plan.com[0, :2], g._x[0], atol=1e-12)   # the plan starts at the folded model
    xi0 = xis[1]
    assert xi0 > 0
    assert lo < min(xis) / xi0 < hi
    assert abs(xis[-1]) < 0.05 * xi0


@pytest.mark.parametrize("a_v", [(0.02, -0.01), (0.02, 0.01), (0.2, 0.1), (0.2, -0.1)])
def test_walk2014_moves_the_next_foothold_by_the_handed_on_dcm(a_v):
    """Walk2014's fold (use_virtual_torque, Honda §III-B): a constant virtual acceleration a_v handed on
    over the step displaces the model by δc = a t²/2, δċ = a t; at the support switch the next foothold
    (the new swing sole's landing) moves by ξ_v = δc + δċ/ω, clipped sagittally to ±0.03 m and laterally
    to [0, 0.005 m] outward (virtual_foothold_limit_m, virtual_foothold_inward_limit_m), while the
    body's plan stays where it was; the fold then restarts."""
    from nao_gait_nodes.gaits.lipm3d import load_config
    from nao_gait_nodes.gaits.walk2014 import Walk2014Gait
    cfg = load_config("walk2014")
    (lim_x, lim_out), lim_in = cfg["virtual_foothold_limit_m"], cfg["virtual_foothold_inward_limit_m"]
    assert lim_in == 0.0 and 0 < lim_out < 0.01 and lim_x == 0.03      # the bounds this test is sized for
    l0, r0 = np.array([0.0, 0.05, 0.0, 0.0]), np.array([0.0, -0.05, 0.0, 0.0])
    out = {}
    for fold in (False, True):
        g = Walk2014Gait({"use_virtual_torque": fold, "virtual_foothold_step": "next"})
        g.reset(_state(0.0), l0, r0)
        g.set_command(0.2, 0.0, 0.0)
        g.plan(0.0, _state(0.0, a_v))          # starts the first step: nothing to displace yet
        t, n = 0.0, 0
        while not g.switch_times:              # no FSR load: the step ends by the 3 T timeout
            n += 1
            t = round(n * 0.02, 9)
            g.plan(t, _state(t, a_v))
        ph = g.phase
        out[fold] = (ph.swing(ph.t0 + ph.T)[:2], ph.base(ph.t0 + ph.T), n, g.virtual_displacement.copy(), -ph.side)
    (sw0, base0, n0, _, _), (sw1, base1, n1, disp, swing_side) = out[False], out[True]
    assert n0 == n1 and n1 > 10
    t_f = n1 * 0.02                            # the hand-offs folded: each of the n plans after the start
    omega = math.sqrt(9.81 / 0.26)
    a = np.array(a_v)
    xi = a * t_f ** 2 / 2 + a * t_f / omega
    want = np.array([np.clip(xi[0], -lim_x, lim_x), swing_side * np.clip(swing_side * xi[1], -lim_in, lim_out)])
    assert abs(xi[0]) > lim_x or abs(xi[0]) < 0.01          # both the clipped and the free case are met
    np.testing.assert_allclose(sw1 - sw0, want, rtol=1e-9, atol=1e-12)
    if swing_side * xi[1] > 0:
        assert abs(want[1]) > 0.003                         # outward: the foothold really moves
    np.testing.assert_allclose(base1, base0, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(disp, 0.0)   # absorbed into the plan: the fold restarts

@pytest.mark.parametrize("compiled", [True, False])
def test_local_handoff_hands_on_what_the_pull_back_returns(compiled):
    """virtual_model local_handoff (Walk2014's): δc evolves exactly as with local (the same joint
    targets), and the virt_acc handed on is the spring's part of δc̈, 2w δċ + w² δc of the state before
    the step, so the displacement is in δc or with the planner, never in both: what local's
    τ_virt/(m z0) put in over the steps equals what was handed on plus what δċ still holds."""
    out = {}
    for model in ("local", "local_handoff"):
        s = stab(virtual_model=model)
        s.jit = s.jit and compiled             # the Numba step (stabilizer_jit) and the Python one
        s.set_reference(ref(support=1.0, zmp=(0.02, 0.05)))
        w = s._w_ret
        q, va, ret, put = [], [], [], []
        for k in range(100):
            dc0, dcv0 = s.dc.copy(), s.dcv.copy()
            q.append(np.array(s.update(frame(roll=0.3, t=k * s.dt)).positions))
            va.append(np.array(s.status["virt_acc"]))
            ret.append(2 * w * dcv0 + w * w * dc0)
            put.append(s._gv * np.array(s.status["tau_virt"]) / (s.m * s.z0))
        out[model] = (np.array(q), np.array(va), np.array(ret), np.array(put), s)
    (q_l, va_l, _, put_l, _), (q_h, va_h, ret_h, put_h, s_h) = out["local"], out["local_handoff"]
    np.testing.assert_array_equal(q_l, q_h)            # the local model and the targets are untouched
    np.testing.assert_array_equal(put_l, put_h)
    np.testing.assert_allclose(va_l, put_l, rtol=1e-12, atol=1e-15)   # local hands on all of it
    assert np.abs(put_h[:, 1]).max() > 1.0             # the 0.3 rad tilt's torque is not realisable
    np.testing.assert_allclose(va_h, ret_h, rtol=1e-12, atol=1e-15)
    assert np.abs(s_h.dc).max() < s_h._dc_lim          # the δc bound did not clip: nothing lost
    np.testing.assert_allclose(va_h.sum(axis=0) * s_h.dt + s_h.dcv, put_h.sum(axis=0) * s_h.dt,
                               rtol=1e-9, atol=1e-12)
    assert np.abs(va_h[-1, 1]) > 0.1 * np.abs(put_h[-1, 1])   # a real share has gone to the planner


def test_walk2014_current_step_option_moves_the_landing_in_progress():
    """virtual_foothold_step current (the option): the landing of the step in progress follows the
    displaced model's ξ_v at each plan (outward part, bounded), the body's plan does not move."""
    from nao_gait_nodes.gaits.walk2014 import Walk2014Gait
    l0, r0 = np.array([0.0, 0.05, 0.0, 0.0]), np.array([0.0, -0.05, 0.0, 0.0])
    g = Walk2014Gait({"use_virtual_torque": True, "virtual_foothold_step": "current"})
    g.reset(_state(0.0), l0, r0)
    g.set_command(0.2, 0.0, 0.0)
    g.plan(0.0, _state(0.0))
    swing_side = -g.phase.side
    a_y = 0.01 * swing_side                    # outward for the foot in the air
    for n in range(1, 6):
        g.plan(n * 0.02, _state(n * 0.02, (0.0, a_y)))
    ph = g.phase
    t_f = 5 * 0.02
    xi = a_y * t_f ** 2 / 2 + a_y * t_f / math.sqrt(9.81 / 0.26)
    assert 0 < abs(xi) < 0.005
    np.testing.assert_allclose(ph.rel_w1 - ph.rel_w1_plan, [0.0, xi], rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(g.last_foothold_shift, [0.0, xi], rtol=1e-9, atol=1e-15)


@pytest.mark.parametrize("key, value", [("virtual_foothold_limit_m", [True, 0.005]),
                                        ("virtual_foothold_limit_m", 0.005),
                                        ("virtual_foothold_limit_m", ["0.03", 0.005]),
                                        ("virtual_foothold_limit_m", [0.03, -0.005]),
                                        ("virtual_foothold_inward_limit_m", True),
                                        ("virtual_foothold_inward_limit_m", float("nan")),
                                        ("virtual_foothold_step", "later"), ("use_virtual_torque", 1)])
def test_walk2014_refuses_bad_hand_off_settings_naming_the_key(key, value):
    """Walk2014's hand-off keys (issue 8 part H2): a bool or a string is not a bound in metres."""
    from nao_gait_nodes.gaits.walk2014 import Walk2014Gait
    with pytest.raises(ValueError, match=key):
        Walk2014Gait({key: value})


def test_dmp_weights_file_of_the_wrong_type_is_a_clear_error():
    from nao_gait_nodes.learning.gait import weights_file_path
    with pytest.raises(ValueError, match="weights_file must be a file name"):
        weights_file_path(5)
    assert weights_file_path("dmp_power_weights.npz").is_file()     # the shipped default, from the config directory
