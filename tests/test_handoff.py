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
    Walk2014 (its push rejection suffers) keeps the local pull-back, with the swing blend (part J). The gait's fold and the
    stabilizer's model go together (else virt_acc is counted twice or not at all)."""
    from nao_gait_nodes.gaits.footsteps import load_config
    from nao_gait_nodes.control.stabilizer import Stabilizer
    assert load_config("zmp_preview")["use_virtual_torque"] is True
    want = {"lipm3d": True, "zmp_preview": True, "walk2014": False, "": False}
    for gait, handoff in want.items():
        assert Stabilizer({"gait": gait})._handoff is handoff, gait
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
