"""The Numba-compiled leg FK/IK (kinematics_jit) against the readable reference (kinematics.py):
bit-identical floats, the same errors (issue 11)."""
import math
import random

import numba
import pytest

from nao_gait_nodes import kinematics_jit
from nao_gait_nodes.kinematics import LegKinematics, rpy_t


@pytest.fixture(scope="module")
def kin():
    assert kinematics_jit.ENABLED, "kinematics_jit disabled (NAO_KINEMATICS_JIT=0 or numba missing)"
    for fn in (kinematics_jit.fk, kinematics_jit.ik, kinematics_jit.hypot):
        assert isinstance(fn, numba.core.registry.CPUDispatcher)
    k = LegKinematics()
    assert k.jit
    return k


def test_compiled_hypot_is_cpythons_hypot_bit_for_bit():
    rng = random.Random(3)
    for _ in range(20000):
        e = rng.choice([0, -3, 3, -30, 30])
        a, b = rng.uniform(-1, 1) * 10.0 ** e, rng.uniform(-1, 1) * 10.0 ** rng.choice([0, -1, 1, e])
        assert kinematics_jit.hypot(a, b) == math.hypot(a, b), (a, b)
    assert kinematics_jit.hypot(0.0, 0.0) == 0.0 and kinematics_jit.hypot(-3.0, 4.0) == 5.0
    assert math.isinf(kinematics_jit.hypot(math.inf, math.nan))


def test_compiled_fk_equals_reference_bit_for_bit(kin):
    rng = random.Random(1)
    for _ in range(3000):
        side = rng.choice(["left", "right"])
        q = [rng.uniform(-0.5, 0.5) for _ in range(6)]
        q[3] = rng.uniform(0.0, 2.0)
        assert kin.fk_t(side, *q) == kin.fk_t_ref(side, *q)


def _solve(f, *args):
    try:
        return f(*args)
    except ValueError as e:
        return str(e)


def test_compiled_ik_equals_reference_bit_for_bit_including_clamp_and_errors(kin):
    rng = random.Random(2)
    n_err = n_newton = 0
    for i in range(3000):
        # walking-like targets; every 10th one far out of reach (clamped or an error)
        far = 0.1 if i % 10 == 0 else 0.0
        pl = (rng.uniform(-.06, .06), 0.05 + rng.uniform(-.02, .03), -0.31 + rng.uniform(-.04, .04) - far)
        pr = (rng.uniform(-.06, .06), -0.05 + rng.uniform(-.03, .02), -0.31 + rng.uniform(-.04, .04) - far)
        Rl = rpy_t(rng.uniform(-.2, .2), rng.uniform(-.2, .2), rng.uniform(-.4, .4))
        Rr = rpy_t(rng.uniform(-.2, .2), rng.uniform(-.2, .2), rng.uniform(-.4, .4))
        clamp = rng.random() < 0.5
        a = _solve(kin.ik_t, (pl, Rl), (pr, Rr), clamp)
        b = _solve(kin.ik_t_ref, (pl, Rl), (pr, Rr), clamp)
        assert a == b
        n_err += isinstance(b, str)
        n_newton += not isinstance(b, str) and b[2] != 0.0
    assert n_err > 0 and n_newton > 1000        # both paths exercised (errors, follower Newton steps)
