"""The figures of the Section VI experiments: flight (DESIGN §7), impulse units, push timing."""
import math

import numpy as np
import pytest

from nao_gait_nodes.evaluation import metrics


def test_flight_phases_needs_both_feet_below_5_percent_for_20_ms():
    m = 5.36
    lim = 0.05 * m * 9.81
    t = np.arange(0, 0.2, 0.005)
    f = np.full((len(t), 2), 20.0)
    f[10:15] = [lim * 0.5, lim * 0.9]          # 5 samples = 20 ms (t 0.05 .. 0.07): a flight
    f[20:23] = [0.0, 0.0]                      # 15 ms: too short
    f[30:36] = [0.0, lim * 1.1]                # one foot still loaded: not a flight
    ph = metrics.flight_phases(t, f, m)
    assert ph == [(pytest.approx(0.05), pytest.approx(0.075))]


def test_impulse_figures():
    fig = metrics.impulse_figures(28.0, 48.0, 0.8)
    assert fig["impulse_Ns_per_kg"] == pytest.approx(28 / 48)
    assert fig["dv_per_sqrt_gz0"] == pytest.approx(28 / 48 / math.sqrt(9.81 * 0.8))


def test_push_times_follow_the_nominal_step_timeline():
    from mode_planner_node.config import load_config
    from mode_planner_node.experiments import push_times
    cfg = load_config()
    t = push_times(cfg)
    t1 = cfg["start_delay_s"] + cfg["first_step_duration_s"]
    T = cfg["step_duration_s"]
    assert t["forward_on_spot"] + metrics.PUSH_DURATION_S == pytest.approx(t1 + 3 * T)   # ends with step 4
    s5 = t1 + 3 * T                                     # step 5: right support
    assert s5 + cfg["double_support_ratio"] * T <= t["lateral_early"] < t["lateral_late"]
    assert t["lateral_late"] + metrics.PUSH_DURATION_S <= s5 + T


def test_mode_switch_count():
    from mode_planner_node.experiments import mode_switches
    sw = mode_switches([{"selected": s} for s in ["walk", "run", "hop", "run", "walk"]])
    assert sw == {"mode_changes": 4, "run_hop_switches": 2, "cycles_per_mode": {"hop": 1, "run": 2, "walk": 2}}


def test_timing_modification_survives_a_lateral_push_footsteps_only_does_not():
    """Issue 9: (b) footsteps + timing beats (a) footsteps only. A 2.5 N s lateral torso push at the
    nominal lateral_late time (1.99 s) while walking 5 cm/s: (a) falls, (b) does not within the 3 s
    window (batch runs, the experiments' run_one). The nominal time is late in (a)'s right single
    support, but (b) shortened its first step unpushed, so there it is early in the next, left single
    support (issue 9 part E; the experiments now push in each variant's own phase, next test)."""
    from mode_planner_node import experiments as E
    from mode_planner_node.config import load_config
    scen = "lateral_late"
    t_push = E.push_times(load_config())[scen]
    out = {}
    for var in ("a", "b"):
        r = E.run_one({"scenario": scen, "variant": var, "impulse_Ns": 2.5, "axis": E.SCENARIOS[scen]["axis"],
                       "command": E.SCENARIOS[scen]["command"], "push_t_s": t_push,
                       "duration_s": t_push + metrics.PUSH_DURATION_S + metrics.SURVIVE_WINDOW_S + 0.05})
        out[var] = r
    assert out["a"]["fallen"] is not None and out["a"]["fallen"] > t_push
    assert out["b"]["fallen"] is None
    # (b) really modified the timing: some cycle after the push shortened the running step
    T = [h["T0"] for h in out["b"]["history"] if h["t_s"] > t_push]
    assert min(T) < load_config()["step_duration_s"] - 1e-6


def test_step_starts_and_push_times_from_a_run():
    """Issue 9 part E: the push times follow the run's own steps (experiments.step_starts_of:
    a falling step period starts the next step, at the previous start + its last committed T0)."""
    from mode_planner_node import experiments as E
    from mode_planner_node.config import load_config
    cfg = load_config()
    H = [{"t_s": 0.30 + 0.02 * k, "period": min(3, k // 6), "T0": 0.46} for k in range(23)]     # step 1: 0.46 s
    H += [{"t_s": 0.76 + 0.02 * k, "period": min(3, k // 4) if k < 15 else 0, "T0": 0.30} for k in range(16)]
    assert E.step_starts_of(H) == pytest.approx([0.30, 0.76, 1.06])
    starts = [0.30, 0.76, 1.06, 1.36, 1.66, 1.96]
    t = E.push_times(cfg, starts)
    r = cfg["double_support_ratio"]
    assert t == pytest.approx({"forward_on_spot": 1.66 - metrics.PUSH_DURATION_S, "lateral_early": 1.66 + r * 0.3 + 0.01,
                               "lateral_late": 1.96 - metrics.PUSH_DURATION_S - 0.01})
    assert E.push_times(cfg) == pytest.approx(E.push_times(cfg, [0.3, 0.9, 1.2, 1.5, 1.8, 2.1]))
    with pytest.raises(ValueError, match="steps 1-6"):
        E.push_times(cfg, starts[:5])


def test_measured_push_phase_is_the_named_right_single_support_in_every_variant():
    """Issue 9 part E: variant (b) shortens the first, weight-shifting step unpushed (0.6 -> 0.46 s),
    so the nominal lateral_late time falls in its next (left) support; measured_push_time puts both
    lateral pushes into the 5th step's right single support of the variant's own run, late ending
    before the step does (history side -1 = right support)."""
    from mode_planner_node import experiments as E
    from mode_planner_node.config import load_config
    cfg = load_config()
    side_at = lambda H, t: H[int(np.searchsorted([h["t_s"] for h in H], t, side="right")) - 1]["side"]
    nominal = E.push_times(cfg)["lateral_late"]
    t_late, ref = E.measured_push_time("lateral_late", "b", cfg=cfg)
    H = ref["history"]
    starts = E.step_starts_of(H)
    assert starts[1] < cfg["start_delay_s"] + cfg["first_step_duration_s"] - 0.1    # (b)'s first step shortened
    assert side_at(H, nominal) == +1                                                # the nominal time: left support
    t_early = E.push_times(cfg, starts)["lateral_early"]
    for tp in (t_early, t_late):
        assert starts[4] + cfg["double_support_ratio"] * (starts[5] - starts[4]) < tp
        assert tp + metrics.PUSH_DURATION_S < starts[5]
        assert side_at(H, tp) == -1 and side_at(H, tp + metrics.PUSH_DURATION_S) == -1


def test_jump_gate_keeps_mode_switching_where_walking_survives():
    """Issue 9 part B: a 2.0 N s forward push while stepping on the spot (Section VI-B). Walking
    alone ((b)) survives it; with the paper's plain ranking (c) switched to run/hop after the push
    and fell. With the jump gate (jump_min_walk_cost, default) the walking plan's cost stays below
    the threshold, (c) keeps walking and survives; without it (null) it selects a jumping mode and
    falls (measured: at 2.91 s, the push at 1.70 s)."""
    from mode_planner_node import experiments as E
    from mode_planner_node.config import load_config
    scen = "forward_on_spot"
    t_push = E.push_times(load_config())[scen]
    out = {}
    for name, ov in (("gate", {}), ("plain", {"jump_min_walk_cost": None})):
        out[name] = E.run_one({"scenario": scen, "variant": "c", "impulse_Ns": 2.0, "axis": E.SCENARIOS[scen]["axis"],
                               "command": E.SCENARIOS[scen]["command"], "push_t_s": t_push, "overrides": ov,
                               "duration_s": t_push + metrics.PUSH_DURATION_S + metrics.SURVIVE_WINDOW_S + 0.05})
    plain = out["plain"]["history"]
    assert any(h["selected"] in ("run", "hop") for h in plain) and out["plain"]["fallen"] is not None
    gate = out["gate"]["history"]
    assert out["gate"]["fallen"] is None
    assert all(h["selected"] == "walk" for h in gate)
    assert max(h["e_walk"] for h in gate) < load_config()["jump_min_walk_cost"]
    assert all(h["allowed"] == ["walk"] for h in gate)
    # the gate, not the costs, kept walking: some cycle ranked a jumping mode cheaper than walking
    assert any(min(h["e_run"], h["e_hop"]) < h["e_walk"] for h in gate)


def test_walk_cost_peaks_of_a_sweep():
    from mode_planner_node.experiments import walk_cost_peaks
    run = lambda e, fell=None: {"history": [{"e_walk": v} for v in e], "fallen": fell}
    sw = {"impulse_Ns": 2.0, "example": run([0.0, 0.2, 0.1]), "first_fall": run([0.0, 5.0], fell=2.3)}
    assert walk_cost_peaks(sw) == {"e_walk_max_survived": 0.2, "e_walk_max_first_fall": 5.0, "first_fall_t_s": 2.3}
    none = {"impulse_Ns": 0.0, "example": run([1.0], fell=1.9), "first_fall": run([1.0], fell=1.9)}
    assert walk_cost_peaks(none)["e_walk_max_survived"] is None      # nothing survived


def test_push_trace_rejects_bad_input(capsys):
    from mode_planner_node import push_trace
    assert push_trace.main(["--impulse", "0"]) == 2
    assert "--impulse must be > 0" in capsys.readouterr().err
    assert push_trace.main(["--set", "no_equals_sign"]) == 2
    assert "expects KEY=YAML" in capsys.readouterr().err
    assert push_trace.main(["--set", "not_a_key=1"]) == 2
    assert push_trace.main(["--set", "jump_min_walk_cost=-1"]) == 2
    assert "jump_min_walk_cost must be null or a number >= 0" in capsys.readouterr().err


def test_forward_push_at_the_paper_hip_point_survives_where_the_torso_com_push_falls():
    """Issue 9 part D: the paper pushed ASIMO forward at the hip (Section VI-B); the torso CoM sits
    0.128 m above the NAO's hip pitch axis, so the same push there also pitches the trunk against
    the hip servos. Variant (b), 3.0 N s (measured: hip survives 3.5, torso CoM 2.0 N s): the hip push
    survives, the torso-CoM push falls; both move the CoM by less than J/m (the stance foot's ground
    reaction takes a share), the lower push less."""
    from mode_planner_node import experiments as E
    from mode_planner_node.config import load_config, model_mass_kg
    scen, J = "forward_on_spot", 3.0
    t_push = E.push_times(load_config())[scen]
    out = {"none": E.run_one({"scenario": scen, "variant": "b", "command": E.SCENARIOS[scen]["command"],
                              "duration_s": t_push + metrics.PUSH_DURATION_S + 0.05})}
    for point in ("paper", "torso_com"):
        out[point] = E.run_one({"scenario": scen, "variant": "b", "impulse_Ns": J, "axis": 0, "push_point": point,
                                "command": E.SCENARIOS[scen]["command"], "push_t_s": t_push,
                                "duration_s": t_push + metrics.PUSH_DURATION_S + metrics.SURVIVE_WINDOW_S + 0.05})
    assert out["paper"]["fallen"] is None
    assert out["torso_com"]["fallen"] is not None and out["torso_com"]["fallen"] > t_push
    dv = {k: E.push_com_velocity_change(out[k], out["none"], 0, t_push) for k in ("paper", "torso_com")}
    J_per_m = J / model_mass_kg()
    assert 0.0 < dv["paper"] < dv["torso_com"] < J_per_m, dv
    assert E.push_point_of("forward_on_spot", "paper") == "hip"
    assert E.push_point_of("lateral_late", "paper") == "shoulder"
    assert E.push_point_of("lateral_late", "torso_com") == "torso_com"
    with pytest.raises(ValueError, match="push point"):
        E.push_point_of("lateral_late", "knee")
