"""Walk2014 core (Hengst 2014): pressure filter, FSR logic control (cell-weighted CoP, weight-has-shifted
gate, 5 ms stream), no imposed sway, step-period rules, plans."""
import math

import numpy as np
import pytest

from nao_gait_nodes.gaits.gait_api import RobotState
from nao_gait_nodes.gaits.lipm3d import com_swing_offset, load_config, pendulum_constant, smooth_step
from nao_gait_nodes.gaits.walk2014 import (FirstOrderFilter, FsrSwitchLogic, W14Phase, Walk2014Gait,
                                     fsr_cell_lateral_m, sway_amplitude)
from nao_sim_bridge.contract import FSR_CELLS
from nao_sim_bridge.model.build_model import load_params

CFG = load_config("walk2014")
L0 = np.array([0.0, 0.05, 0.0, 0.0])
R0 = np.array([0.0, -0.05, 0.0, 0.0])
W = 5.3 * 9.81   # robot weight [N]


def _fsr(left_fraction, total=W):
    """8 cells (FSR_CELLS order: 4 left, 4 right) with the weight split between the feet."""
    return np.r_[np.full(4, left_fraction * total / 4), np.full(4, (1 - left_fraction) * total / 4)]


def _state(t=0.0, fsr=None, gyro=None):
    z = np.zeros
    return RobotState(t, z(26), z(26), z(8) if fsr is None else fsr, z(3) if gyro is None else gyro, z(3), z(3))


@pytest.mark.parametrize("method", ["exact", "tustin"])
def test_pressure_filter_step_response_and_dc_gain(method):
    wc, dt = 25.0, 0.002
    f = FirstOrderFilter(wc, dt, method)
    n = 2000
    y = np.array([f.update(1.0) for _ in range(n)])
    t = dt * np.arange(1, n + 1)
    if method == "exact":     # ZOH is exact for a step input: samples of 1 - e^{-ω_c t}
        expected, tol = 1.0 - np.exp(-wc * t), 1e-12
    else:                     # Tustin averages u[k], u[k-1]: the response lags half a sample
        expected, tol = 1.0 - np.exp(-wc * (t - dt / 2)), 1e-3
    assert np.abs(y - expected).max() < tol
    assert y[-1] == pytest.approx(1.0, abs=1e-9)   # DC gain 1
    # a constant input of any size passes unchanged
    f.reset(0.0)
    for _ in range(n):
        out = f.update(37.0)
    assert out == pytest.approx(37.0, rel=1e-9)


def test_pressure_filter_attenuates_above_cutoff():
    wc, dt = 25.0, 0.001
    f = FirstOrderFilter(wc, dt)
    w = 10 * wc
    t = dt * np.arange(5000)
    y = np.array([f.update(math.sin(w * ti)) for ti in t])
    amp = np.abs(y[2500:]).max()
    assert amp == pytest.approx(1 / math.sqrt(1 + 100), rel=0.05)   # |G(j10ω_c)|


def test_filter_bad_input():
    with pytest.raises(ValueError):
        FirstOrderFilter(0.0, 0.01)
    with pytest.raises(ValueError):
        FirstOrderFilter(10.0, 0.01, "euler")


def _run_logic(fractions, swing_side, T=0.25, dt=0.02):
    logic = FsrSwitchLogic(CFG)
    logic.reset(_fsr(0.5))
    for k, frac in enumerate(fractions):
        t = (k + 1) * dt
        if logic.update(t, T, _fsr(frac), swing_side, dt):
            return t
    return None


def test_fsr_logic_switches_when_weight_moves_to_swing_foot():
    T, dt = 0.25, 0.02
    n = int(1.4 * T / dt)
    # left swing (+1): weight on the right until 0.2 s, then on the left
    fr = [0.1 if (k + 1) * dt < 0.2 else 0.9 for k in range(n)]
    t = _run_logic(fr, +1, T, dt)
    assert t is not None and 0.2 < t < 0.26
    # the same for a right swing
    t = _run_logic([1 - f for f in fr], -1, T, dt)
    assert t is not None and 0.2 < t < 0.26


def test_fsr_logic_waits_for_minimum_phase_fraction():
    T, dt = 0.25, 0.02
    # the weight moves over early (0.06 s): no switch before T/2
    fr = [0.1 if (k + 1) * dt < 0.06 else 0.9 for k in range(15)]
    t = _run_logic(fr, +1, T, dt)
    assert t is not None and t > CFG["switch_min_fraction"] * T


def test_fsr_logic_ignores_noise_below_threshold_and_times_out():
    T, dt = 0.25, 0.02
    rng = np.random.default_rng(3)
    # the weight stays near the middle: CoP noise smaller than the dead-band
    y = fsr_cell_lateral_m(CFG["foot_spacing_m"])
    half_band = CFG["cop_deadband_m"] / (y[:4].mean() - y[4:].mean())   # ZMPL = (2 frac - 1) (ȳ_L - ȳ_R) / 2
    fr = list(0.5 + 0.5 * half_band * rng.uniform(-0.9, 0.9, 40))
    t = _run_logic(fr, +1, T, dt)
    assert t is not None and t > CFG["switch_timeout_fraction"] * T    # only the timeout switches
    # in the air (no force): no FSR switch either
    logic = FsrSwitchLogic(CFG)
    assert not any(logic.update(k * dt, T, np.zeros(8), +1, dt) for k in range(1, 18))


def test_fsr_logic_rejects_bad_input():
    logic = FsrSwitchLogic(CFG)
    with pytest.raises(ValueError):
        logic.update(0.1, 0.25, np.zeros(5), 1)
    with pytest.raises(ValueError):
        logic.update(0.1, 0.25, np.zeros(8), 0)


def test_cell_lateral_positions_come_from_the_model():
    p = load_params()
    y = fsr_cell_lateral_m(0.1)
    for i, c in enumerate(FSR_CELLS):
        assert y[i] == pytest.approx(p["fsr"][c][1] + (0.05 if i < 4 else -0.05), abs=1e-12)


def test_cop_is_weighted_by_the_cells_lateral_positions():
    logic = FsrSwitchLogic(CFG)
    y = fsr_cell_lateral_m(CFG["foot_spacing_m"])
    rng = np.random.default_rng(5)
    for _ in range(5):
        f = rng.uniform(0, 20, 8)
        assert logic.cop_lateral(f) == pytest.approx(float(f @ y / f.sum()), abs=1e-12)
    # the left foot's outer cells (y = +29.9 mm) against its inner ones (-23.1 / -19.1 mm): the
    # same foot total, different CoP — a per-foot total could not tell them apart
    outer = np.r_[10, 0, 10, 0, np.zeros(4)]
    inner = np.r_[0, 10, 0, 10, np.zeros(4)]
    assert logic.cop_lateral(outer) == pytest.approx(0.05 + 0.0299, abs=1e-9)
    assert logic.cop_lateral(inner) == pytest.approx(0.05 - (0.0231 + 0.0191) / 2, abs=1e-9)
    assert logic.cop_lateral(np.zeros(8)) == 0.0                  # below min_total_force_n: in the air


def test_weight_has_shifted_gate_needs_a_crossing():
    T, dt = 0.25, 0.005
    # the weight is on the swing side from the start of the step and never was on the support:
    # no crossing, so only the timeout switches
    logic = FsrSwitchLogic(CFG)
    logic.reset(_fsr(0.9))
    ts = [k * dt for k in range(1, 200) if logic.update(k * dt, T, _fsr(0.9), +1, dt)]
    assert ts and ts[0] > CFG["switch_timeout_fraction"] * T and not logic.weight_has_shifted
    # on the support first, then over to the swing foot at 0.2 s: the gate latches, switch at once
    fr = [0.1 if (k + 1) * dt < 0.2 else 0.9 for k in range(200)]
    t = _run_logic(fr, +1, T, dt)
    # filter lag of G(s): the filtered share passes 0.5 + dead-band after -ln(1 - 0.5575)/ω_c = 33 ms
    assert 0.2 + 0.025 < t < 0.2 + 0.04
    # crossing before T/2 latches the gate; the switch waits for T/2
    logic = FsrSwitchLogic(CFG)
    logic.reset(_fsr(0.1))
    for k in range(1, 200):
        frac = 0.1 if k * dt < 0.05 else 0.9
        if logic.update(k * dt, T, _fsr(frac), +1, dt):
            break
    assert logic.weight_has_shifted
    assert k * dt == pytest.approx(CFG["switch_min_fraction"] * T + dt, abs=dt + 1e-9)


def test_switch_is_decided_on_the_5ms_stream():
    """With the 5 ms history the support changes at the 5 ms sample where the filtered CoP has
    crossed (between two plans); without it the gait can switch only at plan times."""
    def run(with_history):
        g = Walk2014Gait()
        g.reset(_state(0.0, _fsr(0.5)), L0, R0)
        g.set_command(0.1, 0.0, 0.0)
        g.plan(0.0, _state(0.0, _fsr(0.5)))
        t0 = g.phase.t0
        side = g.phase.side
        t_cross = t0 + 0.8 * g.phase.T + 0.0075          # weight crosses between 5 ms samples
        frac = lambda t: (0.9 if t < t_cross else 0.1) if side > 0 else (0.1 if t < t_cross else 0.9)
        for i in range(1, 40):
            t = i * 0.02
            hist = np.array([np.r_[tk, _fsr(frac(tk))] for tk in t - np.array([0.015, 0.01, 0.005, 0.0])])
            st = _state(t, hist[-1, 1:])
            st.fsr_history = hist if with_history else None
            g.plan(t, st)
            if g.switch_times:
                return g.switch_times[0], t_cross
        return None, t_cross
    t5, t_cross = run(True)
    t20, _ = run(False)
    assert t5 is not None and t20 is not None
    assert t_cross + 0.025 < t5 < t_cross + 0.04                  # G(s) lag, as above
    assert abs(t5 / 0.005 - round(t5 / 0.005)) < 1e-6           # on the 5 ms grid
    assert abs(t20 / 0.02 - round(t20 / 0.02)) < 1e-6            # plan rate: on the 20 ms grid
    assert abs(t5 / 0.02 - round(t5 / 0.02)) > 1e-3              # between two plans
    with pytest.raises(ValueError):                              # history after the plan time
        g = Walk2014Gait()
        g.reset(_state(), L0, R0)
        st = _state(0.0, _fsr(0.5))
        st.fsr_history = np.array([np.r_[0.01, _fsr(0.5)]])
        g.plan(0.0, st)


def test_step_period_rules():
    g = Walk2014Gait()
    assert g.period(0.0) == pytest.approx(CFG["step_duration_s"])
    vmax = CFG["period_left_max_mps"]                            # rUNSWift's MAX_LEFT (0.2 m/s)
    assert g.period(vmax) == pytest.approx(CFG["step_duration_s"] + CFG["period_left_gain_s"])
    assert g.period(0.1043) == pytest.approx(CFG["step_duration_s"] + CFG["period_left_gain_s"] * 0.1043 / 0.2)
    g2 = Walk2014Gait({"max_step_period_s": 0.3, "min_step_period_s": 0.25})
    assert g2.period(vmax) == pytest.approx(0.3)                 # clipped to the maximum
    assert g2.period(0.0) == pytest.approx(0.25)                 # and to the minimum
    with pytest.raises(ValueError):
        Walk2014Gait({"min_step_period_s": 0.6, "max_step_period_s": 0.5})


def test_sway_amplitude_follows_pendulum():
    k = pendulum_constant(CFG["g_mps2"], CFG["com_height_m"])
    Ts = np.linspace(0.1, 0.6, 11)
    A = sway_amplitude(Ts)
    assert np.all(np.diff(A) > 0)                                  # monotone in T
    np.testing.assert_allclose(A, com_swing_offset(Ts, CFG["sway_origin_distance_m"], k))
    # long steps approach D/2, short ones vanish like (k T)^2 D / 16
    assert sway_amplitude(50.0) == pytest.approx(CFG["sway_origin_distance_m"] / 2, rel=1e-6)
    small = 0.01
    assert sway_amplitude(small) == pytest.approx(CFG["sway_origin_distance_m"] * (k * small) ** 2 / 16, rel=1e-3)


def _walk(cmd, seconds, weight_follows_plan=True, dt=0.02, cfg=None, cross_phi=0.95):
    """Feed FSR readings that follow the planned support (weight on the support foot); the
    weight crosses to the swing foot at cross_phi · T of each step."""
    g = Walk2014Gait(cfg)
    g.reset(_state(0.0, _fsr(0.5)), L0, R0)
    g.set_command(*cmd)
    plans = []
    frac = 0.5
    for i in range(int(seconds / dt)):
        t = i * dt
        p = g.plan(t, _state(t, _fsr(frac)))
        plans.append(p)
        if weight_follows_plan and g.phase is not None:
            # the weight is on the support; it crosses at the end of the step
            phi = (t + dt - g.phase.t0) / g.phase.T
            on_support = 0.9 if phi < cross_phi else 0.1
            frac = on_support if g.phase.side > 0 else 1 - on_support
    return g, plans


def test_walk_switches_on_fsr_events_at_step_period():
    g, plans = _walk((0.2, 0.0, 0.0), 4.0)
    d = np.diff(g.switch_times[2:])
    T = CFG["step_duration_s"]
    assert len(d) > 8
    assert np.all(np.abs(d - T) <= 0.021)          # the FSR event, not the timeout
    p = plans[-1]
    v = (plans[-1].com[0, 0] - plans[100].com[0, 0]) / (plans[-1].t_s[0] - plans[100].t_s[0])
    assert v == pytest.approx(0.2, rel=0.1)


def test_walk_without_fsr_times_out():
    g = Walk2014Gait()
    g.reset(_state(), L0, R0)
    g.set_command(0.2, 0, 0)
    for i in range(100):
        g.plan(i * 0.02, _state(i * 0.02))         # FSR all zero: the robot "in the air"
    d = np.diff(g.switch_times)
    assert np.all(d >= CFG["switch_timeout_fraction"] * CFG["step_duration_s"] - 1e-9)


def test_plan_is_continuous_and_imposes_no_sway():
    g, plans = _walk((0.2, 0.0, 0.0), 3.0)
    p = plans[-1]
    assert np.abs(np.diff(p.com[:, :2], axis=0)).max() < 0.01
    assert np.abs(np.diff(p.l_sole[:, :2], axis=0)).max() < 0.02
    # walking straight ahead, the planned body stays on the midline between the feet' lines: the
    # lateral sway must come from lifting the feet, not from the plan
    com_y = np.array([q.com[0, 1] for q in plans[60:]])
    assert np.abs(com_y).max() < 1e-9
    assert np.abs(p.com[:, 1]).max() < 1e-9
    # the pendulum figure is far from zero: the test would see an imposed sway of that size
    assert float(sway_amplitude(CFG["step_duration_s"])) > 0.002


def test_gyro_feedback_offsets_support_ankle():
    g = Walk2014Gait()
    g.reset(_state(), L0, R0)
    g.set_command(0.1, 0, 0)
    gyro = np.array([0.2, -0.4, 0.0])
    for i in range(40):
        p = g.plan(i * 0.02, _state(i * 0.02, _fsr(0.5), gyro))
    # the filter has settled: offset = k * gyro
    assert p.ankle_offset[0, 0] == pytest.approx(CFG["k_ankle_pitch"] * gyro[1], rel=1e-3)
    assert p.ankle_offset[0, 1] == pytest.approx(CFG["k_ankle_roll"] * gyro[0], rel=1e-3)
    assert p.ankle_offset.shape == (len(p.t_s), 2)


def test_gyro_feedback_sign_and_backward_factor():
    """Issue 8 part K: gyro y > 0 is the torso pitching forward (nose down, torso frame x forward,
    z up) and +AnklePitch is toe down. With rUNSWift's / B-Human's positive gain a forward pitch
    rate gives a toe-down offset (the CoP moves forward under the falling body: damping), a
    backward one toe up; the default's negative gain does the opposite (kept, config/walk2014.yaml)."""
    g = Walk2014Gait({"k_ankle_pitch": 0.02})
    forward = g.ankle_feedback(np.array([0.0, 0.5]))
    backward = g.ankle_feedback(np.array([0.0, -0.5]))
    assert forward[0] == pytest.approx(0.01) and backward[0] == pytest.approx(-0.01)
    default = Walk2014Gait().ankle_feedback(np.array([0.0, 0.5]))
    assert default[0] == pytest.approx(CFG["k_ankle_pitch"] * 0.5)
    # B-Human's separate backward factor; null (the default) = the same gain both ways
    assert CFG["k_ankle_pitch_backward"] is None
    g2 = Walk2014Gait({"k_ankle_pitch": 0.02, "k_ankle_pitch_backward": 0.05})
    assert g2.ankle_feedback(np.array([0.0, -0.5]))[0] == pytest.approx(-0.025)
    assert g2.ankle_feedback(np.array([0.0, 0.5]))[0] == pytest.approx(0.01)
    assert g2.ankle_feedback(np.array([0.3, 0.0]))[1] == pytest.approx(CFG["k_ankle_roll"] * 0.3)
    # the clamp
    lim = CFG["max_ankle_offset_rad"]
    assert g.ankle_feedback(np.array([100.0, 100.0])) == pytest.approx([lim, lim])
    for bad in ({"k_ankle_pitch_backward": "x"}, {"k_ankle_pitch": None}, {"k_ankle_roll": float("nan")}):
        with pytest.raises(ValueError):
            Walk2014Gait(bad)


def test_sideward_walk_and_bad_input():
    g, plans = _walk((0.0, 0.1, 0.0), 4.0)
    assert plans[-1].com[0, 1] - plans[50].com[0, 1] > 0.15
    assert np.all(plans[-1].l_sole[:, 1] - plans[-1].r_sole[:, 1] > 0.08)
    with pytest.raises(ValueError):
        Walk2014Gait({"bogus": 1})
    with pytest.raises(ValueError):
        Walk2014Gait().plan(0.0, _state())
    with pytest.raises(ValueError):
        g.set_command(0.1, float("inf"), 0.0)


@pytest.mark.parametrize("profile, ramp, peak_over_mean", [("quintic", 0.25, 1.875),
                                                           ("smooth_trapezoid", 0.25, 1.0 / 0.75),
                                                           ("smooth_trapezoid", 0.3, 1.0 / 0.7)])
def test_swing_forward_profile_peak_speed(profile, ramp, peak_over_mean):
    """The swing sole's forward travel relative to the body: peak speed over the mean is the
    profile's (quintic 1.875, smooth trapezoid 1/(1 - ramp)); start and end speeds are zero; the
    sideward travel keeps the quintic whatever the forward profile."""
    T, d = 0.23, 0.075
    ph = W14Phase(side=1, t0=0.0, T=T, support=np.array([0.0, 0.05, 0.0, 0.0]),
                  swing0=np.array([-d / 2, -0.05, 0.0, 0.0]), rel_s0=np.array([d / 2, 0.05]),
                  rel_w0=np.array([-d / 2, -0.05]), rel_s1=np.array([-d / 2, 0.05]),
                  rel_w1=np.array([d / 2, -0.07]), yaw1=0.0, lift_m=0.0, z_ground=0.0, com_offset_x=0.0,
                  swing_profile=profile, swing_ramp=ramp)
    t = np.linspace(0.0, T, 2301)
    rel = ph.swing(t)[:, :2] - ph.base(t)
    v = np.gradient(rel[:, 0], t)
    assert v.max() / (d / T) == pytest.approx(peak_over_mean, rel=2e-3)
    assert abs(v[0]) < 1e-3 * d / T and abs(v[-1]) < 1e-3 * d / T
    assert rel[-1] == pytest.approx([d / 2, -0.07], abs=1e-9)
    mid = np.searchsorted(t, 0.3 * T)
    assert (rel[mid, 1] + 0.05) / -0.02 == pytest.approx(smooth_step(0.3), abs=1e-3)


def test_swing_forward_profile_bad_config():
    with pytest.raises(ValueError, match="swing_forward_profile"):
        Walk2014Gait({"swing_forward_profile": "parabolic"})
    with pytest.raises(ValueError, match="swing_forward_ramp_fraction"):
        Walk2014Gait({"swing_forward_ramp_fraction": 0.6})


def _planned_speed(g, plans, axis, t_from=1.5):
    """Planned body speed along axis [m/s] from t_from to the end (the first plan sample of each plan)."""
    t = np.array([p.t_s[0] for p in plans])
    c = np.array([p.com[0, axis] for p in plans])
    i = int(np.searchsorted(t, t_from))
    return (c[-1] - c[i]) / (t[-1] - t[i])


def test_lateral_stride_over_the_measured_period():
    """The weight crosses late (1.3 T): with rUNSWift's stride vy·2T the body walks only about
    T / period of the command sideward; lateral_stride_period: measured strides over the running
    mean of the FSR periods and walks the command. Both with body_spans_measured_period off (it
    strides sideward over the measured period too, and is the default since issue 8 part V)."""
    cmd = (0.0, 0.1, 0.0)
    off = {"body_spans_measured_period": False}
    g_nom, p_nom = _walk(cmd, 5.0, cross_phi=1.3, cfg=off)
    g_mea, p_mea = _walk(cmd, 5.0, cross_phi=1.3, cfg=dict(off, lateral_stride_period="measured"))
    g_def, p_def = _walk(cmd, 5.0, cross_phi=1.3)      # the default strides sideward over it too
    assert _planned_speed(g_def, p_def, 1) == pytest.approx(cmd[1], rel=0.1)
    period = float(np.median(np.diff(g_mea.switch_times[3:])))
    T = g_mea.period(cmd[1])
    assert period > 1.25 * T                       # the steps really are late
    assert np.median(np.diff(g_nom.switch_times[3:])) == pytest.approx(period, abs=0.021)
    v_nom, v_mea = _planned_speed(g_nom, p_nom, 1), _planned_speed(g_mea, p_mea, 1)
    assert v_nom == pytest.approx(cmd[1] * T / period, rel=0.1)
    assert v_mea == pytest.approx(cmd[1], rel=0.1)
    with pytest.raises(ValueError):
        Walk2014Gait({"lateral_stride_period": "clock"})


def test_body_spans_the_measured_period():
    """body_spans_measured_period: the body's forward profile is linear over the measured period,
    so the planned body moves at the command through the late part of the step; the swing sole
    still lands at T, where the body will have it d/2 ahead at the end of the profile."""
    cmd = (0.25, 0.0, 0.0)
    g, plans = _walk(cmd, 5.0, cross_phi=1.3, cfg={"body_spans_measured_period": True,
                                                   "late_switch_overrun_fraction": 0.0})
    ph = g.phase
    assert ph.T_body is not None and ph.T_body > 1.2 * ph.T
    assert _planned_speed(g, plans, 0) == pytest.approx(cmd[0], rel=0.1)
    t = ph.t0 + np.array([0.3, 0.6, 0.9]) * ph.T_body
    v = np.diff(ph.base(t)[:, 0]) / np.diff(t)     # constant body speed, past T too
    assert v == pytest.approx(cmd[0] * np.ones(2), rel=0.05)
    d = cmd[0] * ph.T_body
    ahead = ph.swing(ph.t0 + ph.T)[0] - ph.base(ph.t0 + ph.T_body)[0]
    assert ahead == pytest.approx(0.5 * d, abs=1e-3)
