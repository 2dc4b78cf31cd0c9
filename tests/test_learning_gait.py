"""The ``dmp`` gait (issue #10): registry, joint space -> plan layout, one short batch run."""
import numpy as np

from nao_gait_nodes.gaits import make_gait
from nao_gait_nodes.control.kinematics import LegKinematics
from nao_gait_nodes.learning import skeleton as sk
from nao_gait_nodes.learning.gait import joints_to_layout

L0 = np.array([0.0, 0.05, 0.0, 0.0])
R0 = np.array([0.0, -0.05, 0.0, 0.0])


def test_layout_of_known_angles_reproduces_the_pattern():
    """FK playback of the known (noise-free) straight-walk angles gives back the ZMP-preview
    pattern they were made from within 3.5 mm (measured 3.05 mm: the contact rule freezes a sole once
    it is within 2 mm of the ground, dropping the pattern's last horizontal travel below that
    height), the torso advancing 0.3 m."""
    kin = LegKinematics()
    t, com, ls, rs = sk._walk_pattern(0.1, 0.0, 10, 0.8, 0.005, sk.learning_config()["skeleton"]["pattern_footsteps"])
    _, q, _ = sk.demo_angles("straight")
    cfg = sk.learning_config()["gait"]
    lay = joints_to_layout(q, 0.005, kin, cfg, L0, R0)
    assert np.max(np.abs(lay["com"][:, :2] - com[:, :2])) < 0.0035
    assert np.max(np.abs(lay["l_sole"][:, :3] - ls[:, :3])) < 0.0035
    assert np.max(np.abs(lay["r_sole"][:, :3] - rs[:, :3])) < 0.0035
    assert lay["com"][-1, 0] - lay["com"][0, 0] > 0.28
    assert set(np.unique(lay["support"])) == {-1.0, 0.0, 1.0}


def test_dmp_gait_in_registry_plans_the_concatenated_primitives():
    g = make_gait("dmp")
    assert g.segment_names == ["straight", "sideward", "kick"]
    g.reset(sk._dummy_state(0.0), L0, R0)
    p0 = g.plan(0.0, sk._dummy_state(0.0))
    assert np.all(p0.support == 0)                             # standing before the start delay
    lay = g.layout
    end = lay["com"][-1] - lay["com"][0]
    assert end[0] > 0.25 and end[1] > 0.2                      # forward, then sideward
    p = g.plan(1.0, sk._dummy_state(1.0))
    assert p.ankle_offset.shape == (len(p.t_s), 2)


def test_default_dmp_gait_plays_powers_weights_and_walks_past_the_demonstrations_fall():
    """run.sh --gait dmp: the default weights_file is the shipped PoWER result (config/
    dmp_power_weights.npz), which walks where the primitives from the demonstrations fall (6.19 s,
    1.5 s into the sideward segment, README "Learned walking"); a missing file is a clear error."""
    import pytest
    from nao_gait_nodes.evaluation.batch import run_scenario
    from nao_gait_nodes.learning.gait import DmpGait
    assert DmpGait().cfg["weights_file"] == "dmp_power_weights.npz"
    with pytest.raises(ValueError, match="no such file"):
        DmpGait({"weights_file": "no_such_weights.npz"})
    demo = run_scenario({"duration_s": 7.0}, {"gait": "dmp", "gait_config": {"weights_file": None}})
    assert demo.fallen is not None and 5.5 < demo.fallen < 7.0
    learned = run_scenario({"duration_s": 7.0}, {"gait": "dmp"})
    assert learned.fallen is None
    assert learned.com[-1, 1] - learned.com[0, 1] > 0.05       # it is walking the sideward segment (left)
