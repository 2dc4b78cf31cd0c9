"""Learning from 3D points (issue #10): demonstrations, mapping, DMPs (thesis Algorithms 2-3)."""
import math

import numpy as np
import pytest

from nao_gait_nodes.learning import dmp as D
from nao_gait_nodes.learning import mapping as mp
from nao_gait_nodes.learning import skeleton as sk


@pytest.fixture(scope="module")
def demos():
    """Each demonstration: known angles and the mapped noisy Kinect stream."""
    out = {}
    for kind in sk.DEMOS:
        tk, obs, (t, q, torso) = sk.generate(kind)
        grid, qm, info = mp.map_demonstration(tk, obs)
        out[kind] = dict(t=t, q=q, torso=torso, tk=tk, obs=obs, grid=grid, qm=qm, info=info)
    return out


def test_mapping_recovers_exact_angles_without_noise(demos):
    """Dot products of the direction vectors invert the skeleton exactly (float round-off)."""
    for kind, d in demos.items():
        pts = sk.skeleton_points(d["q"], sk.human_pelvis(d["torso"]))
        q = mp.angles_from_points(pts)
        assert np.max(np.abs(q - d["q"])) < 1e-9, kind


def test_mapping_recovers_angles_from_noisy_kinect(demos):
    """With 4 mm white noise + 2 mm random-walk jitter + 3 % dropped frames at 30 Hz, after the
    5 Hz zero-phase filter: per-joint RMS error below 6 deg for hip roll/pitch, knee, ankle pitch
    and HipYawPitch, below 12 deg for the ankle roll (weakly observable: it rests on the 68 mm
    toe-below-ankle lever, so 4 mm noise there is ~3.4 deg per frame, and the jitter is slow enough
    to pass the filter). Measured: walking <= 3.8 / 11.6 deg; the kick 5.6 / 7.1 deg (its 0.15 s
    swing phases have content above the 5 Hz cut-off)."""
    roll = [5, 11]
    for kind, d in demos.items():
        qi = np.column_stack([np.interp(d["grid"], d["t"], d["q"][:, j]) for j in range(12)])
        rms = np.degrees(np.sqrt(np.mean((d["qm"] - qi) ** 2, axis=0)))
        others = np.delete(rms, roll)
        assert np.all(others < 6.0), (kind, rms.round(2))
        assert np.all(rms[roll] < 12.0), (kind, rms.round(2))
    assert sum(d["info"]["dropped_frames"] for d in demos.values()) > 0   # dropped frames were bridged


def test_csv_round_trip_and_bad_input(tmp_path, demos):
    d = demos["kick"]
    p = sk.write_csv(tmp_path / "kick.csv", d["tk"], d["obs"])
    t, pts = sk.read_csv(p)
    assert np.allclose(t, d["tk"], atol=1e-6)
    for n in sk.POINTS:
        a, b = pts[n], d["obs"][n]
        assert np.array_equal(np.isnan(a), np.isnan(b))
        assert np.allclose(a[~np.isnan(a)], b[~np.isnan(b)], atol=1e-6)
    bad = tmp_path / "bad.csv"
    bad.write_text(p.read_text().replace("t_s,", "time,", 1))
    with pytest.raises(ValueError, match="missing columns"):
        sk.read_csv(bad)


def test_joint_limits_come_from_the_model():
    lim = mp.joint_limits(["LKneePitch"])
    assert lim.shape == (1, 2) and lim[0, 0] < 0 < 2.0 < lim[0, 1]


def test_regeneration_within_one_degree_rms(demos):
    """Algorithm 2 at the demonstration's step (5 ms), tau = 1: <= 1 deg RMS per joint."""
    for kind, d in demos.items():
        dmp = D.learn(d["qm"], 0.005, name=kind)
        y = D.regenerate(dmp)
        assert y.shape == d["qm"].shape
        rms = np.degrees(np.sqrt(np.mean((y - d["qm"]) ** 2, axis=0)))
        assert np.all(rms < 1.0), (kind, rms.round(3))


def test_tau_euler_bound_diverges_below_and_not_above(demos):
    dmp = D.learn(demos["kick"]["qm"], 0.005)
    b = D.euler_tau_bound(dmp.alpha_y, 0.005)
    assert b == pytest.approx(25 * 0.005 / 4)
    below = D.regenerate(dmp, 0.8 * b, enforce_bounds=False)
    above = D.regenerate(dmp, 2.0 * b, enforce_bounds=False)
    span = np.ptp(demos["kick"]["qm"]) + np.max(np.abs(demos["kick"]["qm"]))
    assert np.nanmax(np.abs(below)) > 1e3                 # |1 - a/2| = 1.5 per step: blows up
    assert np.all(np.isfinite(above)) and np.max(np.abs(above)) < 2 * span
    with pytest.raises(ValueError, match="explicit-Euler bound"):
        D.regenerate(dmp, 0.8 * b)
    with pytest.raises(ValueError, match="physical execution bound"):
        D.regenerate(dmp, 0.4)
    slow = D.regenerate(dmp, 2.0)                          # slower: twice the samples, same path
    assert len(slow) == 2 * (len(demos["kick"]["qm"]) - 1) + 1
    assert np.degrees(np.sqrt(np.mean((slow[::2] - demos["kick"]["qm"]) ** 2))) < 1.0


def test_concatenation_is_continuous(demos):
    """Algorithm 3: each primitive starts at the previous one's end with zero velocity."""
    dmps = [D.learn(demos[k]["qm"], 0.005, name=k) for k in sk.DEMOS]
    segs = D.concatenate(dmps)
    for a, b in zip(segs, segs[1:]):
        assert np.array_equal(a[-1], b[0])
        # no jump: the first step of the next segment moves less than the largest step inside a segment
        assert np.max(np.abs(b[1] - b[0])) <= np.max(np.abs(np.diff(a, axis=0))) + 1e-12
    whole = np.concatenate([segs[0]] + [s[1:] for s in segs[1:]])
    assert np.degrees(np.max(np.abs(np.diff(whole, axis=0)))) < 2.0   # < 2 deg per 5 ms anywhere


def test_against_movement_primitives_library(demos):
    """The maintained ``movement_primitives`` DMP (Ijspeert 2013 form) on the same data and basis
    count: both regenerate the demonstration within 1 deg RMS, and agree with each other within
    1 deg RMS per joint (measured max 0.88 deg, kick; the forms differ, see dmp.py)."""
    from movement_primitives.dmp import DMP as RefDMP
    d = demos["kick"]
    ours = D.learn(d["qm"], 0.005)
    ref = RefDMP(n_dims=12, execution_time=ours.duration_s, dt=0.005, n_weights_per_dim=len(ours.centres))
    ref.imitate(d["grid"] - d["grid"][0], d["qm"])
    _, y_ref = ref.open_loop()
    y = D.regenerate(ours)
    n = min(len(y), len(y_ref))
    rms = lambda a, b: np.degrees(np.sqrt(np.mean((a[:n] - b[:n]) ** 2, axis=0)))
    assert np.all(rms(y_ref, d["qm"]) < 1.0)
    assert np.all(rms(y, d["qm"]) < 1.0)
    assert np.all(rms(y, y_ref) < 1.0)


def test_bvh_written_by_the_generator_reads_back_through_bvhio(tmp_path, demos):
    """BVH out (generator) and in (bvhio): the points and the mapped angles come back (6-decimal
    text: positions within 1e-5 m, angles within 1e-3 rad)."""
    from nao_gait_nodes.learning import bvh
    d = demos["kick"]
    q, t = d["q"][::6], d["t"][::6]
    pel = sk.human_pelvis(d["torso"][::6])
    path = bvh.write_demo(tmp_path / "kick.bvh", t, q, pel)
    tb, pts = bvh.read_points(path)
    assert len(tb) == len(q) and tb[1] == pytest.approx(t[1] - t[0], abs=1e-6)
    ref = sk.skeleton_points(q, pel)
    for name in pts:
        assert np.max(np.abs(pts[name] - ref[name])) < 1e-5, name
    assert np.max(np.abs(mp.angles_from_points(pts) - q)) < 1e-3
    bad = tmp_path / "hips_only.bvh"       # a valid BVH without the legs
    bad.write_text("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 3 Xposition Yposition Zposition\n"
                   "  End Site\n  {\n    OFFSET 0 0 10\n  }\n}\nMOTION\nFrames: 1\nFrame Time: 0.033333\n0 0 0\n")
    with pytest.raises(ValueError, match="lacks joints"):
        bvh.read_points(bad)
