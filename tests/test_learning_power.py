"""PoWER (issue #10): the thesis's rewards, the update rule, checkpoints, executor fan-out."""
import numpy as np
import pytest

from nao_gait_nodes.executor import make_executor
from nao_gait_nodes.learning import power as P

CFG = P.power_config()


def test_rewards_as_the_thesis_states_them():
    r = P.rewards(False, True, (0.0, 0.0), (0.005, 0.30), CFG)
    assert r["R_stability"] == 0 and r["R_joint"] == 0
    assert r["R_sideward"] == pytest.approx(CFG["k_sideward"] * 0.30)
    assert r["R_x_offset"] == 0.0                                # inside the 0.01 m dead band
    r = P.rewards(True, True, (0.0, 0.0), (0.03, 0.1), CFG)
    assert r["R_stability"] == -10000
    assert r["R_x_offset"] == pytest.approx(-CFG["k_x_offset"] * 0.03)
    assert r["R"] == pytest.approx(sum(v for k, v in r.items() if k != "R"))
    assert P.rewards(False, False, (0, 0), (0, 0), CFG)["R_joint"] == -10000
    # negative returns made usable: shifted by the offset, clamped at 0
    assert P.usable_return(-20000.0, CFG) == 0.0
    assert P.usable_return(-10000.0 + 50.0, CFG) == pytest.approx(50.0)     # a fall: almost no weight
    assert P.usable_return(300.0, CFG) == pytest.approx(10300.0)


def test_power_iteration_update_and_resume(tmp_path):
    """Two short real rollouts (1 s of sim): w_{k+1} = w_k + Σφ_i R̃_i / Σ R̃_i over the sampler;
    a checkpoint resumes to the same state and draws the same next exploration."""
    ck = tmp_path / "ck.npz"
    p = P.Power({"duration_s": 1.0, "importance_samples": 2}, checkpoint=ck)
    w0 = p.w.copy()
    phi0 = p.explore(0, 0)
    with make_executor("serial") as ex:
        rec = p.step(ex)
    r = rec["rollouts"][0]
    assert r["simulated"] in (True, False)
    Rt = P.usable_return(r["R"], p.cfg)
    expected = w0 + phi0 if Rt > 0 else w0                        # one sample: the weighted mean is φ itself
    assert np.allclose(p.w, expected)
    q = P.Power({"duration_s": 1.0, "importance_samples": 2}, checkpoint=ck)
    assert q.load() and q.k == 1 and np.array_equal(q.w, p.w)
    assert np.array_equal(q.explore(1, 0), p.explore(1, 0))
    assert len(q.sampler) == 1 and q.sampler[0]["R"] == pytest.approx(r["R"])


def test_rollouts_fan_out_through_the_executor_with_identical_results():
    """Two explorations per iteration evaluated by a 2-process pool give exactly the serial results."""
    p = P.Power({"duration_s": 0.6})
    tasks = [p.task(p.w + p.explore(0, j)) for j in range(2)]
    with make_executor("serial") as ex:
        a = ex.map(P.rollout, tasks)
    with make_executor("local:2") as ex:
        b = ex.map(P.rollout, tasks)
    assert [x["R"] for x in a] == [x["R"] for x in b]
