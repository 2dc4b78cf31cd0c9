"""The swing placement of single support (stabilizer swing_tilt_compensation) blended into the
plan's by the planned swing height (swing_tilt_blend_height_m, issue 8 p8y): the leg targets no
longer jump where double support takes both soles from the plan. Batch, ZMP preview, 0.15 m/s
from t = 0: at the first touch-down (1.2 s) the landing knee jumped 8 deg in one 5 ms sample and
the new support sole carried 151 N (2.9 m g) before the robot left the ground."""
from __future__ import annotations

import math

import numpy as np
import pytest

from nao_sim_bridge import contract
from nao_gait_nodes.control.stabilizer import Stabilizer
from nao_gait_nodes.evaluation.batch import run_scenario

LEG = [contract.JOINT_NAMES.index(n) for n in ("LHipPitch", "LKneePitch", "RHipPitch", "RKneePitch")]


def touchdown_figures(stab: dict):
    log = run_scenario({"command": [0.15, 0.0, 0.0], "duration_s": 1.4}, {"gait": "zmp_preview", "stabilizer": stab})
    assert log.fallen is None
    m = (log.t > 1.15) & (log.t < 1.3)                      # the second step's touch-down, 1.2 s
    jump = np.degrees(np.abs(np.diff(log.q_cmd[m][:, LEG], axis=0))).max()
    return jump, log.foot_force[m].max(), float(np.nanmedian(log.foot_force[log.t < 0.25].sum(axis=1)))


@pytest.mark.parametrize("h,jump_max,force_max_mg", [(None, None, None), (0.02, 2.0, 1.3)])
def test_swing_placement_is_continuous_at_touch_down(h, jump_max, force_max_mg):
    jump, f_max, mg = touchdown_figures({"swing_tilt_blend_height_m": h})
    if h is None:        # the jump this removes (so the check below can fail)
        assert jump > 6.0 and f_max > 1.6 * mg, (jump, f_max / mg)         # measured 8.1 deg, 1.87 m g
    else:                # hip and knee targets < 2 deg per 5 ms sample, no impact above 1.3 m g
                         # (measured 1.45 deg, 1.01 m g; the 5 ms log, the 0.5 ms peak was 151 N = 2.9 m g)
        assert jump < jump_max and f_max < force_max_mg * mg, (jump, f_max / mg)


def test_blend_weight_follows_the_planned_swing_height():
    from nao_gait_nodes.control.stabilizer import _ScalarReference
    from nao_gait_nodes.gaits.gait_api import Reference
    st = Stabilizer({"gait": "zmp_preview", "swing_tilt_blend_height_m": 0.02})

    def w(dz, support=1.0):
        ref = Reference(t_s=0.0, com=np.zeros(3), com_vel=np.zeros(3), zmp=np.zeros(2),
                        l_sole=np.array([0.0, 0.05, 0.0, 0.0]), r_sole=np.array([0.05, -0.05, dz, 0.0]),
                        support=support)
        return _ScalarReference(ref, st).swing_blend
    assert w(0.0) == 0.0 and w(0.02) == 1.0 and w(0.03) == 1.0
    assert w(0.01) == pytest.approx(0.5)
    assert w(0.01, support=0.0) == 1.0          # double support: not used (both soles from the plan)
    assert Stabilizer({"gait": "zmp_preview", "swing_tilt_blend_height_m": None})._blend_h is None
    for bad in (0.0, -0.01, math.nan, "2"):
        with pytest.raises(ValueError, match="swing_tilt_blend_height_m"):
            Stabilizer({"gait": "zmp_preview", "swing_tilt_blend_height_m": bad})
