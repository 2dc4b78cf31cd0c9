"""The 0.5 ms tier's Numba kernels give the same floats as the pure-Python path (issue 11).

``nao_gait_nodes.control.stabilizer_jit`` and ``nao_sim_bridge.sim_jit`` repeat the arithmetic of
``stabilizer.py``/``kinematics.py``/``sim.py`` in the same order, so the claim is bit identity
(``np.array_equal``), not a tolerance. Checked here: CPython's hypot port, leg FK/IK on random
poses (and out of reach), the stabilizer step by step with both paths fed the same frames over
walks with each branch of its settings (IMU / kinematic error, local / handoff / local_handoff model, hip-roll
compliance, support hip roll, swing relative to the desired sole, IK every 2nd step, flight, safe stand),
whole batch runs (sim kernels included) of three gaits, set_targets and the FSR split. The pure-Python side is selected
per object (``jit`` attribute, the class default is ``NAO_JIT``), so one process runs both.
"""
import math

import numpy as np
import pytest

from nao_gait_nodes.evaluation import batch
from nao_gait_nodes.control import stabilizer, stabilizer_jit
from nao_gait_nodes.control.kinematics import LegKinematics, rpy_t
from nao_gait_nodes.control.stabilizer import Stabilizer
from nao_sim_bridge import jit
from nao_sim_bridge.controller import SensorFrame


def test_hypot_port_is_cpythons_hypot():
    rng = np.random.default_rng(11)
    vals = np.concatenate([rng.normal(0.0, 0.1, (100000, 2)), rng.normal(0.0, 1e3, (2000, 2)),
                           rng.uniform(-1e-300, 1e-300, (500, 2)), [[0.0, 0.0], [0.0, 3.0], [-4.0, 0.0]]])
    got = [stabilizer_jit.hypot(a, b) for a, b in vals.tolist()]
    want = [math.hypot(a, b) for a, b in vals.tolist()]
    assert got == want


def _rot(R):
    return tuple(np.asarray(R, float).reshape(9).tolist())


def test_leg_fk_ik_kernels_match_python():
    kin = LegKinematics()
    kp = kin.jit_params()
    rng = np.random.default_rng(3)
    n_ok = n_bad = 0
    for _ in range(1500):
        q = rng.uniform(-0.6, 0.6, 6).tolist()
        side = int(rng.integers(2))
        p, R = kin.fk_t(("left", "right")[side], *q)
        assert stabilizer_jit.fk(kp, side, *q) == (p, R)
        # sole targets near the walking poses, some beyond the leg's reach
        poses = []
        for s, y in (("left", 0.05), ("right", -0.05)):
            x, yy, z, yaw = rng.normal(0.0, 0.04), y + rng.normal(0.0, 0.03), rng.uniform(-0.36, -0.18), rng.normal(0, 0.2)
            poses.append(((x, yy, z), _rot(rpy_t(0.0, rng.normal(0.0, 0.1), yaw))))
        clamp = bool(rng.integers(2))
        try:
            want = kin.ik_t(poses[0], poses[1], clamp)
        except ValueError:
            want = None
        ql, qr, delta, ok = stabilizer_jit.ik(kp, poses[0][0], poses[0][1], poses[1][0], poses[1][1], clamp)
        if want is None:
            assert not ok
            n_bad += 1
        else:
            assert ok and (ql, qr, delta) == want
            n_ok += 1
    assert n_ok > 500 and n_bad > 20          # both outcomes exercised


class _Twin:
    """Two stabilizers of one config, pure Python (the one that drives the sim) and compiled,
    fed the same frames and references; every step's outputs must be identical."""

    def __init__(self, config=None, dt_s=0.0005, flight_every=0, safe_at_s=None, roll_rad=0.0):
        self.py = Stabilizer(config, dt_s=dt_s)
        self.py.jit = False
        self.nb = Stabilizer(config, dt_s=dt_s)
        assert self.nb.jit == jit.ENABLED
        if not self.nb.jit:      # NAO_JIT=0: the kernels run as plain Python, still checked
            self.nb.jit = True
            stabilizer._kernels()
            self.nb._jit_sc, self.nb._jit_kp = self.nb._jit_settings(), self.nb.kin.jit_params()
        self.steps = 0
        self.flight_every = flight_every
        self.safe_at_s = safe_at_s            # the tiers "stop answering": safe stand from then on
        self.safe = False
        self.roll_rad = roll_rad              # a planned torso roll (the mode planner's roll flywheel) on every reference

    def reset(self, frame, q):
        self.py.reset(frame, q)
        self.nb.reset(frame, q)

    def set_reference(self, ref):
        if self.safe:
            return
        if self.safe_at_s is not None and ref.t_s >= self.safe_at_s:
            self.safe = True
            self.py.safe_stand(ref.t_s)
            self.nb.safe_stand(ref.t_s)
            return
        if self.flight_every and (int(round(ref.t_s / 0.005)) % self.flight_every == 0):
            ref.flight = True      # a planned flight phase now and then: no ground torque while unloaded
        if self.roll_rad:
            ref.torso_roll = self.roll_rad * math.sin(2 * math.pi * ref.t_s)
        self.py.set_reference(ref)
        self.nb.set_reference(ref)

    def update(self, frame):
        if self.flight_every and self.py.ref is not None and self.py.ref.flight and self.steps % 2:
            frame = SensorFrame(**{**frame.__dict__, "fsr": np.zeros(8)})     # feet unloaded
        a = self.py.update(frame).positions
        b = self.nb.update(frame).positions
        assert np.array_equal(a, b), (self.steps, np.flatnonzero(a != b))
        for k, v in self.py.status.items():
            assert np.array_equal(v, self.nb.status[k]), (self.steps, k)
        assert np.array_equal(self.py.dc, self.nb.dc) and np.array_equal(self.py.dcv, self.nb.dcv)
        self.steps += 1
        return _Cmd(a)

    @property
    def status(self):
        return self.py.status

    @property
    def dc(self):
        return self.py.dc

    @property
    def dcv(self):
        return self.py.dcv


class _Cmd:
    def __init__(self, q):
        self.positions = q


VARIANTS = [
    ("zmp_preview", {}, 0),                   # kinematic error, hand-off, swing blend 0.02 (per_gait)
    # swing-tilt compensation without the blend (no gait's default since p8x / p8j)
    ("walk2014", {"hip_roll_compliance": {"enabled": True}, "support_hip_roll_rad": 0.02,
                  "swing_tilt_blend_height_m": None}, 0),
    # lipm3d's per-gait settings, its servo-sag feed-forward on the hip rolls included (issue 8 part U;
    # the compiled step runs twice on each reference's first step to get its IK pose)
    ("lipm3d", {}, 0),
    # the feed-forward with IK every step, a planned flight now and then (no feed-forward while unloaded)
    ("walk2014", {"servo_sag_feedforward": {"enabled": True}}, 3),
    ("walk2014", {"swing_tilt_compensation": False, "torque_ratio_double": 0.5}, 3),   # + flight
    ("zmp_preview", {}, -1),                                          # safe stand from 0.7 s
    ("walk2014", {"swing_tilt_blend_height_m": 0.02, "swing_relative_to": "desired"}, 0),
    # the local model alone (walk2014's default is local_handoff since issue 8 part H2; dmp's is local)
    ("walk2014", {"virtual_model": "local"}, 0),
]


@pytest.mark.parametrize("gait,over,flight_every", VARIANTS)
def test_stabilizer_step_kernel_matches_python(monkeypatch, gait, over, flight_every):
    made = []

    def twin(config=None, dt_s=0.0005):
        t = _Twin(config, dt_s, max(flight_every, 0), 0.7 if flight_every < 0 else None)
        made.append(t)
        return t
    monkeypatch.setattr(batch, "Stabilizer", twin)
    log = batch.run_scenario({"command": [0.1, 0.0, 0.0], "duration_s": 1.2},
                             {"gait": gait, "stabilizer": over})
    assert made and made[0].steps == 2400 and log.fallen is None
    if flight_every < 0:
        assert made[0].py._safe is not None and made[0].nb._safe is not None


@pytest.mark.parametrize("gait,over", [("zmp_preview", {}), ("walk2014", {"error_estimate": "imu"})])
def test_stabilizer_step_kernel_matches_python_with_a_planned_torso_roll(monkeypatch, gait, over):
    """Reference.torso_roll (issue 9 part G): the torso rotation of the IK, the swing placement's
    blend and the IMU error's desired roll, the same floats in both paths."""
    made = []

    def twin(config=None, dt_s=0.0005):
        made.append(_Twin(config, dt_s, roll_rad=0.08))
        return made[-1]
    monkeypatch.setattr(batch, "Stabilizer", twin)
    log = batch.run_scenario({"command": [0.1, 0.0, 0.0], "duration_s": 0.8}, {"gait": gait, "stabilizer": over})
    assert made and made[0].steps == 1600 and log.fallen is None


@pytest.mark.parametrize("gait", ["zmp_preview", "lipm3d", "walk2014", "mode_planner"])
def test_batch_run_identical_with_and_without_kernels(monkeypatch, gait):
    """Whole batch runs (stabilizer + NaoSim's servo line, slew and FSR split): every WalkLog
    array identical between the compiled and the pure-Python tier."""
    sc = {"command": [0.1, 0.0, 0.0], "duration_s": 1.0}
    logs = []
    for on in (True, False):
        monkeypatch.setattr(jit, "ENABLED", on)
        logs.append(batch.run_scenario(sc, {"gait": gait}))
    a, b = logs
    for k, v in vars(a).items():
        if isinstance(v, np.ndarray):
            assert np.array_equal(v, vars(b)[k], equal_nan=True), k
    assert a.fallen == b.fallen and len(a.t) == 200


def test_sim_set_targets_and_fsr_kernels_match_python():
    """clip_targets (beyond the joint ranges, bad input) and fsr_split (random contact wrenches,
    CoPs inside and outside the cell quad, unloaded feet) against NaoSim's Python path."""
    from nao_sim_bridge.sim import NaoSim
    from nao_sim_bridge import sim as sim_module
    sim = NaoSim()
    if sim_module.sim_jit is None:      # NAO_JIT=0: the kernels as plain Python
        from nao_sim_bridge import sim_jit
        sim_module.sim_jit = sim_jit
    rng = np.random.default_rng(5)
    for _ in range(50):
        q = rng.uniform(-3.0, 3.0, 26)
        got = []
        for on in (True, False):
            sim.jit = on
            sim.set_targets(q)
            got.append(sim._targets.copy())
        assert np.array_equal(got[0], got[1])
    for on in (True, False):
        sim.jit = on
        bad = np.zeros(26)
        bad[3] = np.nan
        with pytest.raises(ValueError, match="NaN/inf for joints"):
            sim.set_targets(bad)
        with pytest.raises(ValueError, match="shape"):
            sim.set_targets(np.zeros(25))
    sd = sim.data.sensordata
    n_loaded = 0
    for _ in range(300):
        for side in ("left", "right"):
            s = sim._s_contact[side]
            sd[s] = np.concatenate([rng.normal(0.0, 5.0, 2), [rng.uniform(-10.0, 40.0)],
                                    sim.data.site_xpos[sim._sole_site[side]] + rng.normal(0.0, 0.05, 3)])
        sim.jit = True
        a = sim.fsr()
        sim.jit = False
        b = sim.fsr()
        assert np.array_equal(a, b)
        n_loaded += int(a.sum() > 0)
    assert n_loaded > 100
