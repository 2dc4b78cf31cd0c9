"""parallel.ProcessEvaluator's shared-memory transport (issue 9 part P, pass 2): the codec gives
back every field bit for bit, the workers give the serial result, a worker that dies is reported
and the caller plans serially from then on, and close() ends every process and unlinks the segment."""
import dataclasses
import os
import signal
import threading
import warnings
from multiprocessing import shared_memory

import numpy as np
import pytest

from mode_planner_node import parallel
from mode_planner_node.modes import Step
from mode_planner_node.parallel import ProcessEvaluator, SerialEvaluator
from mode_planner_node.planner import ModeResult, PlannerInput

MODES = ["walk", "run", "hop"]
NAMES = ("walk", "run", "hop")


def _inputs():
    cur = Step(side=-1, pose=np.array([0.0, -0.05]), t_start=0.9, T=0.3, mode="walk", zmp_from=np.array([0.02, 0.05]))
    base = dict(x0=np.array([[0.02, 0.3], [-0.03, 0.1]]), z=0.26, z_dot=0.0, tau_virt=np.zeros(2), current=cur,
                other_pose=np.array([0.0, 0.05]), v_des=np.zeros(2), T_next=0.3)
    return [PlannerInput(t_now=0.94, period=0, **base),                                   # pushed: the descent runs
            PlannerInput(t_now=0.96, period=0, **{**base, "x0": np.array([[0.02, -0.2], [-0.03, 0.1]])},
                         f_next=np.array([0.01, 0.05]), swing_now=np.array([0.0, 0.05]),
                         theta0=np.array([0.01, -0.02]), theta_d0=np.array([0.1, 0.0]))]


def _same(a, b, where=""):
    """Field by field, bit for bit (arrays: dtype, shape and bytes; NaN payloads included)."""
    assert type(a) is type(b), where
    if dataclasses.is_dataclass(a):
        for f in dataclasses.fields(a):
            _same(getattr(a, f.name), getattr(b, f.name), f"{where}.{f.name}")
    elif isinstance(a, np.ndarray):
        assert (a.dtype, a.shape, a.tobytes()) == (b.dtype, b.shape, b.tobytes()), where
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b)):
            _same(x, y, f"{where}[{i}]")
    elif isinstance(a, dict):
        assert list(a) == list(b), where
        for k in a:
            _same(a[k], b[k], f"{where}[{k}]")
    elif isinstance(a, float):
        assert np.float64(a).tobytes() == np.float64(b).tobytes(), where
    else:
        assert a == b, where


def _round_trip(write, read, size=65536):
    buf = memoryview(bytearray(size))
    write(parallel._Writer(buf, 0, size, "test", NAMES))
    return read(parallel._Reader(buf, 0, NAMES))


def test_shared_memory_codec_gives_back_every_field_bit_for_bit():
    parallel.check_codec()                        # every field of PlannerInput, Step, ModeResult is carried
    ser = SerialEvaluator(MODES)
    for inp in _inputs():
        for flags in ({}, {"modify_timing": False}, {"modify_timing": True, "modify_footsteps": False}):
            back, back_flags = _round_trip(lambda w: w.planner_input(inp, flags), lambda r: r.planner_input())
            _same(inp, back)
            assert back_flags == flags
        for m, res in ser.evaluate(inp).items():
            _same(res, _round_trip(lambda w: w.result(res), lambda r: r.result()), m)
    # the other paths: None arrays, a ds ratio, -0.0 and NaN, steps whose poses are not all float64 2-vectors
    odd = [Step(1, np.array([-0.0, np.nan]), 0.5, 0.25, "hop", np.array([0.1, 0.2]), 0.15),
           Step(-1, np.array([1, 2], dtype=np.int64), 0.75, 0.3, "run", np.array([0.0, 1.0], dtype=np.float32))]
    res = ModeResult("run", float("nan"), -0.0, odd, np.array([0.5, -1.5]), 3, {"timing": True, "footsteps": False},
                     contact=np.array([1, 0, 1]), z_dd=np.zeros((0,)), friction_limited=2)
    _same(res, _round_trip(lambda w: w.result(res), lambda r: r.result()))
    with pytest.raises(RuntimeError, match="slot_bytes"):
        _round_trip(lambda w: w.result(res), lambda r: r.result(), size=64)
    with pytest.raises(ValueError, match="not one of the configured modes"):
        _round_trip(lambda w: w.result(dataclasses.replace(res, mode="swim")), lambda r: r.result())
    with pytest.raises(TypeError, match="unknown evaluate_mode flags"):
        _round_trip(lambda w: w.planner_input(_inputs()[0], {"fast": True}), lambda r: r.planner_input())


def test_workers_over_shared_memory_give_the_serial_result_and_a_dead_worker_falls_back_to_serial():
    ser = SerialEvaluator(MODES)
    inps = _inputs()
    ref = [ser.evaluate(i) for i in inps]
    ev = ProcessEvaluator(MODES, processes=3)
    name, procs = ev.shm_name, list(ev._procs)
    try:
        for _ in range(2):                                       # the second round goes out by measured times
            for i, r in zip(inps, ref):
                out = ev.evaluate(i)
                _same(r, out)
                assert sorted(m for ms in ev.last_cycle["modes"] for m in ms) == sorted(MODES)
        assert ev.failure is None and len(ev.last_cycle["busy_s"]) == 3
        # worker 2 stopped and then killed while the caller waits for its answer; worker 1 killed
        # between cycles (its pipe broken): each is reported once, the results stay the serial ones
        os.kill(procs[1].pid, signal.SIGSTOP)
        killer = threading.Timer(0.5, os.kill, (procs[1].pid, signal.SIGKILL))
        killer.start()
        with pytest.warns(RuntimeWarning, match=r"worker 2 stopped during a cycle.*run serially"):
            _same(ref[0], ev.evaluate(inps[0]))
        killer.join()
        assert "worker 2" in ev.failure and not any(p.is_alive() for p in procs)
        with warnings.catch_warnings():
            warnings.simplefilter("error")                       # serial now: no further warning
            _same(ref[1], ev.evaluate(inps[1]))
        assert ev.last_cycle["modes"] == [MODES]
    finally:
        ev.close()
    shared_memory_gone(name)
    ev.close()                                                   # idempotent

    ev = ProcessEvaluator(MODES, processes=2)
    name, proc = ev.shm_name, ev._procs[0]
    try:
        os.kill(proc.pid, signal.SIGKILL)
        proc.join(10)
        with pytest.warns(RuntimeWarning, match=r"worker 1 cannot be reached.*-9"):
            _same(ref[1], ev.evaluate(inps[1]))
    finally:
        ev.close()
    shared_memory_gone(name)


def test_close_ends_the_workers_and_unlinks_the_shared_memory():
    ev = ProcessEvaluator(MODES, processes=2)
    name, procs = ev.shm_name, list(ev._procs)
    shared_memory.SharedMemory(name=name).close()               # there while open
    ev.evaluate(_inputs()[0])
    ev.close()
    assert not any(p.is_alive() for p in procs) and all(p.exitcode == 0 for p in procs)
    shared_memory_gone(name)


def shared_memory_gone(name):
    with pytest.raises(FileNotFoundError):
        shared_memory.SharedMemory(name=name)


def _hold(lock, held, seconds):
    with lock:
        held.set()
        threading.Event().wait(seconds)


def test_taking_a_mode_waits_for_the_counter_lock_and_the_caller_gives_up_on_a_stuck_one():
    """A worker waits while another process holds the counter (multiprocessing's acquire would
    treat a timeout of -1 as 0 and fail at once); the caller's bounded wait raises _WorkerLost."""
    import multiprocessing as mp
    ctx = mp.get_context("spawn")
    counter, held = ctx.Value("i", 0), ctx.Event()
    for timeout_s, seconds in ((None, 0.3), (0.05, 2.0)):
        p = ctx.Process(target=_hold, args=(counter.get_lock(), held, seconds))
        p.start()
        try:
            assert held.wait(30)
            if timeout_s is None:
                assert list(parallel._take(counter, ["walk", "run"])) == ["walk", "run"]
            else:
                with pytest.raises(parallel._WorkerLost, match="stayed locked"):
                    list(parallel._take(counter, ["walk"], timeout_s=timeout_s))
        finally:
            p.join(10)
            held.clear()
            counter.value = 0


@pytest.mark.parametrize("key, value", [("parallel_processes", 0), ("parallel_processes", 2.5),
                                        ("parallel_processes", True), ("parallel_cost_memory_cycles", 0),
                                        ("parallel_spin_s", float("nan")), ("parallel_spin_s", -0.001),
                                        ("pendulum_cache_entries", None), ("pendulum_cache_entries", 0),
                                        ("parallel", "false")])
def test_bad_cycle_settings_are_refused_at_load_naming_the_key(key, value):
    """The transport's and the cache's keys (issue 9 part P): refused when the config loads, by name,
    not truncated (2.5 processes), silently off (a NaN spin) or a TypeError in the first cycle."""
    from mode_planner_node.config import load_config
    with pytest.raises(ValueError, match=key):
        load_config({key: value})


def test_process_evaluator_refuses_a_fractional_process_count_and_a_bad_spin():
    with pytest.raises(ValueError, match="processes must be None or an integer"):
        ProcessEvaluator(MODES, processes=2.5)
    with pytest.raises(ValueError, match="spin_s"):
        ProcessEvaluator(MODES, processes=1, spin_s=float("nan"))
