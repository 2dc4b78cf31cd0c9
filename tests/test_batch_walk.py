"""Batch walking pipeline: metrics (DESIGN §7), determinism, and the ZMP preview gait walking
the simulated NAO forward and sideward for 20 s without a fall.

The two 20 s walks simulate 40 000 physics steps each (about 15-25 s of wall time each on
this machine class); they print the measured figures (speed, CoM swinging offset, timing).
"""
import math

import numpy as np
import pytest

from nao_gait_nodes.evaluation import metrics
from nao_gait_nodes.gaits.footsteps import load_config

pytest.importorskip("mujoco")


# ---------------------------------------------------------------- metrics on known signals
def test_walking_speed_uses_the_steady_window_and_the_commanded_direction():
    t = np.arange(0, 10, 0.005)
    x = np.where(t < 2.0, 0.0, 0.2 * (t - 2.0))           # starts walking at 2 s
    pos = np.column_stack([x, 0.3 * x, 0 * t + 0.3])
    assert metrics.walking_speed(t, pos, (0.2, 0.0)) == pytest.approx(0.2, rel=1e-3)
    # along the sideward direction only the y displacement counts
    assert metrics.walking_speed(t, pos, (0.0, 0.1)) == pytest.approx(0.06, rel=1e-3)
    with pytest.raises(ValueError):
        metrics.walking_speed(t, pos, (0.0, 0.0))


def test_com_swing_offset_is_half_the_peak_to_peak_per_measured_cycle():
    t = np.arange(0, 10, 0.005)
    T = 0.2                                                 # step duration
    y = 0.0058 * np.sin(np.pi * t / T) + 0.001 * t          # sway + drift
    y[(t > 6.0) & (t < 6.4)] *= 2.0                         # one cycle swings twice as far
    com = np.column_stack([0.1 * t, y, 0 * t])
    sw = metrics.com_swing_per_cycle(t, com, (0.1, 0.0))
    assert sw["cycle_s"] == pytest.approx(0.4, abs=0.005) and sw["realised"]
    assert sw["median_m"] == pytest.approx(0.0058, rel=0.02) and sw["offset_m"] == sw["median_m"]
    assert sw["max_m"] == pytest.approx(2 * 0.0058, rel=0.05)
    assert sw["cycles"] == pytest.approx((10 - 2) / 0.4 - 1, abs=1)
    # the same sway at T = 0.3 s is not the thesis's 0.2 s step: no figure
    sw = metrics.com_swing_per_cycle(t, np.column_stack([0.1 * t, 0.0058 * np.sin(np.pi * t / 0.3), 0 * t]),
                                     (0.1, 0.0))
    assert sw["cycle_s"] == pytest.approx(0.6, abs=0.005) and not sw["realised"] and sw["offset_m"] is None


def test_drift_and_heading():
    t = np.arange(0, 10, 0.01)
    pos = np.column_stack([0.1 * t, -0.002 * t, 0.3 + 0 * t])
    rpy = np.zeros((len(t), 3))
    rpy[:, 2] = np.radians(0.5) * t                         # turns 5 deg over the run
    d = metrics.drift(t, pos, rpy, (0.1, 0.0, 0.0))
    assert d["drift_cm_per_m"] == pytest.approx(2.0, rel=1e-6)
    assert d["perp_m"] == pytest.approx(-0.002 * (9.74 - 0.25), rel=1e-6)     # between the 0.5 s end windows' means
    assert d["heading_change_deg"] == pytest.approx(0.5 * (9.99 - 0.25 - 0.25), rel=1e-2)
    # a commanded turn is not a heading error
    d = metrics.drift(t, pos, rpy, (0.1, 0.0, np.radians(0.5)))
    assert d["drift_cm_per_m"] is None and abs(d["heading_change_deg"]) < 0.1
    # a run shorter than the 2 s steady start has walked too little for a ratio: none, but the
    # displacements are still there (a 1 s run printed 300+ cm/m "over 0.00 m" before)
    short = t < 1.5
    d = metrics.drift(t[short], pos[short], rpy[short], (0.1, 0.0, 0.0))
    assert d["drift_cm_per_m"] is None and d["along_m"] == pytest.approx(0.1 * (1.24 - 0.25), rel=1e-6)
    long_enough = t < 2.05                                   # 0 .. 2.04 s: reaches the steady start
    assert metrics.drift(t[long_enough], pos[long_enough], rpy[long_enough], (0.1, 0.0, 0.0))["drift_cm_per_m"] \
        == pytest.approx(2.0, rel=1e-6)


def test_fall_and_rejection_time():
    t = np.arange(0, 5, 0.01)
    rpy = np.zeros((len(t), 3))
    pos = np.column_stack([0 * t, 0 * t, 0.3 + 0 * t])
    assert metrics.fall_time(t, pos, rpy) is None
    rpy[t > 3.0, 1] = math.radians(50)
    assert metrics.fall_time(t, pos, rpy) == pytest.approx(3.01, abs=0.011)
    pos[t > 2.0, 2] = 0.15
    assert metrics.fall_time(t, pos, rpy) == pytest.approx(2.01, abs=0.011)
    # velocity error decays as 0.3 exp(-(t-1)/0.2) after a push ending at 1 s; a cycle of 0.1 s
    v = np.zeros((len(t), 3))
    v[:, 0] = 0.1 + np.where(t >= 1.0, 0.3 * np.exp(-(t - 1.0) / 0.2), 0.0)
    rpy = np.zeros((len(t), 3))
    tr = metrics.disturbance_rejection_time(t, v, rpy, 0.9, 1.0, 0.1)
    s_star = 0.2 * math.log(0.3 * 0.2 * (math.exp(0.1 / 0.2) - 1) / (0.05 * 0.1))   # mean over [s - W, s]
    assert tr == pytest.approx(s_star, abs=0.011)
    rpy[t > 1.0, 0] = math.radians(1.5)                    # left 1.5 deg more tilted: never rejected
    assert metrics.disturbance_rejection_time(t, v, rpy, 0.9, 1.0, 0.1) is None


def test_survived_impulse_search():
    class Log:
        def __init__(self, fallen):
            self.fallen, self.scenario = fallen, {"push": {"t_s": 1.0}}
    threshold = 2.5
    res = metrics.survived_impulse(lambda J: Log(None if J <= threshold else 1.5),
                                   [0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5], mass_kg=5.0)
    assert res["impulse_Ns"] == 2.5 and res["impulse_Ns_per_kg"] == 0.5
    assert res["tried"][-1] == (3.0, False)
    # a fall long after the 3 s window does not count against the push
    res = metrics.survived_impulse(lambda J: Log(9.0), [1.0, 2.0], mass_kg=5.0)
    assert res["impulse_Ns"] == 2.0


# ---------------------------------------------------------------- the pipeline
def test_bad_scenario():
    from nao_gait_nodes.evaluation.batch import run_scenario
    with pytest.raises(ValueError):
        run_scenario({"command": [0.1, 0.0]})
    with pytest.raises(ValueError):
        run_scenario({"no_such_key": 1})
    with pytest.raises(ValueError):
        run_scenario({"push": {"t_s": 1.0}})


def test_batch_is_deterministic():
    from nao_gait_nodes.evaluation.batch import run_scenario
    sc = {"command": [0.1, 0.0, 0.0], "duration_s": 0.6}
    a = run_scenario(sc)
    b = run_scenario(sc)
    for k in ("com", "torso_pos", "cop", "q_cmd", "zmp_ref"):
        np.testing.assert_array_equal(getattr(a, k), getattr(b, k))


def _walk(cmd, duration=20.0):
    from nao_gait_nodes.evaluation.batch import run_scenario
    log = run_scenario({"command": list(cmd), "duration_s": duration})
    T = load_config("footsteps")["step_duration_s"]
    s = metrics.summary(log, step_duration_s=T)
    print(f"\ncommand {cmd}: {s}")
    return log, s


def test_zmp_preview_walks_forward_20s():
    log, s = _walk((0.1, 0.0, 0.0))
    assert log.fallen is None, f"fell at {log.fallen} s"
    assert log.sim_s >= 19.99
    assert metrics.fall_time(log.t, log.torso_pos, log.torso_rpy) is None
    assert 0.07 <= s["speed_mps"] <= 0.13        # commanded 0.1 m/s
    lateral_drift = abs(log.torso_pos[-1, 1] - log.torso_pos[0, 1])
    assert lateral_drift < 0.3


def test_zmp_preview_walks_sideward_20s():
    log, s = _walk((0.0, 0.05, 0.0))
    assert log.fallen is None, f"fell at {log.fallen} s"
    assert log.sim_s >= 19.99
    assert 0.035 <= s["speed_mps"] <= 0.065      # commanded 0.05 m/s


def test_zmp_preview_walks_the_thesis_forward_speed():
    """Commanded at the thesis's 25.73 cm/s at t = 0 (DS6 servos, smooth-trapezoid swing): no fall
    in 8 s and at least 90 % of the command over the steady window (the quintic swing fell at 4.0 s)."""
    log, s = _walk((0.2573, 0.0, 0.0), duration=8.0)
    assert log.fallen is None, f"fell at {log.fallen} s"
    assert log.sim_s >= 7.99
    assert s["speed_mps"] >= 0.9 * 0.2573
    assert s["drift_cm_per_m"] <= 2.0


def test_push_changes_the_com_velocity_by_impulse_over_mass():
    """A short push at the torso: right after it, the CoM velocity differs from the unpushed
    run by about J / m (momentum balance; the controller has had no time to react)."""
    from nao_gait_nodes.evaluation.batch import run_scenario
    F, dur, t_push = 20.0, 0.02, 0.5
    base = run_scenario({"duration_s": 0.56})
    push = run_scenario({"duration_s": 0.56,
                         "push": {"t_s": t_push, "body": "torso", "force_N": [F, 0.0, 0.0],
                                  "duration_s": dur}})
    import mujoco
    from nao_sim_bridge.model import MODEL_XML
    m = float(np.sum(mujoco.MjModel.from_xml_path(str(MODEL_XML)).body_mass))
    i = np.searchsorted(base.t, t_push + dur + 0.005)
    dv = push.com_vel[i, 0] - base.com_vel[i, 0]
    assert dv == pytest.approx(F * dur / m, rel=0.25)
    np.testing.assert_array_equal(base.com[: np.searchsorted(base.t, t_push) - 1],
                                  push.com[: np.searchsorted(base.t, t_push) - 1])
