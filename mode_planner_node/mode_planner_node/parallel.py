"""Evaluating the modes concurrently (seed 001, Section V-A: "parallel computing with MPI").

:class:`SerialEvaluator` calls planner.evaluate_mode for each mode in turn; :class:`ProcessEvaluator`
keeps persistent worker processes (multiprocessing, fork-free "spawn" context so it also works from a
threaded rclpy process), each holding its own PlannerContext and able to plan any mode. Every cycle
each process, the caller included, takes the next mode not yet taken, longest first by the time each
took in the last cycle (a shared counter, :func:`_take`), until none is left: the modes really run at
the same time on different cores, and a mode whose time changed since the last cycle (a push starts
the descent) or a worker the machine's load keeps waiting does not hold the cycle up while another
process is free. Default one process per mode; ``processes=2`` fits a 2-core machine. Both return the
same ModeResults for the same input (pure function, same code, same config): tested bit for bit. The
modes' work is unequal (walk and hop run the descent of eqs. 19-21 when pushed, run rarely does),
which bounds what any split of whole modes can gain (benchmarks/bench_mode_planner.py prints the
bound beside the measured times and the per-cycle dispatch cost).

The transport (issue 9 part P, pass 2): one shared-memory segment (multiprocessing.shared_memory)
holds the cycle's PlannerInput and one slot per mode for its ModeResult, written and read by the
fixed-layout codec below (:class:`_Writer` / :class:`_Reader`: the doubles and arrays' bytes as
they are, so bit for bit; no pickling per cycle; a pickle round trip of one ModeResult measured
~60-240 µs here). A cycle wakes each worker with a few bytes on its pipe (the modes' order) and
the worker answers with the indices of the modes it planned; the caller starts on its own share at
once. A worker that dies (or a broken pipe) is reported (RuntimeWarning and :attr:`ProcessEvaluator.failure`);
the caller then plans the missing modes itself and runs serially from then on. close() ends the
workers and closes and unlinks the segment.

Why not the project's executor (nao_gait_nodes.evaluation.executor): it fans out independent jobs and starts
them per call; a 20 ms cycle needs workers that stay up with their context loaded.
"""
from __future__ import annotations

import collections
import math
import multiprocessing as mp
import struct
import time
import warnings
from dataclasses import fields
from multiprocessing import shared_memory
from typing import Dict, List, Optional, Sequence

import numpy as np

from .modes import Step
from .planner import ModeResult, PlannerContext, PlannerInput, evaluate_mode


class SerialEvaluator:
    def __init__(self, modes: Sequence[str], config: Optional[dict] = None):
        self.modes = list(modes)
        self.ctx = PlannerContext.build(config)

    def evaluate(self, inp: PlannerInput, flags: Optional[dict] = None) -> Dict[str, ModeResult]:
        flags = flags or {}
        return {m: evaluate_mode(inp, m, self.ctx, **flags) for m in self.modes}

    def close(self) -> None:
        pass


# ---------------------------------------------------------------- the shared-memory codec
_I64 = struct.Struct("<q")
_F64 = struct.Struct("<d")
_DTYPES = tuple(np.dtype(t) for t in ("<f8", "<i8", "|b1", "<f4", "<i4"))   # what an array field may hold
_DTYPE_CODE = {d.str: i for i, d in enumerate(_DTYPES)}
# the fields each codec writes, in order: a new field of PlannerInput / ModeResult / Step must be
# added to the codec (checked when an evaluator starts: nothing is dropped silently)
_INPUT_FIELDS = ("t_now", "x0", "z", "z_dot", "tau_virt", "current", "other_pose", "v_des", "period", "T_next",
                 "f_next", "theta0", "theta_d0", "swing_now")
_STEP_FIELDS = ("side", "pose", "t_start", "T", "mode", "zmp_from", "ds_ratio")
_RESULT_ARRAYS = ("t", "com", "com_vel", "zmp", "zmp_des", "dcm", "theta", "theta_d", "contact", "z_dd")
_RESULT_FIELDS = ("mode", "e_stability", "e_energy", "steps", "alpha", "n_evaluations", "modified",
                  *_RESULT_ARRAYS, "friction_limited")
_FLAGS = ("modify_timing", "modify_footsteps")     # evaluate_mode's keyword flags (None / False / True)


def check_codec() -> None:
    """Raise if PlannerInput, Step or ModeResult has fields the codec does not carry."""
    for cls, known in ((PlannerInput, _INPUT_FIELDS), (Step, _STEP_FIELDS), (ModeResult, _RESULT_FIELDS)):
        have = tuple(f.name for f in fields(cls))
        if have != known:
            raise RuntimeError(f"parallel.py's shared-memory codec carries {cls.__name__} fields {known}, "
                               f"but the class has {have}: update _Writer/_Reader")


class _Writer:
    """One record in ``buf[off:end]``: the scalars (and each array's dtype and shape) packed by one
    struct call, the arrays' bytes concatenated behind them (8-byte aligned), and the struct format
    in front, so :class:`_Reader` unpacks the scalars with one call and copies the arrays out of
    the segment with one copy. ``names``: the mode names a Step may carry (sent as indices)."""
    __slots__ = ("buf", "off", "end", "what", "names", "fmt", "vals", "arrays")

    def __init__(self, buf, off: int, end: int, what: str, names: Sequence[str]):
        self.buf, self.off, self.end, self.what, self.names = buf, off, end, what, names
        self.fmt, self.vals, self.arrays = [], [], []

    def int(self, v) -> None:
        self.fmt.append("q")
        self.vals.append(int(v))

    def float(self, v) -> None:
        self.fmt.append("d")
        self.vals.append(float(v))

    def opt_float(self, v) -> None:
        self.fmt.append("qd")
        self.vals += (0, 0.0) if v is None else (1, float(v))

    def array(self, a) -> None:
        if a is None:
            self.fmt.append("qqqq")
            self.vals += (-1, 0, 0, 0)
            return
        a = np.asarray(a)
        code = _DTYPE_CODE.get(a.dtype.str)
        if code is None or a.ndim > 2:
            raise TypeError(f"{self.what}: an array of dtype {a.dtype} and shape {a.shape} cannot go through the "
                            f"shared memory (dtypes {[str(d) for d in _DTYPES]}, at most 2-D)")
        self.fmt.append("qqqq")
        self.vals += (a.ndim, code, *a.shape, *(0,) * (2 - a.ndim))
        self.arrays.append(a.tobytes() if a.nbytes % 8 == 0 else a.tobytes().ljust((a.nbytes + 7) & ~7, b"\0"))

    def name(self, v: str) -> None:
        try:
            self.int(self.names.index(v))
        except ValueError:
            raise ValueError(f"{self.what}: mode {v!r} is not one of the configured modes {list(self.names)}") from None

    def steps(self, steps: Sequence[Step]) -> None:
        """The steps' scalars, then their poses and zmp_from as two (n, 2) arrays where every one is a
        2-vector of float64 (one array each instead of 2 n), else each step's own."""
        self.int(len(steps))
        stacked = all(s.pose.shape == (2,) and s.zmp_from.shape == (2,) and s.pose.dtype == _DTYPES[0]
                      and s.zmp_from.dtype == _DTYPES[0] for s in steps)
        self.int(stacked)
        for s in steps:
            self.int(s.side)
            self.float(s.t_start)
            self.float(s.T)
            self.name(s.mode)
            self.opt_float(s.ds_ratio)
            if not stacked:
                self.array(s.pose)
                self.array(s.zmp_from)
        if stacked and steps:
            self.array(np.array([s.pose for s in steps]))
            self.array(np.array([s.zmp_from for s in steps]))

    def done(self) -> None:
        """Write the record."""
        fmt = "<" + "".join(self.fmt)
        st = _struct(fmt)
        data = b"".join(self.arrays)
        nf = (len(fmt) + 7) & ~7
        need = 16 + nf + st.size + len(data)
        if self.off + need > self.end:
            raise RuntimeError(f"the shared-memory slot for {self.what} ({self.end - self.off} bytes) is too "
                               f"small for {need} bytes; raise ProcessEvaluator(slot_bytes=...)")
        o = self.off
        _I64x2.pack_into(self.buf, o, len(fmt), len(data))
        self.buf[o + 16:o + 16 + len(fmt)] = fmt.encode()
        st.pack_into(self.buf, o + 16 + nf, *self.vals)
        o += 16 + nf + st.size
        self.buf[o:o + len(data)] = data

    def planner_input(self, p: PlannerInput, flags: dict) -> None:
        bad = set(flags) - set(_FLAGS)
        if bad:
            raise TypeError(f"unknown evaluate_mode flags {sorted(bad)}; known: {list(_FLAGS)}")
        for k in _FLAGS:
            v = flags.get(k)
            if v not in (None, False, True):
                raise TypeError(f"flag {k} must be None, False or True, got {v!r}")
            self.int(-1 if v is None else int(v))
        self.float(p.t_now)
        self.array(p.x0)
        self.float(p.z)
        self.float(p.z_dot)
        self.array(p.tau_virt)
        self.steps([p.current])                 # one Step: the steps' layout
        self.array(p.other_pose)
        self.array(p.v_des)
        self.int(p.period)
        self.float(p.T_next)
        for a in (p.f_next, p.theta0, p.theta_d0, p.swing_now):
            self.array(a)
        self.done()

    def result(self, r: ModeResult) -> None:
        if tuple(r.modified) != _MODIFIED:
            raise ValueError(f"{self.what}: ModeResult.modified has keys {tuple(r.modified)}, the codec {_MODIFIED}")
        self.name(r.mode)
        self.float(r.e_stability)
        self.float(r.e_energy)
        self.steps(r.steps)
        self.array(r.alpha)
        self.int(r.n_evaluations)
        for k in _MODIFIED:
            self.int(bool(r.modified[k]))
        for f in _RESULT_ARRAYS:
            self.array(getattr(r, f))
        self.int(r.friction_limited)
        self.done()


_I64x2 = struct.Struct("<qq")
_MODIFIED = ("timing", "footsteps")              # ModeResult.modified's keys, in evaluate_mode's order
_STRUCTS: Dict[str, struct.Struct] = {}


def _struct(fmt: str) -> struct.Struct:
    st = _STRUCTS.get(fmt)
    if st is None:
        st = _STRUCTS[fmt] = struct.Struct(fmt)
    return st


class _Reader:
    """Reads back one record of :class:`_Writer` (the arrays are views of one copy out of the segment)."""
    __slots__ = ("vals", "i", "data", "pos", "names")

    def __init__(self, buf, off: int, names: Sequence[str]):
        n_fmt, n_data = _I64x2.unpack_from(buf, off)
        fmt = bytes(buf[off + 16:off + 16 + n_fmt]).decode()
        st = _struct(fmt)
        o = off + 16 + ((n_fmt + 7) & ~7)
        self.vals = st.unpack_from(buf, o)
        self.data = np.frombuffer(buf, np.uint8, n_data, o + st.size).copy()
        self.i, self.pos, self.names = 0, 0, names

    def int(self) -> int:
        self.i += 1
        return self.vals[self.i - 1]

    float = int

    def opt_float(self) -> Optional[float]:
        self.i += 2
        return self.vals[self.i - 1] if self.vals[self.i - 2] else None

    def array(self) -> Optional[np.ndarray]:
        ndim, code, d0, d1 = self.vals[self.i:self.i + 4]
        self.i += 4
        if ndim < 0:
            return None
        dt = _DTYPES[code]
        shape = (d0, d1)[:ndim]
        n = dt.itemsize * (d0 if ndim else 1) * (d1 if ndim == 2 else 1)
        a = self.data[self.pos:self.pos + n].view(dt).reshape(shape)
        self.pos += (n + 7) & ~7
        return a

    def name(self) -> str:
        return self.names[self.int()]

    def steps(self) -> List[Step]:
        n, stacked = self.int(), self.int()
        rows = []
        for _ in range(n):
            side, t_start, T, mode, ds = self.int(), self.float(), self.float(), self.name(), self.opt_float()
            rows.append((side, t_start, T, mode, ds) + (() if stacked else (self.array(), self.array())))
        if stacked and n:
            poses, zf = self.array(), self.array()           # rows of one copy: 1-D, C-contiguous
            return [Step(sd, poses[i], t0, T, m, zf[i], ds) for i, (sd, t0, T, m, ds) in enumerate(rows)]
        return [Step(sd, p, t0, T, m, z, ds) for sd, t0, T, m, ds, p, z in rows]

    def planner_input(self):
        flags = {}
        for k in _FLAGS:
            v = self.int()
            if v >= 0:
                flags[k] = bool(v)
        t_now, x0, z, z_dot, tau = self.float(), self.array(), self.float(), self.float(), self.array()
        cur, other, v_des, period, T_next = self.steps()[0], self.array(), self.array(), self.int(), self.float()
        f_next, th0, thd0, swing = self.array(), self.array(), self.array(), self.array()
        return PlannerInput(t_now, x0, z, z_dot, tau, cur, other, v_des, period, T_next, f_next, th0, thd0,
                            swing), flags

    def result(self) -> ModeResult:
        mode, e_st, e_en = self.name(), self.float(), self.float()
        steps = self.steps()
        alpha, n_eval = self.array(), self.int()
        modified = {k: bool(self.int()) for k in _MODIFIED}
        arrays = [self.array() for _ in _RESULT_ARRAYS]
        return ModeResult(mode, e_st, e_en, steps, alpha, n_eval, modified, *arrays, self.int())


def _take(counter, order, timeout_s: Optional[float] = None):
    """The modes of ``order`` this process takes, one at a time: the next index of the shared
    ``counter`` (a multiprocessing.Value, set to 0 by the caller before each cycle). ``timeout_s``
    (the caller's): how long to wait for its lock before calling its holder lost."""
    lock = counter.get_lock()
    while True:
        if not lock.acquire(True, timeout_s):        # (multiprocessing: None = no limit; -1 would be 0)
            raise _WorkerLost("the modes' counter stayed locked (a worker stopped while holding it)")
        try:
            i = counter.value
            counter.value = i + 1
        finally:
            lock.release()
        if i >= len(order):
            return
        yield order[i]


class _WorkerLost(RuntimeError):
    pass


_STOP, _CYCLE, _OK, _ERROR = b"\x00", b"\x01", b"K", b"E"
_TIMES = struct.Struct("<dddd")        # a worker's answer: when it woke, had read the input, had written its results, answered [perf_counter s]


def _worker(conn, config: Optional[dict], counter, shm_name: str, modes: List[str], input_bytes: int,
            slot_bytes: int) -> None:
    import signal
    signal.signal(signal.SIGINT, signal.SIG_IGN)     # Ctrl-C stops the parent, which ends us
    ctx = PlannerContext.build(config)
    names = tuple(ctx.cfg["mode"])
    shm = shared_memory.SharedMemory(name=shm_name)
    buf = shm.buf
    conn.send_bytes(b"ready")
    try:
        while True:
            try:
                msg = conn.recv_bytes()
            except (EOFError, OSError):              # the parent went away
                break
            t_woken = time.perf_counter()            # (CLOCK_MONOTONIC: the same clock in every process)
            if msg[:1] != _CYCLE:
                break
            order = [modes[i] for i in msg[1:]]
            try:
                inp, flags = _Reader(buf, 0, names).planner_input()
                t_read, t_write = time.perf_counter(), 0.0
                taken = bytearray()
                for m in _take(counter, order):
                    t0 = time.perf_counter()
                    r = evaluate_mode(inp, m, ctx, **flags)
                    t1 = time.perf_counter()
                    dt = t1 - t0
                    j = modes.index(m)
                    off = input_bytes + j * slot_bytes
                    _F64.pack_into(buf, off, dt)
                    _Writer(buf, off + 8, off + slot_bytes, f"mode {m}", names).result(r)
                    taken.append(j)
                    t_write += time.perf_counter() - t1
                conn.send_bytes(_OK + _TIMES.pack(t_woken, t_read, t_write, time.perf_counter()) + bytes(taken))
            except Exception as e:  # noqa: BLE001 - the error goes back to the caller, named
                conn.send_bytes(_ERROR + f"{type(e).__name__}: {e}".encode())
    finally:
        del buf
        shm.close()
        conn.close()


def balance(costs: Dict[str, float], n_bins: int) -> List[List[str]]:
    """Longest job first onto the least loaded of ``n_bins`` processes (bin 0 = the caller);
    ``costs``: each mode's time. Deterministic (ties by the modes' order). With each cycle's own
    times it is the best split of whole modes the bench compares with; the evaluator deals the
    modes out as its processes become free instead (:func:`_take`)."""
    bins: List[List[str]] = [[] for _ in range(n_bins)]
    load = [0.0] * n_bins
    for m in sorted(costs, key=lambda m: -costs[m]):
        i = min(range(n_bins), key=lambda i: (load[i], i))
        bins[i].append(m)
        load[i] += costs[m]
    return bins


class ProcessEvaluator:
    """``processes`` processes evaluate the modes at the same time: the calling process and
    ``processes - 1`` persistent workers, every one able to plan any mode. Each cycle the modes go
    out longest first by the longest time each took in the last ``cost_memory_cycles`` cycles, every
    process taking the next one not yet taken as soon as it is free (:func:`_take`). Default: one
    process per mode.

    ``spin_s``: how long the caller, its own share done, polls a worker's pipe before blocking on it
    (default 0: block at once). MEASURED in the bench (2 CPUs shared, 2 processes, cost memory 4,
    the evaluators' order rotated): 1 ms made the cycle's median 0.03-0.05x of serial worse, p99
    not clearly better (the spinning caller takes a core the worker or the machine's other load
    would use): no gain for the CPU it burns, so it is off.

    ``cost_memory_cycles`` (ASSUMPTION: 4 cycles = 80 ms): a mode's cost jumps when a push starts
    its descent and falls back a few cycles later; ordering by the last cycle alone put the two
    dear modes of a pushed cycle after a quiet one on the same process (run is dearer than walk
    when nothing is pushed). In the bench (inputs alternate pushed and quiet), with 2 processes,
    1 cycle gave a no-overhead bound of 1.50-1.51x and measured 0.98-1.04x serial (median); 4
    cycles gave 1.60x, the best split of whole modes, and measured 1.20-1.24x (issue 9 part P,
    pass 2).

    ``slot_bytes``: the shared memory per mode's result and for the input (ASSUMPTION: 64 KiB; a
    result of the default 21-sample horizon takes ~2.6 kB; a bigger one is a clear error naming
    this argument). :attr:`failure`: None, or why the workers were given up (the evaluator then
    runs serially; the results stay the same)."""

    def __init__(self, modes: Sequence[str], config: Optional[dict] = None, start_timeout_s: float = 60.0,
                 processes: Optional[int] = None, slot_bytes: int = 65536, cost_memory_cycles: int = 4,
                 spin_s: float = 0.0):
        self.modes = list(modes)
        if processes is not None and (isinstance(processes, bool) or int(processes) != processes):
            raise ValueError(f"processes must be None or an integer, got {processes!r}")
        if not (math.isfinite(float(spin_s)) and float(spin_s) >= 0):
            raise ValueError(f"spin_s must be a finite number >= 0 [s], got {spin_s!r}")
        n = len(self.modes) if processes is None else int(processes)
        if not 1 <= n <= len(self.modes):
            raise ValueError(f"processes must be in 1..{len(self.modes)} (the modes), got {n}")
        if len(self.modes) > 255:
            raise ValueError("at most 255 modes (their indices go over the pipe as bytes)")
        check_codec()
        self.processes = n
        self.failure: Optional[str] = None
        self.last_cycle: Optional[dict] = None     # wall and per-process planning time of the last cycle
        self.ctx = PlannerContext.build(config)
        self._names = tuple(self.ctx.cfg["mode"])    # the modes a Step may carry (the same config in every process)
        self._cost = {m: float(len(self.modes) - i) * 1e-9 for i, m in enumerate(self.modes)}  # first cycle: in order
        if int(cost_memory_cycles) < 1:
            raise ValueError(f"cost_memory_cycles must be >= 1, got {cost_memory_cycles}")
        self._recent = {m: collections.deque(maxlen=int(cost_memory_cycles)) for m in self.modes}
        self._slot = int(slot_bytes)
        self._spin_s = float(spin_s)
        self._conns, self._procs = [], []
        self._shm = shared_memory.SharedMemory(create=True, size=self._slot * (1 + len(self.modes)))
        self.shm_name = self._shm.name
        ctx = mp.get_context("spawn")
        self._counter = ctx.Value("i", 0)
        try:
            for w in range(n - 1):
                a, b = ctx.Pipe()
                p = ctx.Process(target=_worker, args=(b, config, self._counter, self.shm_name, self.modes,
                                                      self._slot, self._slot),
                                daemon=True, name=f"mode_planner_worker{w + 1}")
                p.start()
                b.close()                  # only the worker holds its end: its death is an EOF here
                self._conns.append(a)
                self._procs.append(p)
            for w, c in enumerate(self._conns):
                if not c.poll(start_timeout_s):
                    raise RuntimeError(f"mode planner worker {w + 1} did not start within {start_timeout_s} s")
                try:
                    c.recv_bytes()
                except EOFError:
                    raise RuntimeError(f"mode planner worker {w + 1} exited while starting (exit code "
                                       f"{self._procs[w].exitcode}; its error is printed above)") from None
        except BaseException:
            self.close()
            raise

    def _serial(self, inp: PlannerInput, flags: dict, out: dict) -> float:
        busy = 0.0
        for m in self.modes:
            if m not in out:
                t0 = time.perf_counter()
                out[m] = evaluate_mode(inp, m, self.ctx, **flags)
                self._cost[m] = time.perf_counter() - t0
                busy += self._cost[m]
        return busy

    def _lost(self, why: str) -> None:
        codes = [(i + 1, p.pid, p.exitcode) for i, p in enumerate(self._procs)]
        self.failure = (f"{why}; workers (number, pid, exit code): {codes}; the modes now run serially "
                        f"in the calling process")
        warnings.warn(f"mode planner: {self.failure}", RuntimeWarning, stacklevel=3)
        self._end_workers()

    def evaluate(self, inp: PlannerInput, flags: Optional[dict] = None) -> Dict[str, ModeResult]:
        t_start = time.perf_counter()
        flags = dict(flags or {})
        out: Dict[str, ModeResult] = {}
        if not self._conns:                                            # serial (after a failure, or processes=1)
            busy = self._serial(inp, flags, out)
            self.last_cycle = {"wall_s": time.perf_counter() - t_start, "busy_s": [busy], "modes": [list(self.modes)]}
            return {m: out[m] for m in self.modes}
        for m in self.modes:
            self._recent[m].append(self._cost[m])
        # longest first by each mode's longest time of the last cost_memory_cycles cycles (stable: ties in order)
        order = sorted(self.modes, key=lambda m: -max(self._recent[m]))
        buf = self._shm.buf
        _Writer(buf, 0, self._slot, "the planner input", self._names).planner_input(inp, flags)
        with self._counter.get_lock():
            self._counter.value = 0
        wake = _CYCLE + bytes(self.modes.index(m) for m in order)
        lost = None
        t_sent = time.perf_counter()
        for w, c in enumerate(self._conns):
            try:
                c.send_bytes(wake)
            except OSError as e:
                lost = f"worker {w + 1} cannot be reached ({type(e).__name__}: {e})"
        busy, taken = [0.0], [[]]
        try:
            for m in _take(self._counter, order, timeout_s=1.0):     # (ASSUMPTION: the lock is held ~µs)
                taken[0].append(m)
                t0 = time.perf_counter()
                out[m] = evaluate_mode(inp, m, self.ctx, **flags)
                self._cost[m] = time.perf_counter() - t0
                busy[0] += self._cost[m]
        except _WorkerLost as e:
            lost = lost or str(e)
        t_own = time.perf_counter()
        errors, woken, answered, received, input_read, written = [], [], [], [], [], []
        for w, c in enumerate(self._conns):                            # every worker answers, maybe with nothing
            if self._spin_s > 0:                     # a bounded spin before blocking (see the class docstring)
                t_spin = time.perf_counter() + self._spin_s
                while time.perf_counter() < t_spin:
                    try:
                        if c.poll(0):
                            break
                    except (EOFError, OSError):
                        break
            try:
                reply = c.recv_bytes()
            except (EOFError, OSError) as e:
                lost = lost or f"worker {w + 1} stopped during a cycle ({type(e).__name__})"
                continue
            received.append(time.perf_counter())
            if reply[:1] != _OK:
                errors.append(reply[1:].decode(errors="replace"))
                continue
            busy.append(0.0)
            taken.append([])
            t_w, t_r, t_wr, t_a = _TIMES.unpack_from(reply, 1)
            woken.append(t_w - t_sent)
            input_read.append(t_r - t_w)
            written.append(t_wr)
            answered.append(t_a - t_sent)
            for j in reply[1 + _TIMES.size:]:
                m, off = self.modes[j], self._slot * (1 + j)
                self._cost[m] = _F64.unpack_from(buf, off)[0]
                out[m] = _Reader(buf, off + 8, self._names).result()
                busy[-1] += self._cost[m]
                taken[-1].append(m)
        del buf
        if errors:
            raise RuntimeError("mode planner worker: " + "; ".join(errors))
        if lost is not None:                                           # the caller plans what is missing
            self._lost(lost)
            busy[0] += self._serial(inp, flags, out)
        # the cycle's wall time and each process's planning time (as it measured it): wall - the
        # longest is what the pipes, the codec and waiting for a core cost this cycle; the rest
        # splits it: the input written (send_s), each worker woken / answered and its answer
        # received (after t_sent), the caller's own share done (own_s, after t_sent)
        t_end = time.perf_counter()
        self.last_cycle = {"wall_s": t_end - t_start, "busy_s": busy, "modes": taken, "send_s": t_sent - t_start,
                           "own_s": t_own - t_sent, "woken_s": woken, "input_read_s": input_read, "written_s": written, "answered_s": answered,
                           "received_s": [t - t_sent for t in received], "read_s": t_end - (received or [t_own])[-1]}
        return {m: out[m] for m in self.modes}

    def _end_workers(self) -> None:
        for c in self._conns:
            try:
                c.send_bytes(_STOP)
            except OSError:
                pass
        for p in self._procs:
            p.join(timeout=5)
            if p.is_alive():
                p.terminate()
                p.join(timeout=2)
        for c in self._conns:
            c.close()
        self._conns, self._procs = [], []

    def close(self) -> None:
        """End the workers, close and unlink the shared memory (idempotent)."""
        self._end_workers()
        shm, self._shm = getattr(self, "_shm", None), None
        if shm is not None:
            shm.close()
            try:
                shm.unlink()
            except FileNotFoundError:
                pass

    def __del__(self):
        try:
            self.close()
        except Exception:  # noqa: BLE001
            pass


def make_evaluator(modes: Sequence[str], config: Optional[dict] = None, parallel: bool = True,
                   processes: Optional[int] = None, **options):
    """ProcessEvaluator with ``processes`` (None: one per mode) and ``options`` (cost_memory_cycles,
    spin_s, slot_bytes) if ``parallel``, else SerialEvaluator."""
    if parallel:
        return ProcessEvaluator(modes, config, processes=processes, **options)
    return SerialEvaluator(modes, config)
