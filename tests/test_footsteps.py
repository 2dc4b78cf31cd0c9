"""Footstep planner: alternation, timing, limits, swing trajectory, ZMP reference."""
import numpy as np
import pytest

from nao_gait_nodes.gaits.footsteps import FootstepPlanner, swing_pose, LEFT, RIGHT, load_config

L0 = np.array([0.0, 0.05, 0.0, 0.0])
R0 = np.array([0.0, -0.05, 0.0, 0.0])


def make(cmd=(0.0, 0.0, 0.0), **cfg):
    fp = FootstepPlanner(cfg or None)
    fp.reset(L0, R0, 0.0)
    fp.set_command(*cmd)
    return fp


def test_alternating_timing_and_speed():
    fp = make((0.2, 0.0, 0.0))
    T = fp.T
    steps = fp.steps_until(10.0)
    swings = [s.swing for s in steps]
    assert all(a == -b for a, b in zip(swings, swings[1:]))
    for a, b in zip(steps, steps[1:]):
        assert b.t_start == pytest.approx(a.t_end)
        assert a.t_lift - a.t_start == pytest.approx(fp.r_ds * T)
    # after the acceleration ramp the frame advances vx*T per step
    late = steps[-10:]
    dx = np.diff([s.frame[0] for s in late])
    np.testing.assert_allclose(dx, 0.2 * T, atol=1e-12)
    # feet keep their lateral spacing
    for s in late:
        assert abs(s.to_pose[1] - s.support_pose[1]) == pytest.approx(0.1, abs=1e-12)


def test_step_and_acceleration_limits():
    cfg = load_config("footsteps")
    fp = make((10.0, 0.0, 0.0))   # clamped to max_vx
    assert fp.command[0] == cfg["max_vx_mps"]
    steps = fp.steps_until(5.0)
    d = np.array([s.disp[0] for s in steps])
    assert np.all(d <= cfg["max_step_x_m"] + 1e-12)
    assert np.all(np.abs(np.diff(np.r_[0.0, d])) <= cfg["max_step_change_x_m"] + 1e-12)


def test_sideward_opens_the_leading_foot_first_and_feet_never_cross():
    fp = make((0.0, 0.05, 0.0))
    steps = fp.steps_until(6.0)
    assert steps[0].swing == LEFT
    for s in steps:
        l, r = (s.to_pose, s.support_pose) if s.swing == LEFT else (s.support_pose, s.to_pose)
        assert l[1] - r[1] >= 0.1 - 1e-12
    a, b = steps[-9], steps[-1]          # 8 steps = 4 full cycles
    vy = (b.frame[1] - a.frame[1]) / (b.t_end - a.t_end)
    assert vy == pytest.approx(0.05, rel=1e-9)


def test_swing_pose_endpoints_apex_and_smoothness():
    a = np.array([0.0, 0.05, 0.0, 0.0])
    b = np.array([0.1, 0.05, 0.0, 0.2])
    np.testing.assert_allclose(swing_pose(a, b, 0.0, 0.02), a)
    np.testing.assert_allclose(swing_pose(a, b, 1.0, 0.02), b)
    assert swing_pose(a, b, 0.5, 0.02)[2] == pytest.approx(0.02)
    h = 1e-5
    v0 = (swing_pose(a, b, h, 0.02) - a) / h
    np.testing.assert_allclose(v0, 0.0, atol=1e-3)


def test_smooth_trapezoid_swing_profile():
    """The smooth-trapezoid blend: 0 -> 1, zero speed and acceleration at both ends, monotonic,
    cruise speed 1/(1 - ramp) of the mean (below the quintic's 1.875), and swing_pose uses it."""
    from nao_gait_nodes.gaits.footsteps import smooth01, smooth_trapezoid01
    s = np.linspace(0.0, 1.0, 20001)
    for ramp in (0.1, 0.25, 0.5):
        x = smooth_trapezoid01(s, ramp)
        v = np.gradient(x, s)
        a = np.gradient(v, s)
        assert x[0] == 0.0 and x[-1] == pytest.approx(1.0, abs=1e-12)
        assert np.all(np.diff(x) >= 0.0)
        assert v.max() == pytest.approx(1.0 / (1.0 - ramp), rel=1e-4)
        assert abs(v[0]) < 1e-3 and abs(v[-1]) < 1e-3
        assert abs(a[1]) < 0.05 * abs(a).max() and abs(a[-2]) < 0.05 * abs(a).max()
    assert np.gradient(smooth01(s), s).max() == pytest.approx(1.875, rel=1e-4)
    a = np.array([0.0, 0.05, 0.0, 0.0])
    b = np.array([0.1, 0.05, 0.0, 0.2])
    np.testing.assert_allclose(swing_pose(a, b, 0.3, 0.02, "smooth_trapezoid", 0.25)[0],
                               0.1 * smooth_trapezoid01(0.3, 0.25))
    with pytest.raises(ValueError):
        swing_pose(a, b, 0.3, 0.02, "no_such_profile")
    with pytest.raises(ValueError):
        smooth_trapezoid01(0.3, 0.6)
    with pytest.raises(ValueError):
        FootstepPlanner({"swing_profile": "linear"})


def test_feet_and_zmp_reference():
    fp = make((0.1, 0.0, 0.0))
    s = fp.steps_until(2.0)[3]
    l, r, sup = fp.feet_at(0.5 * (s.t_lift + s.t_end))
    assert sup == s.support
    swing_foot = l if s.swing == LEFT else r
    assert swing_foot[2] > 0.0
    # ZMP: on the support foot in single support, continuous at the DS boundaries
    z = fp.zmp_reference([0.5 * (s.t_lift + s.t_end)])[0]
    np.testing.assert_allclose(z, fp.zmp_point(s.support_pose, s.support))
    dx = fp.cfg["zmp_offset_x_m"]
    np.testing.assert_allclose(fp.zmp_point(np.array([1.0, 2.0, 0.0, np.pi / 2]), LEFT),
                               [1.0 + fp.cfg["zmp_offset_in_m"], 2.0 + dx], atol=1e-12)
    ts = np.linspace(0.0, 2.0, 4001)
    zr = fp.zmp_reference(ts)
    assert np.max(np.abs(np.diff(zr, axis=0))) < 0.2 * (ts[1] - ts[0]) / (fp.T_ds) + 1e-9
    np.testing.assert_allclose(zr[0], [fp.cfg["zmp_offset_x_m"], 0.0])


def test_bad_input():
    with pytest.raises(ValueError):
        FootstepPlanner({"no_such_key": 1})
    fp = FootstepPlanner()
    with pytest.raises(ValueError):
        fp.steps_until(1.0)
    fp.reset(L0, R0, 0.0)
    with pytest.raises(ValueError):
        fp.set_command(np.nan, 0, 0)


def _zmp_reference_loop(fp, ts):
    """The per-sample loop zmp_reference replaced (issue 11): over every step of the run."""
    from nao_gait_nodes.gaits.footsteps import STAND
    ts = np.atleast_1d(np.asarray(ts, dtype=float))
    out = np.empty((len(ts), 2))
    steps = fp.steps_until(float(ts.max()) + 1e-9)
    mid = 0.5 * (fp.zmp_point(fp._l0, LEFT) + fp.zmp_point(fp._r0, RIGHT))
    starts = np.array([s.t_start for s in steps])
    sup = [fp.zmp_point(s.support_pose, s.support) if s.swing != STAND else
           0.5 * (fp.zmp_point(s.from_pose, LEFT) + fp.zmp_point(s.support_pose, RIGHT)) for s in steps]
    for i, t in enumerate(ts):
        k = int(np.searchsorted(starts, t, side="right")) - 1
        if k < 0:
            out[i] = mid
            continue
        s = steps[k]
        prev = mid if k == 0 else sup[k - 1]
        if t < s.t_lift and s.t_lift > s.t_start:
            out[i] = prev + (t - s.t_start) / (s.t_lift - s.t_start) * (sup[k] - prev)
        else:
            out[i] = sup[k]
    return out


def test_fast_paths_give_the_reference_floats_bit_for_bit():
    """zmp_reference's windowed, column-wise form, feet_at's cached swing constants and the scalar
    smooth trapezoid (issue 11: ZMP preview's 20 ms plan) give exactly the floats of the plain forms."""
    from nao_gait_nodes.gaits.footsteps import smooth_trapezoid01
    fp = make((0.2, 0.05, 0.2))
    fp.set_time(0.0)
    steps = fp.steps_until(8.0)
    # windows that open before the first step, and in the double support of later steps (where a
    # step's reference starts from its predecessor's support point), and in a single support
    starts = [0.0] + [s.t_start + 0.4 * (s.t_lift - s.t_start) for s in steps[:12:3]] + [steps[5].t_lift + 0.01]
    for t0 in starts:
        ts = t0 + np.arange(80) * 0.01
        np.testing.assert_array_equal(fp.zmp_reference(ts), _zmp_reference_loop(fp, ts))
    for t in np.linspace(0.0, 6.0, 1201):
        s = fp.step_at(t)
        l, r, _ = fp.feet_at(t)
        if s is not None and s.swing in (LEFT, RIGHT) and t >= s.t_lift:
            phase = (t - s.t_lift) / max(s.t_end - s.t_lift, 1e-12)
            ref = swing_pose(s.from_pose, s.to_pose, phase, fp.height, fp.profile, fp.ramp)
            np.testing.assert_array_equal(l if s.swing == LEFT else r, ref)
    phases = np.concatenate([np.linspace(-0.1, 1.1, 2401), [0.25, 0.75, 0.0, 1.0]])
    arr = smooth_trapezoid01(phases, 0.25)
    assert [smooth_trapezoid01(float(p), 0.25) for p in phases] == arr.tolist()


def test_zmp_reference_of_samples_before_the_first_step_and_nan_is_quiet_and_exact():
    """A -inf sample (before the first step: the feet's midpoint) takes no part in the double
    support's ramp, so no 'invalid value' warning; NaN samples and unsorted times give the plain
    loop's floats too (review of issue 11)."""
    import warnings
    fp = make((0.2, 0.05, 0.2))
    t = fp.steps_until(3.0)[2].t_start + 0.01
    for ts in (np.array([-np.inf, t, t + 0.3]), np.array([t + 0.3, 0.0, t]), np.array([t, np.nan])):
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            got = fp.zmp_reference(ts)
        np.testing.assert_array_equal(got, _zmp_reference_loop(fp, ts))


def test_a_replaced_step_does_not_carry_the_old_poses_swing_constants():
    """Step.swing_consts (issue 11) is derived from the step's poses when it is made, not an __init__
    field: dataclasses.replace with new poses derives them again instead of swinging towards the old
    target."""
    import dataclasses
    from nao_gait_nodes.gaits.footsteps import swing_constants
    fp = make((0.2, 0.0, 0.0))
    s = next(s for s in fp.steps_until(3.0) if s.swing == LEFT)
    moved = dataclasses.replace(s, to_pose=s.to_pose + np.array([0.05, 0.0, 0.0, 0.1]))
    for step in (s, moved):
        delta, dyaw = swing_constants(step.from_pose, step.to_pose)
        np.testing.assert_array_equal(step.swing_consts[0], delta)
        assert step.swing_consts[1] == dyaw
    assert not np.array_equal(moved.swing_consts[0], s.swing_consts[0])


def test_swing_samples_equal_the_plain_formula_of_before_issue_11():
    """feet_at's swing foot against the pre-issue-11 formula written out (NumPy's cos, the array
    path of the blend, p_to - p_from per sample): the test above compares feet_at with swing_pose,
    which now runs the same swing_pose_between, so only this one backs 'bit for bit' (review)."""
    from nao_gait_nodes.gaits.footsteps import smooth01, smooth_trapezoid01
    for profile in ("smooth_trapezoid", "quintic"):
        fp = make((0.2, 0.05, 0.3), swing_profile=profile)
        n = 0
        for t in np.linspace(0.0, 6.0, 1201):
            s = fp.step_at(t)
            if s is None or s.swing not in (LEFT, RIGHT) or t < s.t_lift:
                continue
            phase = float(np.clip((t - s.t_lift) / max(s.t_end - s.t_lift, 1e-12), 0.0, 1.0))
            b = smooth01(phase) if profile == "quintic" else smooth_trapezoid01(np.array([phase]), fp.ramp)[0]
            ref = s.from_pose + b * (s.to_pose - s.from_pose)
            ref[3] = s.from_pose[3] + b * np.arctan2(np.sin(s.to_pose[3] - s.from_pose[3]),
                                                    np.cos(s.to_pose[3] - s.from_pose[3]))
            ref[2] += fp.height * 0.5 * (1.0 - np.cos(2.0 * np.pi * phase))
            l, r, _ = fp.feet_at(t)
            np.testing.assert_array_equal(l if s.swing == LEFT else r, ref)
            n += 1
        assert n > 300


def test_bisection_finds_the_steps_the_old_scans_found():
    """steps_until / step_at bisect the time-ordered steps (issue 11); the plain scans they replaced:
    a filter over every planned step, and the last step starting at or before t."""
    fp = make((0.2, 0.05, 0.2))
    fp.set_time(0.0)
    steps = fp.steps_until(8.0)
    edges = [s.t_start for s in steps] + [s.t_lift for s in steps]
    for t in sorted(set(edges + list(np.linspace(-0.5, 8.0, 400)))):
        got, want = fp.steps_until(t), [s for s in fp._steps if s.t_start < t]
        assert len(got) == len(want) and all(a is b for a, b in zip(got, want))
        plain = None
        if t >= fp._t_first:
            for s in reversed(fp.steps_until(t + 1e-9)):
                if s.t_start <= t:
                    plain = s
                    break
        assert fp.step_at(t) is plain
