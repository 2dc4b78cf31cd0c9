"""Cores of the Honda parallel mode planner (seed 001, eqs. 4-23) against their equations."""
import math

import numpy as np
import pytest

from mode_planner_node import ltvip
from mode_planner_node.config import load_config
from mode_planner_node.cyclic_gait import solve_cyclic, target_dcm, template_torque, zmp_torque
from mode_planner_node.modes import Step, build_timeline, mode_limits, nominal_steps, two_piece_height
from mode_planner_node.ranking import allowed_modes, energy_cost, rank, total_cost
from mode_planner_node.step_modification import approximated_gradient, descend
from mode_planner_node.torque_limits import (Flywheel, friction_limit, ground_room, limit_support, upper_body_pitch_inertia,
                                             upper_body_roll_inertia)

G, Z0, M, DT = 9.81, 0.26, 5.36, 0.01


def test_ltvip_constant_height_matches_lip_closed_form():
    n = 50
    A, B = ltvip.discretize(np.full(n, Z0), np.zeros(n), M, DT, G)
    x = ltvip.propagate(A, B, [0.01, 0.05], np.zeros(n))
    xc, vc = ltvip.lip_closed_form(0.01, 0.05, DT * np.arange(n + 1), Z0, G)
    np.testing.assert_allclose(x[:, 0], xc, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(x[:, 1], vc, rtol=1e-12, atol=1e-15)
    # a constant torque = a constant ZMP p = -tau/(m g) (eq. 3)
    p = 0.03
    x = ltvip.propagate(A, B, [0.01, 0.0], np.full(n, -M * G * p))
    xc, _ = ltvip.lip_closed_form(0.01, 0.0, DT * np.arange(n + 1), Z0, G, p=p)
    np.testing.assert_allclose(x[:, 0], xc, rtol=1e-10)


def test_ltvip_time_varying_height_matches_fine_integration():
    n = 30
    t = DT * np.arange(n)
    z = Z0 + 0.01 * np.sin(2 * math.pi * t / 0.3)
    zdd = -0.01 * (2 * math.pi / 0.3) ** 2 * np.sin(2 * math.pi * t / 0.3)
    A, B = ltvip.discretize(z, zdd, M, DT, G)
    x = ltvip.propagate(A, B, [0.0, 0.1], np.full(n, 0.2))
    # RK4 with w^2, 1/(m z) held per sample (the zero-order hold eq. 5 assumes), 100 sub-steps
    s = np.array([0.0, 0.1])
    for k in range(n):
        w2, b = (G + zdd[k]) / z[k], 0.2 / (M * z[k])
        f = lambda y: np.array([y[1], w2 * y[0] + b])
        h = DT / 100
        for _ in range(100):
            k1 = f(s); k2 = f(s + h / 2 * k1); k3 = f(s + h / 2 * k2); k4 = f(s + h * k3)
            s = s + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    np.testing.assert_allclose(x[-1], s, rtol=1e-9)


def test_flight_is_ballistic():
    A, B = ltvip.discretize(np.full(5, Z0), np.full(5, -G), M, DT, G)
    np.testing.assert_allclose(A[0], [[1, DT], [0, 1]])
    x = ltvip.propagate(A, B, [0.0, 0.3], np.zeros(5))
    np.testing.assert_allclose(x[-1], [0.3 * 5 * DT, 0.3])


def test_dcm_of_constant_height_is_lip_dcm():
    K = 40
    A, _ = ltvip.discretize(np.full(K, Z0), np.zeros(K), M, DT, G)
    d = ltvip.dcm_decomposition(ltvip.transition(A, K, 0))
    w = math.sqrt(G / Z0)
    assert d.lambda_q == pytest.approx(math.exp(w * K * DT), rel=1e-12)
    assert d.lambda_p == pytest.approx(math.exp(-w * K * DT), rel=1e-12)
    np.testing.assert_allclose(d.v_q, [1.0, 1.0 / w], rtol=1e-12)
    # eq. (7): Gamma^-1 phi Gamma = diag(lambda_p, lambda_q)
    phi = ltvip.transition(A, K, 0)
    D = np.linalg.inv(d.gamma) @ phi @ d.gamma
    np.testing.assert_allclose(D, np.diag([d.lambda_p, d.lambda_q]), atol=1e-9 * d.lambda_q)


def test_divergent_weights_reproduce_eq9():
    n = 25
    rng = np.random.default_rng(0)
    z = Z0 + 0.005 * rng.standard_normal(n)
    A, B = ltvip.discretize(z, rng.standard_normal(n), M, DT, G)
    u = rng.standard_normal(n)
    v = np.array([1.0, 0.3])
    c = ltvip.divergent_row_weights(A, B, v, n)
    direct = sum(v @ ltvip.transition(A, n, i + 1) @ B[i] * u[i] for i in range(n))
    assert c @ u == pytest.approx(direct, rel=1e-12)


def test_target_dcm_eq10_closes_the_cycle():
    lam, qu = 3.0, np.array([0.02, -0.01])
    s0, se = np.array([0.0, 0.05]), np.array([0.1, 0.05])
    q0 = target_dcm(qu, s0, se, lam)
    np.testing.assert_allclose(lam * q0 + qu - se, q0 - s0, atol=1e-15)


def _walk_case(T=0.3, n_steps=5, first_side=-1, v=(0.0, 0.0)):
    cfg = load_config()
    lims = {m: mode_limits(cfg, m) for m in cfg["mode"]}
    first = Step(side=first_side, pose=np.array([0.0, -0.05]), t_start=0.0, T=T, mode="walk",
                 zmp_from=np.array([0.02, 0.0]))
    steps = nominal_steps(first, n_steps, v, ["walk"] * n_steps, lims, cfg, [T] * n_steps)
    return cfg, lims, steps


def test_alpha_eq14_reaches_target_dcm_and_cyclic_gait_repeats():
    cfg, lims, steps = _walk_case()
    tl = build_timeline(steps[:4], lims, 0.0, Z0, 0.0, cfg, {"heel_x": -0.055, "toe_x": 0.1, "inner_y": -0.039, "outer_y": 0.052},
                        np.array([0.0, 0.05]))
    A, B = ltvip.discretize(tl.z, tl.z_dd, M, DT, G)
    tau_des = zmp_torque(tl.p_des, M, G, tl.z_dd)
    k_c0, k_ce = int(tl.k_start[2]), int(tl.k_start[4])
    tmpl = template_torque(tl.contact, tl.z_dd, M, G, k_c0)
    x0 = np.array([[0.03, 0.1], [0.0, 0.2]])          # a pushed state
    sol = solve_cyclic(A, B, x0, tau_des, np.zeros_like(tau_des), tmpl, k_c0, k_ce, steps[2].pose, steps[4].pose)
    # simulate eq. (5) with tau_req: the DCM at k_c0 equals the target DCM (eq. 11), per axis
    for a in range(2):
        x = ltvip.propagate(A, B, x0[a], sol.tau_req[:, a])
        assert sol.v_q @ x[k_c0] == pytest.approx(sol.q_target[a], abs=1e-9)
        # and the cyclic gait ends relatively equal: q[k_ce] - s_ce = q[k_c0] - s_c0 (eq. 10)
        assert sol.v_q @ x[k_ce] - steps[4].pose[a] == pytest.approx(sol.v_q @ x[k_c0] - steps[2].pose[a], abs=1e-9)


def test_timeline_heights_per_mode():
    cfg = load_config()
    lims = {m: mode_limits(cfg, m) for m in cfg["mode"]}
    sole = {"heel_x": -0.055, "toe_x": 0.1, "inner_y": -0.039, "outer_y": 0.052}
    for mode in ("walk", "run", "hop"):
        first = Step(side=-1, pose=np.array([0.0, -0.05]), t_start=0.0, T=0.3, mode=mode, zmp_from=np.zeros(2))
        steps = nominal_steps(first, 4, (0, 0), [mode] * 4, lims, cfg, [0.3] * 4)
        tl = build_timeline(steps, lims, 0.0, Z0, 0.0, cfg, sole, np.array([0.0, 0.05]))
        if mode == "walk":
            assert np.all(tl.z_dd == 0) and np.all(tl.z == Z0)
            assert set(tl.contact) == {1, 2}
        else:
            n_fl = int(round(lims[mode].flight_s / DT))
            assert np.sum(tl.contact == 0) == 4 * n_fl
            assert np.all(tl.z_dd[tl.contact == 0] == -G)
            # each support part returns to z0 with the take-off speed g T_f / 2
            assert tl.z_end == pytest.approx(Z0, abs=1e-12)     # ballistic flight lands at the take-off height
            assert tl.v_end == pytest.approx(-0.5 * G * n_fl * DT, rel=1e-9)
        sides = [s.side for s in steps]
        assert sides == ([-1, -1, -1, -1] if mode == "hop" else [-1, 1, -1, 1])


def test_timeline_height_acceleration_is_bounded_late_in_a_jump_step():
    """A hop step planned 20 ms before its flight from a CoM 3 cm low: the two-piece height would ask
    ~(0.03 m)/(0.01 s)^2 of the legs; with max_height_accel_mps2 the support z_dd stays inside it."""
    cfg = load_config()
    lims = {m: mode_limits(cfg, m) for m in cfg["mode"]}
    sole = {"heel_x": -0.055, "toe_x": 0.1, "inner_y": -0.039, "outer_y": 0.052}
    first = Step(side=-1, pose=np.array([0.0, -0.05]), t_start=0.0, T=0.2, mode="hop", zmp_from=np.zeros(2))
    steps = nominal_steps(first, 3, (0, 0), ["hop"] * 3, lims, cfg, [0.2] * 3)
    t_now = 0.2 - lims["hop"].flight_s - 0.02
    zmax = cfg["max_height_accel_mps2"]
    tl = build_timeline(steps, lims, t_now, Z0 - 0.03, 0.0, cfg, sole, np.array([0.0, 0.05]))
    assert np.max(np.abs(tl.z_dd[tl.contact != 0])) == pytest.approx(zmax)
    tl0 = build_timeline(steps, lims, t_now, Z0 - 0.03, 0.0, {**cfg, "max_height_accel_mps2": None}, sole,
                         np.array([0.0, 0.05]))
    assert np.max(np.abs(tl0.z_dd[tl0.contact != 0])) > 10 * zmax      # unbounded before


def test_swing_reach_box():
    from mode_planner_node.planner import swing_reach_box
    lo, hi = swing_reach_box([0.0, -0.1], [0.08, 0.0], [0.01, -0.05], 0.02)
    assert lo == pytest.approx([0.0, -0.07]) and hi == pytest.approx([0.03, -0.03])
    lo, hi = swing_reach_box([0.0, -0.1], [0.08, 0.0], [0.2, -0.05], 0.02)   # out of reach: nearest point
    assert lo == pytest.approx([0.08, -0.07]) and hi == pytest.approx([0.08, -0.03])


def test_two_piece_height_exact():
    a1, a2 = two_piece_height(0.25, -0.1, 0.26, 0.2, 0.2)
    h = 0.1
    v = -0.1 + a1 * h
    z = 0.25 - 0.1 * h + 0.5 * a1 * h * h
    z += v * h + 0.5 * a2 * h * h
    v += a2 * h
    assert (z, v) == (pytest.approx(0.26), pytest.approx(0.2))


def test_support_limit_and_flight_zero_torque_eq15():
    tau_req = np.array([[-M * G * 0.5, 0.0], [-M * G * 0.01, M * G * 0.01], [5.0, 5.0]])
    lo = np.array([[-0.05, -0.04], [-0.05, -0.04], [np.nan, np.nan]])
    hi = np.array([[0.1, 0.05], [0.1, 0.05], [np.nan, np.nan]])
    tau, p = limit_support(tau_req, np.array([0.0, 0.0, -G]), lo, hi, np.array([1, 1, 0]), M, G)
    assert p[0, 0] == pytest.approx(0.1)                 # saturated at the toe
    np.testing.assert_allclose(tau[1], tau_req[1])       # inside: unchanged
    np.testing.assert_allclose(tau[2], 0.0)              # flight: no ground torque
    assert np.all(np.isnan(p[2]))


def test_flywheel_eqs16_18():
    fw = Flywheel(0.09, 1.0, 0.1, (True, False))
    r = np.zeros((40, 2)); r[:5] = [0.5, 0.5]
    tw, th, _ = fw.distribute(r, DT)
    np.testing.assert_allclose(tw[:5, 0], 0.5)
    assert np.all(tw[:, 1] == 0)                          # lateral wheel off
    # theta_dd = -tau / I (eq. 18), integrated
    assert th[4, 0] == pytest.approx(-0.5 / 0.09 * DT * DT * (1 + 2 + 3 + 4 + 5), rel=1e-12)
    big = np.full((200, 2), 1.0)
    tw, th, thd = fw.distribute(big, DT)
    assert np.max(np.abs(th[:, 0])) <= 0.1 + 1e-12         # the angle limit holds (braking included)
    assert np.any(tw[:, 0] < 0)                           # it had to brake
    assert thd[-1, 0] == 0.0 and tw[-1, 0] == 0.0         # parked at the limit, taking no torque


def test_roll_flywheel_eqs16_18_its_own_inertia_limits_and_sign():
    """The lateral torque column's wheel (the torso roll about the support hip, issue 9 part G):
    I_wheel = diag(I_pitch, I_roll), its own torque and angle limits, and theta_roll_dd = +tau / I_roll
    (the CoM pushed towards +y is the reaction of rolling the trunk's top towards -y: + ROS roll)."""
    fw = Flywheel((0.09, 0.11), (1.0, 0.8), (0.1, 0.05), (False, True))
    r = np.zeros((40, 2)); r[:5] = [0.5, 0.5]
    tw, th, _ = fw.distribute(r, DT)
    assert np.all(tw[:, 0] == 0) and np.all(th[:, 0] == 0)          # pitch wheel off
    np.testing.assert_allclose(tw[:5, 1], 0.5)
    assert th[4, 1] == pytest.approx(+0.5 / 0.11 * DT * DT * (1 + 2 + 3 + 4 + 5), rel=1e-12)
    tw, th, thd = fw.distribute(np.full((200, 2), -2.0), DT)
    assert tw[0, 1] == -0.8                                         # the roll wheel's own torque limit
    assert np.min(th[:, 1]) >= -0.05 - 1e-12 and np.min(th[:, 1]) < -0.045   # its own angle limit, used
    assert np.any(tw[:, 1] > 0)                                     # braking at the limit
    assert thd[-1, 1] == 0.0 and tw[-1, 1] == 0.0
    # the same wheel on the pitch column turns the other way (theta_pitch_dd = -tau / I)
    both = Flywheel(0.1, 1.0, 0.2, (True, True))
    _, th, _ = both.distribute(np.tile([0.3, 0.3], (10, 1)), DT)
    assert np.array_equal(th[:, 0], -th[:, 1])


def test_upper_body_roll_inertia_from_model_is_plausible():
    I_roll, I_pitch = upper_body_roll_inertia(), upper_body_pitch_inertia()
    # the same ~2.9 kg upper body, about a parallel line through one hip 0.05 m out of the pitch
    # axis' plane: m d^2 adds ~2.9 * 0.05^2 = 0.007 beyond a similar own-axis part
    assert 0.06 < I_roll < 0.2
    assert 0.0 < I_roll - I_pitch < 0.05


def test_flywheel_return_hands_its_reaction_to_the_ground_within_the_polygon():
    """distribute_with_return: with no residual the roll wheel comes back upright, critically damped,
    its reaction on the ground within the room the polygon leaves; the CoM torque (ground extra +
    the wheel's I theta_dd) stays zero; with no room it stays parked; the pitch wheel without a return
    is distribute's, bit for bit."""
    n = 100
    fw = Flywheel((0.09, 0.11), (1.5, 1.5), (0.25, 0.12), (True, True), return_hz=(0.0, 1.0))
    r = np.zeros((n, 2)); r[:10, 0] = 0.4
    room = np.full((n, 2), 5.0)
    tw, th, thd, extra = fw.distribute_with_return(r, DT, (0.0, -0.1), (0.0, 0.0), -room, room)
    ref = fw.distribute(r, DT, (0.0, -0.1), (0.0, 0.0))
    assert tw[:, 0].tobytes() == ref[0][:, 0].tobytes() and th[:, 0].tobytes() == ref[1][:, 0].tobytes()
    assert np.all(extra[:, 0] == 0) and np.all(tw[:, 1] == 0)       # no residual: nothing answers one
    w = 2 * math.pi * 1.0
    t = DT * np.arange(1, n + 1)
    np.testing.assert_allclose(th[:, 1], -0.1 * (1 + w * t) * np.exp(-w * t), atol=3e-3)   # critically damped
    assert abs(th[-1, 1]) < 2e-3 and np.all(th[:, 1] <= 0)          # upright, no overshoot
    wheel_col = 0.11 * np.diff(np.concatenate(([0.0], thd[:, 1]))) / DT    # theta_roll_dd = +tau / I
    np.testing.assert_allclose(extra[:, 1] + wheel_col, 0.0, atol=1e-9)
    small = np.full((n, 2), 0.01)                                  # the ground takes 0.01 N m at most
    _, th2, _, extra2 = fw.distribute_with_return(r, DT, (0.0, -0.1), (0.0, 0.0), -small, small)
    assert np.max(np.abs(extra2[:, 1])) <= 0.01 + 1e-15 and th2[-1, 1] < th[-1, 1] - 0.01   # slower
    zero = np.zeros((n, 2))                                        # a saturated ground: parked
    _, th3, thd3, extra3 = fw.distribute_with_return(r, DT, (0.0, -0.1), (0.0, 0.0), zero, zero)
    assert np.all(th3[:, 1] == -0.1) and np.all(thd3[:, 1] == 0) and np.all(extra3 == 0)


def test_ground_room_is_what_the_polygon_still_holds():
    f = M * G
    tau_gr = np.array([[-f * 0.05, 0.0], [0.0, f * 0.02], [0.0, 0.0]])
    lo = np.array([[-0.03, -0.04]] * 3); hi = np.array([[0.05, 0.04]] * 3)
    room_lo, room_hi = ground_room(tau_gr, np.zeros(3), lo, hi, np.array([1, 1, 0]), M, G)
    # (tau = -f p) ZMP at the toe (0.05): no torque room towards the toe, 0.08 m of ZMP back; ZMP at
    # -0.02 in y: 0.06 m of ZMP to the +y edge (negative torque), 0.02 m to the -y edge
    np.testing.assert_allclose(room_lo[0], [0.0, -f * 0.04]); np.testing.assert_allclose(room_hi[0], [f * 0.08, f * 0.04])
    np.testing.assert_allclose(room_lo[1, 1], -f * 0.06); np.testing.assert_allclose(room_hi[1, 1], f * 0.02)
    assert np.all(room_lo[2] == 0) and np.all(room_hi[2] == 0)     # flight: the ground takes nothing


def test_friction_limit():
    u = friction_limit(100.0, 0.0, Z0, 0.0, M, G, 1.0)
    assert u / (M * Z0) == pytest.approx(G)
    assert friction_limit(1.0, 0.0, Z0, 0.0, M, G, 1.0) == 1.0
    assert friction_limit(1.0, 0.0, Z0, -G, M, G, 1.0) == 0.0


def test_torso_inertia_from_model_is_plausible():
    I = upper_body_pitch_inertia()
    # upper body ~2.9 kg of the 5.36, CoM ~0.15-0.2 m above the hips: m d^2 ~ 0.06-0.12
    assert 0.04 < I < 0.15


def test_approximated_gradient_eq20_and_descent():
    Jq = lambda v: float(np.sum((v - np.array([0.3, -0.2])) ** 2))
    g = approximated_gradient(Jq, np.zeros(2), [1e-4, 1e-4])
    np.testing.assert_allclose(g, [0.6, -0.4], atol=1e-3)
    v, J, _ = descend(Jq, Jq, np.zeros(2), [-1, -1], [1, 1], [1e-4] * 2, [0.2, 0.2], 30, 5)
    assert J < 1e-3
    v, J, _ = descend(Jq, Jq, np.zeros(2), [-1, -0.1], [1, 1], [1e-4] * 2, [0.2, 0.2], 30, 5)
    assert v[1] >= -0.1                                   # stays in the box (Fig. 5 limits)


def test_energy_and_weighted_product_eq22_23():
    assert energy_cost([1.0, -2.0, 3.0, 5.0], 2) == 6.0
    assert total_cost(2.0, 10.0, 1.5, 0.1) == pytest.approx(1.5 * 2.0 * (0.1 * 10 + 1))
    # all stable: the least energy wins (walk), whatever e is
    sel, e = rank({"walk": (0.0, 0.0), "run": (0.0, 100.0), "hop": (0.0, 90.0)}, ["walk", "run", "hop"], 1, 0.01, 1e-9)
    assert sel == "walk" and e["run"] == 0.0
    # stability first: a stable run beats an unstable walk
    sel, _ = rank({"walk": (1.0, 0.0), "run": (0.0, 100.0), "hop": (0.5, 90.0)}, ["walk", "run", "hop"], 1, 0.01, 1e-9)
    assert sel == "run"
    # switching margin keeps the running mode when the other is not clearly better
    sel, _ = rank({"walk": (1.0, 0.0), "run": (0.95, 0.0), "hop": (2.0, 0.0)}, ["walk", "run", "hop"], 1, 0.0, 1e-9,
                  current="walk", switch_margin=0.2)
    assert sel == "walk"
    sel, _ = rank({"walk": (1.0, 0.0), "run": (0.5, 0.0), "hop": (2.0, 0.0)}, ["walk", "run", "hop"], 1, 0.0, 1e-9,
                  current="walk", switch_margin=0.2)
    assert sel == "run"


def test_jump_gate_allows_run_and_hop_only_while_walking_fails():
    """ranking.allowed_modes (issue 9 part B): the jumping modes are candidates only while the walking
    plan's e_stability is above the threshold; rank never selects a mode outside ``allowed``."""
    order = ["walk", "run", "hop"]
    walk_ok = {"walk": (0.2, 0.0), "run": (0.0, 100.0), "hop": (0.0, 90.0)}     # the plain ranking: hop
    assert rank(walk_ok, order, 1, 0.01, 1e-9)[0] == "hop"
    allowed = allowed_modes(walk_ok, ["run", "hop"], "walk", 0.3)
    assert allowed == ["walk"]
    sel, e = rank(walk_ok, order, 1, 0.01, 1e-9, allowed=allowed)
    assert sel == "walk" and set(e) == set(order)                                 # every mode still costed
    walk_fails = {"walk": (0.31, 0.0), "run": (0.0, 100.0), "hop": (0.0, 90.0)}
    assert allowed_modes(walk_fails, ["run", "hop"], "walk", 0.3) == order
    assert rank(walk_fails, order, 1, 0.01, 1e-9, allowed=order)[0] == "hop"
    assert allowed_modes(walk_ok, ["run", "hop"], "walk", None) == order         # null: the paper's ranking
    assert allowed_modes({"run": (0.0, 1.0)}, ["run"], "run", 0.3) == ["run"]    # a forced jumping mode stays
    with pytest.raises(ValueError, match="no allowed mode"):
        rank(walk_ok, order, 1, 0.01, 1e-9, allowed=[])


def test_a_step_switched_to_run_gets_a_run_duration():
    """A walking step whose duration the timing modification had lengthened beyond the running
    range (MEASURED: 0.448 s, the run box of Fig. 5 ends at 0.40 s) and that becomes a run step
    at its start keeps a duration inside the run's [step_T_min_s, step_T_max_s]."""
    from mode_planner_node.planner import PlannerContext, PlannerInput, evaluate_mode
    ctx = PlannerContext.build({"modify_timing": False, "modify_footsteps": False})
    lim = ctx.limits["run"]
    cur = Step(side=1, pose=np.array([0.0, 0.05]), t_start=1.0, T=0.448, mode="walk", zmp_from=np.array([0.02, -0.05]))
    inp = PlannerInput(t_now=1.0, x0=np.array([[0.02, 0.3], [0.03, 0.0]]), z=0.26, z_dot=0.0, tau_virt=np.zeros(2),
                       current=cur, other_pose=np.array([0.0, -0.05]), v_des=np.zeros(2), period=0, T_next=0.3)
    run = evaluate_mode(inp, "run", ctx)
    assert run.steps[0].mode == "run" and lim.step_T_min_s <= run.steps[0].T <= lim.step_T_max_s
    assert evaluate_mode(inp, "walk", ctx).steps[0].T == 0.448      # not switched: the committed duration


def test_kinematic_dcm_matches_the_simulated_com_relative_to_the_sole():
    """state_estimation.KinematicDcm (encoders + IMU attitude + gyro through the model) against
    MuJoCo's own CoM and CoM velocity, relative to the left sole, while a lateral torso push makes
    the robot roll on its feet (so the torso's orientation and rate matter)."""
    from nao_gait_nodes.control.stabilizer import quat_to_rp
    from nao_sim_bridge.sim import NaoSim
    from mode_planner_node.state_estimation import KinematicDcm
    sim = NaoSim()
    sim.reset("standing")
    q = sim.keyframe_positions("standing")
    kd = KinematicDcm()
    sim.apply_push("torso", np.array([0.0, 20.0, 0.0]), 0.1)
    worst_c, worst_v, moved = 0.0, 0.0, 0.0
    for _ in range(8):
        sim.set_targets(q)
        sim.step(int(round(0.02 / sim.dt)))
        f = sim.sensor_frame()
        roll, pitch = quat_to_rp(f.torso_quat)
        c, v = kd.relative(f.joint_pos, f.joint_vel, roll, pitch, f.gyro, +1)
        sole = np.array(sim.sole_pose("left"))[:2]
        c_true = sim.com()[:2] - sole
        v_true = sim.com_velocity()[:2]              # the left sole stays on the floor
        worst_c = max(worst_c, float(np.max(np.abs(c - c_true))))
        worst_v = max(worst_v, float(np.max(np.abs(v - v_true))))
        moved = max(moved, float(np.max(np.abs(v_true))))
    assert moved > 0.1                                  # the push really moved the CoM
    assert worst_c < 5e-4 and worst_v < 5e-3          # measured: 0.1 mm, 1.4 mm/s


def _pushed_inputs():
    from mode_planner_node.planner import PlannerInput
    cur = Step(side=-1, pose=np.array([0.0, -0.05]), t_start=0.9, T=0.3, mode="walk", zmp_from=np.array([0.02, 0.05]))
    out = []
    for t, push, period in ((0.94, [0.3, 0.1], 0), (1.0, [0.05, 0.35], 1), (1.08, [-0.2, -0.25], 2)):
        out.append(PlannerInput(t_now=t, x0=np.array([[0.02, push[0]], [-0.03, push[1]]]), z=0.26, z_dot=0.0,
                                tau_virt=np.zeros(2), current=cur, other_pose=np.array([0.0, 0.05]),
                                v_des=np.zeros(2), period=period, T_next=0.3))
    # a running step late in its flight window, with the wheel already turning, a committed landing
    # and a virtual torque above its deadband; a hopping step early, walking forward
    run = Step(side=1, pose=np.array([0.05, 0.05]), t_start=1.2, T=0.24, mode="run", zmp_from=np.array([0.0, -0.05]))
    out.append(PlannerInput(t_now=1.41, x0=np.array([[0.07, 0.35], [0.04, -0.2]]), z=0.262, z_dot=0.12,
                            tau_virt=np.array([1.0, -5.0]), current=run, other_pose=np.array([0.0, -0.05]),
                            v_des=np.array([0.1, 0.0]), period=3, T_next=0.24, f_next=np.array([0.1, -0.06]),
                            theta0=np.array([0.08, 0.0]), theta_d0=np.array([-0.6, 0.0])))
    hop = Step(side=-1, pose=np.array([0.0, -0.05]), t_start=1.2, T=0.2, mode="hop", zmp_from=np.array([0.0, 0.05]))
    out.append(PlannerInput(t_now=1.23, x0=np.array([[0.01, -0.3], [-0.06, -0.3]]), z=0.255, z_dot=-0.05,
                            tau_virt=np.zeros(2), current=hop, other_pose=np.array([0.0, 0.05]),
                            v_des=np.array([0.05, 0.0]), period=0, T_next=0.2,
                            theta0=np.array([-0.2, 0.0]), theta_d0=np.array([0.9, 0.0])))
    return out


def _bits(r):
    """Everything a ModeResult carries, as bytes (bit-for-bit comparison, signs of zero included)."""
    return ([r.e_stability, r.e_energy, r.n_evaluations, r.alpha.tobytes(), sorted(r.modified.items()), r.friction_limited]
            + [(s.side, s.pose.tobytes(), s.t_start, s.T, s.mode, np.asarray(s.zmp_from).tobytes(), s.ds_ratio)
               for s in r.steps]
            + [np.asarray(getattr(r, f)).tobytes() for f in
               ("t", "com", "com_vel", "zmp", "zmp_des", "dcm", "theta", "theta_d", "z_dd", "contact")])


def test_cycle_cache_gives_identical_results():
    """The fast cycle (cycle_cache: the per-timing cache, the stacked footstep candidates, the memo of
    exact costs, the shared constant-pendulum factors) changes nothing, bit for bit, against every
    candidate evaluated on its own (cycle_cache: false), in pushed cycles where timing and
    footsteps are both modified, in flight and with the wheel turning, for every mode."""
    from mode_planner_node.planner import PlannerContext, evaluate_mode
    on, off = PlannerContext.build({"cycle_cache": True}), PlannerContext.build({"cycle_cache": False})
    modified, flight, wheel = set(), False, False
    for inp in _pushed_inputs():
        for mode in ("walk", "run", "hop"):
            a, b = evaluate_mode(inp, mode, on), evaluate_mode(inp, mode, off)
            modified |= {k for k, v in a.modified.items() if v}
            flight |= bool(np.any(a.contact == 0))
            wheel |= bool(np.any(a.theta[1:, 0] != 0))
            assert _bits(a) == _bits(b), f"{mode} at t = {inp.t_now}"
    assert modified == {"timing", "footsteps"}             # the descent really ran on both variable sets
    assert flight and wheel                                # flights planned, the flywheel turning


def test_roll_flywheel_in_a_pushed_cycle_and_the_cycle_cache_with_it():
    """The roll wheel in the planner (issue 9 part G): a cycle with the CoM moving towards +y over the
    right sole plans the torso's top rolled towards +y (negative roll) within its angle limit, and
    costs less than without it; the roll off plans no roll (and no return); the fast cycle (stacked
    candidates, the wheel's return included) gives the same bits as each candidate alone."""
    from mode_planner_node.planner import PlannerContext, evaluate_mode
    on = PlannerContext.build({"flywheel_axes": [True, True]})
    off = PlannerContext.build({})
    assert on.flywheel.return_hz == (0.0, 1.0) and off.flywheel.return_hz is None
    inp = _pushed_inputs()[1]                       # right support, CoM velocity +0.35 m/s along y
    a, b = evaluate_mode(inp, "walk", on), evaluate_mode(inp, "walk", off)
    assert np.all(b.theta[:, 1] == 0)
    assert a.theta[:, 1].min() < 0 and a.theta[:, 1].max() <= 0 and np.all(np.abs(a.theta[:, 1]) <= 0.12 + 1e-12)
    assert a.e_stability < b.e_stability
    nocache = PlannerContext.build({"flywheel_axes": [True, True], "cycle_cache": False})
    for inp in _pushed_inputs():
        for mode in ("walk", "run", "hop"):
            assert _bits(evaluate_mode(inp, mode, on)) == _bits(evaluate_mode(inp, mode, nocache)), (mode, inp.t_now)
    with pytest.raises(ValueError, match="flywheel_roll_return_hz must be null"):
        PlannerContext.build({"flywheel_roll_return_hz": -1.0})


def test_flywheel_settings_given_nonsense_are_errors_naming_the_key():
    """Each flywheel setting (eqs. 16-18, pitch and roll) checked when the config loads, so the batch
    runner reports it as a usage error: a negative torque or angle limit used to switch the wheel off
    without a word, NaN ran as NaN, a one-element flywheel_axes left the roll wheel off; the count of
    bad settings leads the message."""
    from mode_planner_node.config import load_config
    load_config()
    cases = {"flywheel_roll_max_torque_Nm": -1.0, "flywheel_roll_max_angle_rad": float("nan"),
             "flywheel_roll_inertia_kgm2": -0.5, "flywheel_max_torque_Nm": "x", "flywheel_return_hz": float("inf"),
             "flywheel_roll_return_hz": True, "flywheel_inertia_kgm2": 0.0}
    for key, value in cases.items():
        with pytest.raises(ValueError, match=f"1 bad flywheel setting.*{key} must be"):
            load_config({key: value})
    for axes in ([True], [1, 0], "both", [True, "no"]):
        with pytest.raises(ValueError, match="flywheel_axes must be two booleans"):
            load_config({"flywheel_axes": axes})
    with pytest.raises(ValueError, match="2 bad flywheel settings"):
        load_config({"flywheel_roll_max_torque_Nm": -1.0, "flywheel_max_angle_rad": -1.0})


def test_stacked_footstep_candidates_cost_what_each_costs_alone():
    """J_many over footstep candidates of one timing (the approximated gradient's points, eq. 20)
    gives each candidate's cost of J alone, bit for bit, for both models (exact and approximate)."""
    from mode_planner_node.modes import with_poses
    from mode_planner_node.planner import PlannerContext, _Problem
    ctx = PlannerContext.build()
    for inp in _pushed_inputs()[::2]:
        for mode in ("walk", "run", "hop"):
            base = _Problem(inp, mode, ctx).base_steps
            cands = [with_poses(base, {1: base[1].pose + d1, 2: base[2].pose + d2}, {}, ctx.cfg)
                     for d1, d2 in (([0, 0], [0, 0]), ([0.005, 0], [0, 0]), ([0, 0.005], [0, 0]),
                                    ([0, 0], [0.03, -0.01]), ([-0.02, 0.01], [0.005, 0.0]))]
            for approx in (False, True):
                stacked = _Problem(inp, mode, ctx).J_many(cands, approx)
                alone = [_Problem(inp, mode, ctx).J(c, approx) for c in cands]
                assert [float(j).hex() for j in stacked] == [j.hex() for j in alone], (mode, approx)
                assert len(set(alone)) > 1                 # the candidates differ


def test_constant_pendulum_factors_equal_cyclic_factors():
    """Shared factors of a constant-height pendulum (by distance) = cyclic_factors of each timing."""
    from mode_planner_node.cyclic_gait import ConstantPendulumFactors, cyclic_factors
    A, B = ltvip.discretize(np.full(130, Z0), np.zeros(130), M, DT, G)
    shared = ConstantPendulumFactors(A, B)
    for n, k_c0, k_ce in ((60, 30, 60), (90, 31, 90), (130, 70, 130), (45, 5, 45), (130, 30, 61)):
        a, b = shared(n, k_c0, k_ce), cyclic_factors(A[:n], B[:n], k_c0, k_ce)
        assert a.lambda_q == b.lambda_q
        for f in ("v_q", "c_cyc", "c_tgt", "gq"):
            assert getattr(a, f).tobytes() == getattr(b, f).tobytes(), (n, k_c0, k_ce, f)


def _flywheel_sample_loop(fw, r, dt, theta0, theta_d0):
    """Flywheel.distribute as it was before issue 9 part A: eqs. (16-18) one sample at a time (per
    axis its own I and limits; the roll column with the opposite sign, issue 9 part G)."""
    n = len(r)
    tw, th, thd = np.zeros((n, 2)), np.zeros((n, 2)), np.zeros((n, 2))
    for ax in range(2):
        I, tmax, amax = (float(np.broadcast_to(v, (2,))[ax]) for v in (fw.inertia_kgm2, fw.max_torque_Nm,
                                                                      fw.max_angle_rad))
        a = tmax / I
        sgn = 1.0 if ax == 0 else -1.0
        if not fw.axes[ax]:
            continue
        q, qd = float(theta0[ax]), float(theta_d0[ax])
        for k, u in enumerate((sgn * np.clip(r[:, ax], -tmax, tmax)).tolist()):
            qd1 = qd - u / I * dt
            q1 = q + qd1 * dt
            if abs(q1 + qd1 * abs(qd1) / (2 * a)) > amax:
                u = tmax * (1.0 if qd > 0 else -1.0) if qd != 0 else 0.0
                qd1 = qd - u / I * dt
                if qd != 0 and (qd1 > 0) != (qd > 0):
                    u, qd1 = qd * I / dt, 0.0
                q1 = q + qd1 * dt
            tw[k, ax], q, qd = sgn * u, q1, qd1
            th[k, ax], thd[k, ax] = q, qd
    return tw, th, thd



def _random_wheel_cases(rng, count):
    """``count`` random (residual (n, 2), theta0, theta_dot0) cases for the flywheel: sparse residuals
    of four magnitudes, one case in five with the wheel at rest."""
    for _ in range(count):
        n = int(rng.integers(1, 130))
        r = rng.normal(0, rng.choice([0.01, 0.3, 1, 3]), (n, 2)) * (rng.random((n, 2)) < rng.random())
        th0, thd0 = rng.normal(0, 0.15, 2), rng.normal(0, rng.choice([0.1, 1, 5]), 2)
        if rng.random() < 0.2:
            th0, thd0 = np.zeros(2), np.zeros(2)
        yield r, th0, thd0

def test_flywheel_free_runs_equal_the_sample_loop():
    """The vectorised free-running stretches (sequential accumulate) give the sample loop's numbers
    bit for bit, braking at the angle limit included (random residuals and start states)."""
    rng = np.random.default_rng(3)
    braked = 0
    for axes, I, tmax, amax in (((True, False), 0.05, 1.5, 0.25), ((True, True), 0.05, 1.5, 0.25),
                                ((True, True), (0.05, 0.11), (1.5, 1.2), (0.25, 0.12))):
        fw = Flywheel(I, tmax, amax, axes)
        for r, th0, thd0 in _random_wheel_cases(rng, 300):
            a, b = fw.distribute(r, DT, th0, thd0), _flywheel_sample_loop(fw, r, DT, th0, thd0)
            assert [x.tobytes() for x in a] == [y.tobytes() for y in b]
            braked += bool(np.any(np.sign(a[0][:, 0]) != np.sign(np.clip(r[:, 0], -1.5, 1.5))))
    assert braked > 50                                     # the braking branch was exercised


def test_target_dcm_eq10_division_equals_the_solve():
    """With R_z = I eq. (10)'s solve is a division by (1 - lambda_q): the same bits as LAPACK's."""
    rng = np.random.default_rng(5)
    for _ in range(2000):
        lam = float(np.exp(rng.uniform(0.01, 4)))
        q_u, s0, s1 = (rng.normal(0, 1, 2) * 10 ** rng.uniform(-3, 1) for _ in range(3))
        ref = np.linalg.solve(np.eye(2) - lam * np.eye(2), q_u - s1 + np.eye(2) @ s0)
        assert target_dcm(q_u, s0, s1, lam).tobytes() == ref.tobytes()


def test_timeline_skeleton_is_the_pose_free_part():
    from mode_planner_node.modes import timeline_skeleton, timing_key, with_poses
    cfg = load_config()
    lim = {m: mode_limits(cfg, m) for m in cfg["mode"]}
    sole = {"heel_x": -0.05, "toe_x": 0.1, "inner_y": -0.03, "outer_y": 0.04}
    for mode in ("walk", "run", "hop"):
        first = Step(side=-1, pose=np.array([0.0, -0.05]), t_start=0.9, T=0.3, mode="walk", zmp_from=np.array([0.02, 0.05]))
        steps = nominal_steps(first, 4, [0.1, 0.0], ["walk", mode, mode, mode], lim, cfg)
        moved = with_poses(steps, {1: steps[1].pose + [0.03, -0.01]}, {}, cfg)
        assert timing_key(moved) == timing_key(steps)
        sk = timeline_skeleton(steps, lim, 0.95, 0.26, 0.01, cfg)
        for s in (steps, moved):
            a = build_timeline(s, lim, 0.95, 0.26, 0.01, cfg, sole, np.array([0.0, 0.05]))
            b = build_timeline(s, lim, 0.95, 0.26, 0.01, cfg, sole, np.array([0.0, 0.05]), skeleton=sk)
            for f in ("t", "z", "z_dd", "p_des", "box_lo", "box_hi", "contact", "step_of", "k_start"):
                np.testing.assert_array_equal(getattr(a, f), getattr(b, f), err_msg=f"{mode} {f}")
            assert (a.z_end, a.v_end) == (b.z_end, b.v_end)


def test_planner_kernels_equal_their_references():
    """planner_jit's kernels (the fast cycle's flywheel recursion, timeline skeleton, timeline
    poses, support limit, exact-pendulum cyclic factors and eqs. 10-19's cost, issue 9 part F) give their NumPy references' numbers bit for bit (signs of zero and
    dtypes included) on random residuals, wheel states and step timings of every mode pair, with
    and without the height-acceleration bound and with walking double supports of their own ratio."""
    from mode_planner_node import modes, planner_jit
    from mode_planner_node.modes import with_poses
    rng = np.random.default_rng(17)
    braked = [0, 0]
    wheels = [Flywheel(0.05, 1.5, 0.25, (True, False)), Flywheel(0.05, 1.5, 0.25, (True, True)),
              Flywheel((0.09, 0.05), (1.5, 1.2), (0.25, 0.12), (True, True)),     # per axis; roll column's sign
              Flywheel((0.09, 0.0), (1.5, 1.2), (0.25, 0.12), (True, True)), Flywheel(0.05, 1.5, 0.25, (False, True))]
    for fw in wheels:
        for r, th0, thd0 in _random_wheel_cases(rng, 120):
            a, b = fw.distribute(r, DT, th0, thd0), planner_jit.distribute(fw, r, DT, th0, thd0)
            assert [x.tobytes() for x in a] == [y.tobytes() for y in b]
            for ax in range(2):                            # a wheel torque against its residual: braking
                t_ax = fw._axis(fw.max_torque_Nm, ax)
                braked[ax] += bool(fw.axes[ax] and fw._axis(fw.inertia_kgm2, ax) > 0 and
                                   np.any(np.sign(b[0][:, ax]) != np.sign(np.clip(r[:, ax], -t_ax, t_ax))))
    assert min(braked) > 30                                # the braking branch was exercised on both columns
    cfg = load_config()
    lim = {m: mode_limits(cfg, m) for m in cfg["mode"]}
    sole = {"heel_x": -0.05, "toe_x": 0.1, "inner_y": -0.03, "outer_y": 0.04}
    box = planner_jit.sole_box(sole, float(cfg["polygon_margin_m"]))
    seen = set()
    for zmax in (5.0, None):
        c = {**cfg, "max_height_accel_mps2": zmax}
        for _ in range(150):
            m0, mode = (str(rng.choice(["walk", "run", "hop"])) for _ in range(2))
            first = Step(side=int(rng.choice([-1, 1])), pose=rng.normal(0, 0.05, 2), t_start=0.9,
                         T=float(rng.uniform(0.2, 0.45)), mode=m0, zmp_from=rng.normal(0, 0.05, 2),
                         ds_ratio=None if rng.random() < 0.7 else float(rng.uniform(0, 0.5)))
            steps = nominal_steps(first, 5, rng.normal(0, 0.1, 2), [m0] + [mode] * 4, lim, c,
                                  [first.T] + list(rng.uniform(0.16, 0.45, 4)))
            steps = with_poses(steps, {1: steps[1].pose + rng.normal(0, 0.02, 2)}, {}, c)[:4]
            t_now = 0.9 + float(rng.uniform(0, first.T - 0.011))
            z, zd, other = Z0 + rng.normal(0, 0.02), rng.normal(0, 0.2), rng.normal(0, 0.05, 2)
            ref = modes.timeline_skeleton(steps, lim, t_now, z, zd, c)
            got = planner_jit.timeline_skeleton(steps, lim, t_now, z, zd, c)
            for f in ("k_start", "t", "z", "z_dd", "contact", "step_of"):
                a, b = getattr(ref, f), getattr(got, f)
                assert a.dtype == b.dtype and a.tobytes() == b.tobytes(), f
            assert (ref.z_end, ref.v_end) == (got.z_end, got.v_end)
            for pr, pg in zip(ref.parts, got.parts, strict=True):
                assert pr[:3] == pg[:3] and (pr[3] is None) == (pg[3] is None)
                if pr[3] is not None:
                    assert pr[3].tobytes() == pg[3].tobytes() and pr[4].shape == pg[4].shape
                    assert pr[4].tobytes() == pg[4].tobytes()
            a = build_timeline(steps, lim, t_now, z, zd, c, sole, other, skeleton=ref)
            b = planner_jit.build_timeline(steps, got, c, box, other)
            for f in ("p_des", "box_lo", "box_hi"):
                assert getattr(a, f).tobytes() == getattr(b, f).tobytes(), f
            seen |= {(s.mode, pt[3] is not None, pt[2] < pt[1]) for s, pt in zip(steps, ref.parts)}
    # walking double support, flights and clipped heights were all met
    assert {("walk", True, False), ("run", False, True), ("hop", False, True)} <= seen
    # eq. (15): NumPy's clip semantics (NaN, infinities, signed zeros, empty boxes), flight samples,
    # a zero vertical force in contact; one candidate (n, 2) and stacked ones (C, n, 2)
    special = np.array([np.nan, np.inf, -np.inf, 0.0, -0.0])
    for trial in range(400):
        C, n = int(rng.integers(0, 4)), int(rng.integers(1, 60))
        shape = (n, 2) if C == 0 else (C, n, 2)
        tau = rng.normal(0, 5, shape)
        lo = rng.normal(-0.03, 0.05, shape)
        hi = lo + np.abs(rng.normal(0.05, 0.05, shape)) if rng.random() < 0.8 else lo - 0.01
        for arr in (tau, lo, hi):
            sel = rng.random(shape) < 0.05
            arr[sel] = rng.choice(special, sel.sum())
        zdd, contact = rng.normal(0, 3, n), rng.integers(0, 3, n)
        zdd[rng.random(n) < 0.1] = -G
        with np.errstate(all="ignore"):                    # (NAO_JIT=0: the kernel's NumPy scalars warn too)
            a = limit_support(tau, zdd, lo, hi, contact, M, G)
            b = planner_jit.limit_support(tau, zdd, lo, hi, contact, M, G)
        assert [x.tobytes() for x in a] == [y.tobytes() for y in b] and a[0].shape == b[0].shape, trial
    # eqs. (6-9, 13): the exact pendulum's cyclic factors (time-varying height, flight samples)
    from mode_planner_node.cyclic_gait import cyclic_factors
    for _ in range(200):
        n = int(rng.integers(10, 140))
        z, zdd = Z0 + rng.normal(0, 0.01, n), rng.normal(0, 3, n)
        zdd[rng.random(n) < 0.1] = -G
        A, B = ltvip.discretize(z, zdd, M, DT, G)
        k_c0 = int(rng.integers(1, n - 5))
        k_ce = int(rng.integers(k_c0 + 2, n + 1))
        try:
            a = cyclic_factors(A, B, k_c0, k_ce)
        except ValueError:                                 # no divergent/convergent split: both say so
            with pytest.raises(ValueError):
                planner_jit.cyclic_factors(A, B, k_c0, k_ce)
            continue
        b = planner_jit.cyclic_factors(A, B, k_c0, k_ce)
        assert a.lambda_q == b.lambda_q
        assert all(getattr(a, f).tobytes() == getattr(b, f).tobytes() for f in ("v_q", "c_cyc", "c_tgt", "gq"))
    # eqs. (10-19) after eq. (9)'s products: cyclic_cost against solve_cyclic + limit_support + _residual,
    # one candidate and stacked, both models, the wheel turning and braking, flights
    from mode_planner_node.planner import PlannerContext, _Problem
    checked = 0
    for ctx in (PlannerContext.build(),                                   # pitch wheel only (default)
                PlannerContext.build({"flywheel_axes": [True, True], "flywheel_roll_return_hz": None})):
      cfg_g, m = float(ctx.cfg["g_mps2"]), ctx.mass_kg
      for inp in _pushed_inputs():
        for mode in ("walk", "run", "hop"):
            pb = _Problem(inp, mode, ctx)
            base = pb.base_steps
            cands = [with_poses(base, {1: base[1].pose + d, 2: base[2].pose - d}, {}, ctx.cfg)
                     for d in (np.zeros(2), [0.03, -0.01], [-0.04, 0.05])]
            for approx in (False, True):
                tm = pb._timing(cands[0][:4], approx)
                sk = planner_jit.timeline_skeleton(cands[0][:4], ctx.limits, inp.t_now, inp.z, inp.z_dot, ctx.cfg)
                p, lo, hi = planner_jit.timeline_poses_many([c[:4] for c in cands], sk, ctx.cfg, ctx.sole_box,
                                                            inp.other_pose)
                lo, hi = tm.model_boxes(lo, hi)
                tau_des = tm.zmp_torque * p
                s0, se = np.array([c[2].pose for c in cands]), np.array([c[4].pose for c in cands])
                stacked = planner_jit.cyclic_cost(tm, tau_des, s0, se, ctx.flywheel, pb.dt, inp.theta0, inp.theta_d0,
                                                  lo, hi, m, cfg_g)
                for c in range(len(cands)):
                    sol = solve_cyclic(tm.A, tm.B, inp.x0, tau_des[c], tm.tau_virt, tm.tmpl, tm.k_c0, tm.k_ce, s0[c],
                                       se[c], factors=tm.fac, terms=tm.terms)
                    tau_gr, p_gr = limit_support(sol.tau_req, tm.z_dd, lo[c], hi[c], tm.contact, m, cfg_g)
                    J, tw, th, thd, _ = pb._residual(tm, sol.tau_req, tau_gr, lo[c], hi[c])
                    one = planner_jit.cyclic_cost(tm, tau_des[c], s0[c], se[c], ctx.flywheel, pb.dt, inp.theta0,
                                                  inp.theta_d0, lo[c], hi[c], m, cfg_g)
                    want = [sol.alpha, sol.q_target, sol.q_free, sol.tau_req, tau_gr, p_gr, tw, th, thd]
                    got1 = [one[1].alpha, one[1].q_target, one[1].q_free, one[1].tau_req] + list(one[2:])
                    gotC = [stacked[1].alpha[c], stacked[1].q_target[c], stacked[1].q_free[c],
                            stacked[1].tau_req[c]] + [x[c] for x in stacked[2:]]
                    assert float(one[0][0]).hex() == float(stacked[0][c]).hex() == J.hex(), (mode, approx, c)
                    assert [x.tobytes() for x in want] == [x.tobytes() for x in got1] == [x.tobytes() for x in gotC]
                    checked += 1
    assert checked == 2 * 5 * 3 * 2 * 3


def test_fast_cycle_parts_of_issue9p_equal_their_references():
    """The parts the fast cycle gained in issue 9 part P give their references' numbers bit for bit:
    planner_jit.pairwise_sum is np.sum (signed zeros, every split length), planner_jit.timing_terms is
    template_torque / zmp_torque_factor / m (g + z_dd) / the flight mask / the held virtual torque,
    modes.with_durations is with_poses with durations alone, _Problem._J_kernels is cost_and_parts'
    cost (both models, every mode, pushed cycles; where Numba compiles, the only case the planner
    calls it), and the constant pendulums kept across cycles
    (PlannerContext.pendulum_cache, also when its bound empties it every cycle) change no result."""
    from mode_planner_node import planner_jit
    from mode_planner_node.cyclic_gait import zmp_torque_factor
    from mode_planner_node.modes import with_durations, with_poses
    from mode_planner_node.planner import PlannerContext, _Problem, evaluate_mode
    rng = np.random.default_rng(29)
    for n in list(range(0, 300)) + [int(k) for k in rng.integers(300, 3000, 60)]:
        x = rng.normal(size=n) * 10.0 ** rng.integers(-6, 4, size=n)
        for v in (x, x * x, np.where(rng.random(n) < 0.5, -0.0, x * x), -np.zeros(n)):
            assert planner_jit.pairwise_sum(v, 0, n).hex() == np.sum(v).hex(), n
    for _ in range(300):
        n = int(rng.integers(1, 120))
        contact = rng.integers(0, 3, n)
        z_dd = np.where(contact == 0, -G, rng.normal(0, 3, n))
        k_c0, n_virt, w = int(rng.integers(0, n + 1)), int(rng.integers(0, 6)), float(rng.choice([0.0, 0.3, 1.0]))
        tv_vec = rng.normal(0, 1, 2) * rng.integers(0, 2)
        tmpl, zfac, f, air, tv = planner_jit.timing_terms(contact, z_dd, M, G, k_c0, w, n_virt, tv_vec)
        tv_ref = np.zeros((n, 2))
        tv_ref[:min(n_virt, k_c0)] = tv_vec
        want = [template_torque(contact, z_dd, M, G, k_c0, w), zmp_torque_factor(M, G, z_dd), M * (G + z_dd),
                contact == 0, tv_ref]
        assert [a.tobytes() for a in want] == [b.tobytes() for b in (tmpl, zfac, f, air, tv)]
        assert [a.dtype for a in want] == [b.dtype for b in (tmpl, zfac, f, air, tv)]
    ctx = PlannerContext.build()
    lim = {name: mode_limits(ctx.cfg, name) for name in ("walk", "run", "hop")}
    checked = 0
    for inp in _pushed_inputs():
        for mode in ("walk", "run", "hop"):
            pb = _Problem(inp, mode, ctx)
            base = [Step(s.side, s.pose * np.array([-0.0, 1.0]) if i == 2 else s.pose, s.t_start, s.T, s.mode,
                         s.zmp_from, s.ds_ratio) for i, s in enumerate(pb.base_steps)]      # a -0.0 pose too
            template = with_poses(base, {}, {}, ctx.cfg)
            for _ in range(4):
                d = {i: float(rng.uniform(lim[mode].step_T_min_s, lim[mode].step_T_max_s))
                     for i in rng.choice(2, int(rng.integers(1, 3)), replace=False)}
                a, b = with_durations(template, d), with_poses(base, {}, d, ctx.cfg)
                assert [(s.side, s.pose.tobytes(), s.t_start.hex(), float(s.T).hex(), s.mode, s.zmp_from.tobytes(),
                         s.ds_ratio) for s in a] == \
                       [(s.side, s.pose.tobytes(), s.t_start.hex(), float(s.T).hex(), s.mode, s.zmp_from.tobytes(),
                         s.ds_ratio) for s in b]
                for approx in ((False, True) if pb._jit else ()):     # (NAO_JIT=0: the planner never calls it)
                    for steps in (a, with_poses(a, {1: a[1].pose + rng.normal(0, 0.02, 2)}, {}, ctx.cfg)):
                        try:
                            want = pb.cost_and_parts(steps, approx)[0]
                        except (ValueError, np.linalg.LinAlgError):
                            with pytest.raises((ValueError, np.linalg.LinAlgError)):
                                pb._J_kernels(steps, approx)
                            continue
                        assert pb._J_kernels(steps, approx).hex() == float(want).hex(), (mode, approx)
                        checked += 1
    assert checked > 100 or not planner_jit.ENABLED
    # the cross-cycle pendulums: a context that planned other cycles first, and one whose bound
    # empties the cache all the time, plan every cycle as a fresh context does
    warm, tiny = PlannerContext.build(), PlannerContext.build({"pendulum_cache_entries": 1})
    for inp in _pushed_inputs()[::-1]:
        for mode in ("walk", "run", "hop"):
            evaluate_mode(inp, mode, warm)
    assert len(warm.pendulum_cache) > 1
    for inp in _pushed_inputs():
        for mode in ("walk", "run", "hop"):
            fresh = evaluate_mode(inp, mode, PlannerContext.build())
            assert _bits(evaluate_mode(inp, mode, warm)) == _bits(fresh) == _bits(evaluate_mode(inp, mode, tiny)), mode
    assert len(tiny.pendulum_cache) == 1
