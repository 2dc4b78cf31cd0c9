"""The one executor interface (nao_gait_nodes.executor): same results in task order, any backend."""
import pytest

from nao_gait_nodes.executor import LocalExecutor, SerialExecutor, make_executor


def _square_with_seed(task):
    import numpy as np
    seed, n = task
    return float(np.random.default_rng(seed).normal(size=n).sum() ** 2)


TASKS = [(s, 50 + s) for s in range(7)]


def test_serial_and_local_pool_give_identical_results_in_order():
    expected = [_square_with_seed(t) for t in TASKS]
    with make_executor("serial") as ex:
        assert isinstance(ex, SerialExecutor)
        assert ex.map(_square_with_seed, TASKS) == expected
    seen = []
    with make_executor("local:2") as ex:
        assert isinstance(ex, LocalExecutor) and ex.workers == 2
        assert ex.map(_square_with_seed, TASKS, progress=lambda d, n: seen.append((d, n))) == expected
    assert seen[-1] == (7, 7) and [d for d, _ in seen] == list(range(1, 8))


@pytest.mark.parametrize("spec", ["threads", "local:x", "serial:3", ""])
def test_bad_specs_are_clear_errors(spec):
    if spec == "":
        assert isinstance(make_executor(spec), LocalExecutor)   # empty = the default
        return
    with pytest.raises(ValueError, match="executor"):
        make_executor(spec)
