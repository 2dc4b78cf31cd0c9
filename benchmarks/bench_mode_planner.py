"""Planner cycle time of the parallel walk/run/hop planner: serial vs worker processes, same run.

    python3 benchmarks/bench_mode_planner.py --cycles 60

Feeds the evaluators the same PlannerInputs (a pushed state, so the footstep/timing descent
runs, and an undisturbed one): serial without the within-cycle cache (`cycle_cache: false`, the
cycle before issue 9 part B), serial and worker processes with it; checks all three return
identical results bit for bit, and prints median / p99 of the cycle time and the ratios measured
in this run, with the load average.
"""
from __future__ import annotations

import argparse
import os
import time

import numpy as np

from mode_planner_node.modes import Step
from mode_planner_node.parallel import ProcessEvaluator, SerialEvaluator
from mode_planner_node.planner import PlannerInput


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


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cycles", type=int, default=60)
    a = ap.parse_args(argv)
    modes = ["walk", "run", "hop"]
    ins = inputs(a.cycles)
    base = SerialEvaluator(modes, {"cycle_cache": False})     # the cycle without the within-cycle cache
    ser = SerialEvaluator(modes)
    par = ProcessEvaluator(modes)
    try:
        for i in ins[:3]:                      # warm up all
            base.evaluate(i); ser.evaluate(i); par.evaluate(i)
        tb, ts, tp, same = [], [], [], True
        for i in ins:
            t0 = time.perf_counter(); rb = base.evaluate(i); tb.append(time.perf_counter() - t0)
            t0 = time.perf_counter(); rs = ser.evaluate(i); ts.append(time.perf_counter() - t0)
            t0 = time.perf_counter(); rp = par.evaluate(i); tp.append(time.perf_counter() - t0)
            for m in modes:
                same &= same_result(rs[m], rp[m]) and same_result(rs[m], rb[m])
    finally:
        par.close()
    tb, ts, tp = np.array(tb) * 1e3, np.array(ts) * 1e3, np.array(tp) * 1e3
    la = os.getloadavg()
    print(f"load average {la[0]:.2f} {la[1]:.2f} {la[2]:.2f}; {os.cpu_count()} CPUs; {a.cycles} cycles; "
          f"results identical (all three, bit for bit): {same}")
    print("| evaluator | median [ms] | p99 [ms] |\n|---|---|---|")
    print(f"| serial, cycle_cache off (before i9b) | {np.median(tb):.2f} | {np.percentile(tb, 99):.2f} |")
    print(f"| serial (3 modes in turn) | {np.median(ts):.2f} | {np.percentile(ts, 99):.2f} |")
    print(f"| 3 worker processes | {np.median(tp):.2f} | {np.percentile(tp, 99):.2f} |")
    print(f"cache speed-up (off/on, serial): median {np.median(tb) / np.median(ts):.2f}x, "
          f"p99 {np.percentile(tb, 99) / np.percentile(ts, 99):.2f}x")
    print(f"speed-up serial/parallel: median {np.median(ts) / np.median(tp):.2f}x, p99 {np.percentile(ts, 99) / np.percentile(tp, 99):.2f}x")
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())
