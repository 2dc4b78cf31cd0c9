"""Planner cycle time of the parallel walk/run/hop planner: serial vs worker processes, same run.

    python3 benchmarks/bench_mode_planner.py --cycles 60 [--processes 2,3]

Feeds the evaluators the same PlannerInputs (a pushed state, so the footstep/timing descent
runs, and an undisturbed one), one evaluator after the other within each cycle (so they share
the machine's load; each cycle starts with the next evaluator, so none gains from its place): serial with `cycle_cache: false` (every candidate of eq. 19 evaluated on its
own, nothing shared: the reference the fast path must equal), serial (the default cycle: cache,
stacked footstep candidates, planner_jit's kernels), and the process evaluators
(parallel.ProcessEvaluator with 2 or 3 processes); checks they all return identical results bit for
bit, and prints median / p99 of the cycle time, the ratios measured in this run, the load average
before and after, the serial evaluators' CPU time per cycle, the process evaluators' per-cycle
dispatch cost (wall time minus the longest process's own planning time), and what splitting whole
modes could give with no overhead at all (from each mode's serial time per cycle: the best split,
and dealt out by the last cycle's times).

``--against REV[,REV...]``: also the serial cycle of the planner as it was at each git revision
REV (its mode_planner_node package from `git archive`, in a worker process that times each cycle
itself, between the others) and its process evaluator (the first of ``--processes``), checked bit
for bit against today's; e.g. ``--against cf2c2c8,HEAD`` (before issue 9 part F, and the committed
code under the same conditions: a worker process of its own costs the same code ~20-30 % here).
"""
from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from mode_planner_node.modes import Step
from mode_planner_node.parallel import ProcessEvaluator, SerialEvaluator, balance
from mode_planner_node.planner import PlannerInput, evaluate_mode


def inputs(n: int):
    out = []
    for k in range(n):
        t = 0.9 + 0.02 * (k % 10)
        cur = Step(side=-1, pose=np.array([0.0, -0.05]), t_start=0.9, T=0.3, mode="walk",
                   zmp_from=np.array([0.02, 0.05]))
        push = 0.25 if k % 2 else 0.0          # every other cycle: a forward CoM velocity kick [m/s]
        out.append(PlannerInput(t_now=t, x0=np.array([[0.02, push], [-0.03, 0.1]]), z=0.26, z_dot=0.0,
                                tau_virt=np.zeros(2), current=cur, other_pose=np.array([0.0, 0.05]),
                                v_des=np.zeros(2), period=int((t - 0.9) / 0.3 * 4), T_next=0.3))
    return out


def same_result(a, b) -> bool:
    """Bit-for-bit equality of two ModeResults (costs, steps, trajectory)."""
    if not (a.e_stability == b.e_stability and a.e_energy == b.e_energy and a.n_evaluations == b.n_evaluations
            and np.array_equal(a.alpha, b.alpha) and len(a.steps) == len(b.steps)):
        return False
    if any(not (np.array_equal(s.pose, t.pose) and s.T == t.T and s.mode == t.mode) for s, t in zip(a.steps, b.steps)):
        return False
    return all(np.array_equal(getattr(a, f), getattr(b, f), equal_nan=True)
               for f in ("t", "com", "com_vel", "zmp", "zmp_des", "dcm", "theta", "theta_d"))


def _revision_worker(conn, tree: str, modes, processes=None) -> None:
    """Serial evaluator (``processes`` None) or process evaluator of the mode_planner_node package
    under ``tree`` (an old revision; its own workers import it too: they inherit this sys.path)."""
    for k in [k for k in sys.modules if k.split(".")[0] == "mode_planner_node"]:
        del sys.modules[k]                      # the spawned child imported today's package with this file
    sys.path.insert(0, tree)
    import mode_planner_node.parallel as old
    assert old.__file__.startswith(tree), old.__file__
    ev = old.SerialEvaluator(modes) if processes is None else old.ProcessEvaluator(modes, processes=processes)
    conn.send("ready")
    while True:
        inp = conn.recv()
        if inp is None:
            ev.close()
            break
        t0, c0 = time.perf_counter(), time.process_time()
        r = ev.evaluate(inp)
        conn.send((time.perf_counter() - t0, time.process_time() - c0, r))


class RevisionEvaluator:
    """The serial planner (or with ``processes``, the process evaluator) of git revision ``rev``
    in a worker process (times measured there)."""

    def __init__(self, rev: str, modes, processes=None):
        self._tmp = tempfile.TemporaryDirectory(prefix="bench_mode_planner_")
        root = Path(__file__).resolve().parents[1]
        arch = subprocess.run(["git", "-C", str(root), "archive", rev, "mode_planner_node/mode_planner_node"],
                              check=True, capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", self._tmp.name], input=arch, check=True)
        self._conn, child = mp.get_context("spawn").Pipe()
        self._proc = mp.get_context("spawn").Process(
            target=_revision_worker,
            args=(child, str(Path(self._tmp.name) / "mode_planner_node"), list(modes), processes),
            daemon=processes is None)         # (a daemonic process may not start workers of its own)
        self._proc.start()
        if not self._conn.poll(120):
            raise RuntimeError(f"the planner of {rev} did not start")
        self._conn.recv()
        self.last_s = self.last_cpu_s = 0.0
        self.processes = processes

    def evaluate(self, inp):
        self._conn.send(inp)
        self.last_s, self.last_cpu_s, r = self._conn.recv()
        return r

    def close(self):
        self._conn.send(None)
        self._proc.join(timeout=10)
        self._tmp.cleanup()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cycles", type=int, default=60)
    ap.add_argument("--processes", default="2,3", help="process counts of the parallel evaluators (comma list)")
    ap.add_argument("--against", metavar="REV[,REV...]", help="also time the serial planner of these git revisions "
                    "(comma list), and their process evaluators with the first of --processes; a revision's serial "
                    "planner runs in a process of its own, so compare revisions with each other (e.g. "
                    "--against cf2c2c8,HEAD): that process alone made the same code ~1.2-1.3x slower than the "
                    "in-process serial here")
    ap.add_argument("--cost-memory", default="4", help="ProcessEvaluator's cost_memory_cycles (comma list: "
                    "each process count with each)")
    ap.add_argument("--spin-us", default="0", help="ProcessEvaluator's spin_s in µs: how long the caller polls "
                    "for a worker's answer before blocking (comma list)")
    a = ap.parse_args(argv)
    spins = [float(v) for v in a.spin_us.split(",") if v]
    memories = [int(c) for c in a.cost_memory.split(",") if c]
    modes = ["walk", "run", "hop"]
    ins = inputs(a.cycles)
    procs = [int(p) for p in a.processes.split(",") if p]
    la0 = os.getloadavg()
    evs = {"serial, cycle_cache off (each candidate alone)": SerialEvaluator(modes, {"cycle_cache": False}),
           "serial (3 modes in turn)": SerialEvaluator(modes)}
    try:
        for rev in (a.against.split(",") if a.against else []):
            evs[f"serial at {rev} (own process)"] = RevisionEvaluator(rev, modes)
            if procs:
                evs[f"{procs[0]} processes at {rev}"] = RevisionEvaluator(rev, modes, procs[0])
        for p in procs:
            for c in memories:
                for sp in spins:
                    evs[f"{p} processes" + (f", cost memory {c}" if len(memories) > 1 else "")
                        + (f", spin {sp:g} us" if len(spins) > 1 else "")] = \
                        ProcessEvaluator(modes, processes=p, cost_memory_cycles=c, spin_s=sp * 1e-6)
        for i in ins[:3]:                      # warm up all
            for ev in evs.values():
                ev.evaluate(i)
        times = {k: [] for k in evs}
        dispatch = {k: [] for k, ev in evs.items() if isinstance(ev, ProcessEvaluator)}
        cpu = {k: [] for k, ev in evs.items()                                           # CPU time [s]
               if isinstance(ev, SerialEvaluator) or (isinstance(ev, RevisionEvaluator) and ev.processes is None)}
        per_mode = {m: [] for m in modes}
        phases = {k: [] for k in dispatch}
        same = True
        ser_ctx = evs["serial (3 modes in turn)"].ctx
        items = list(evs.items())
        for c, i in enumerate(ins):
            res = {}
            # each cycle starts one evaluator further on: which one runs first after the per-mode loop
            # changed its time by ~0.15-0.2 ms (a process evaluator right after a serial one found its
            # worker's core idle), so every evaluator takes every place equally often
            for k, ev in items[c % len(items):] + items[:c % len(items)]:
                t0, c0 = time.perf_counter(), time.process_time()
                res[k] = ev.evaluate(i)
                times[k].append(ev.last_s if isinstance(ev, RevisionEvaluator) else time.perf_counter() - t0)
                if k in cpu:
                    cpu[k].append(ev.last_cpu_s if isinstance(ev, RevisionEvaluator) else time.process_time() - c0)
                if k in dispatch:              # wall - the longest process's own planning time
                    dispatch[k].append(ev.last_cycle["wall_s"] - max(ev.last_cycle["busy_s"]))
                    phases[k].append(dict(ev.last_cycle))
            for m in modes:                    # each mode alone (serial): the bound of a split into processes
                t0 = time.perf_counter()
                evaluate_mode(i, m, ser_ctx)
                per_mode[m].append(time.perf_counter() - t0)
            ref = res["serial, cycle_cache off (each candidate alone)"]
            same &= all(same_result(ref[m], r[m]) for r in res.values() for m in modes)
    finally:
        for ev in evs.values():
            ev.close()
    la = os.getloadavg()
    t = {k: np.array(v) * 1e3 for k, v in times.items()}
    print(f"load average before {la0[0]:.2f} {la0[1]:.2f} {la0[2]:.2f}, after {la[0]:.2f} {la[1]:.2f} {la[2]:.2f}; "
          f"{os.cpu_count()} CPUs; {a.cycles} cycles; results identical (all, bit for bit): {same}")
    ser = t["serial (3 modes in turn)"]
    print("| evaluator | median [ms] | p99 [ms] | serial / this, median | p99 |\n|---|---|---|---|---|")
    for k, v in t.items():
        print(f"| {k} | {np.median(v):.2f} | {np.percentile(v, 99):.2f} | {np.median(ser) / np.median(v):.2f}x "
              f"| {np.percentile(ser, 99) / np.percentile(v, 99):.2f}x |")
    pm = np.array([per_mode[m] for m in modes])                 # (modes, cycles) [s]
    for p in procs:
        bound = [col.sum() / max(sum(col[modes.index(m)] for m in b) for b in balance(dict(zip(modes, col)), p))
                 for col in pm.T]
        print(f"{p} processes, no overhead (each cycle's modes dealt out longest first by their own serial "
              f"times): speed-up bound median {np.median(bound):.2f}x, best {np.max(bound):.2f}x")
        # the same serial times, no overhead, dealt out by the *last* cycle's times: once per cycle
        # (parallel.py before issue 9 part F) and as the processes become free (parallel._take, now)
        static, dynamic = [], []
        for last, col in zip(pm.T[:-1], pm.T[1:]):
            cost = dict(zip(modes, col))
            static.append(col.sum() / max(sum(cost[m] for m in b) for b in balance(dict(zip(modes, last)), p)))
            free = [0.0] * p
            for m in sorted(modes, key=lambda m: -last[modes.index(m)]):
                free[free.index(min(free))] += cost[m]
            dynamic.append(col.sum() / max(free))
        print(f"{p} processes, no overhead, by the last cycle's times: dealt out once per cycle "
              f"{np.median(static):.2f}x median, as the processes become free {np.median(dynamic):.2f}x")
        for c in memories:                     # ProcessEvaluator's deal: longest first by the longest of the last c cycles
            free_c = []
            for k in range(1, pm.shape[1]):
                est = pm[:, max(0, k - c):k].max(axis=1)
                free = [0.0] * p
                for j in sorted(range(len(modes)), key=lambda j: -est[j]):
                    free[free.index(min(free))] += pm[j, k]
                free_c.append(pm[:, k].sum() / max(free))
            print(f"{p} processes, no overhead, dealt out as the processes become free, longest first by each mode's "
                  f"longest time of the last {c} cycles (cost_memory_cycles={c}): {np.median(free_c):.2f}x median")
    c_ser = np.median(cpu["serial (3 modes in turn)"])
    print("serial CPU time per cycle (process_time, less sensitive to the load than wall time), median: "
          + "; ".join(f"{k} {np.median(v) * 1e3:.2f} ms ({np.median(v) / c_ser:.2f}x serial)" for k, v in cpu.items()))
    for k, v in dispatch.items():
        d = np.array(v) * 1e3
        print(f"{k}: per-cycle dispatch cost (cycle wall time - the longest process's own planning time: the "
              f"shared-memory codec, the pipes' wake-ups, waiting for a core) median {np.median(d):.2f} ms, "
              f"p99 {np.percentile(d, 99):.2f} ms")
        ser_t = np.array(times["serial (3 modes in turn)"])
        tot = np.array([sum(c["busy_s"]) for c in phases[k]])
        top = np.array([max(c["busy_s"]) for c in phases[k]])
        print(f"{k}: the modes' own planning time, all processes together / serial's in the same cycle: median "
              f"{np.median(tot / ser_t):.2f}x (above 1: the processes slowed each other down, e.g. sharing a core "
              f"with the machine's other load); the longest process's / serial's: median {np.median(top / ser_t):.2f}x")
        ph = [c for c in phases[k] if c.get("woken_s")]
        if ph:                               # worker 1's part of it (perf_counter is one clock for all processes)
            parts = {"input written": [c["send_s"] for c in ph],
                     "worker 1 woken": [c["woken_s"][0] for c in ph],
                     "its answer written (after its modes)": [c["answered_s"][0] - c["woken_s"][0] - c["busy_s"][1]
                                                              for c in ph],
                     "its answer received": [c["received_s"][0] - max(c["answered_s"][0], c["own_s"]) for c in ph],
                     "the caller waiting for it": [max(0.0, c["received_s"][-1] - c["own_s"]) for c in ph],
                     "results read": [c["read_s"] for c in ph]}
            print(f"{k}, where it goes (median / p99 [ms]; 'received' counts from the later of its answer and the "
                  f"caller's own share): " + "; ".join(f"{n} {np.median(v) * 1e3:.3f} / {np.percentile(v, 99) * 1e3:.3f}"
                                                       for n, v in parts.items()))
    print("serial time per mode, median [ms]: " + ", ".join(f"{m} {np.median(pm[j]) * 1e3:.2f}" for j, m in enumerate(modes)))
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())
