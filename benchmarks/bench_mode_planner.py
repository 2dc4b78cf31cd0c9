"""Planner cycle time of the parallel walk/run/hop planner: serial vs worker processes, same run.

    python3 benchmarks/bench_mode_planner.py --cycles 60

Feeds both evaluators the same PlannerInputs (a pushed state, so the footstep/timing descent
runs, and an undisturbed one), checks they return identical results, and prints median / p99 of
the cycle time and the ratio serial/parallel measured in this run, with the load average.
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


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cycles", type=int, default=60)
    a = ap.parse_args(argv)
    modes = ["walk", "run", "hop"]
    ins = inputs(a.cycles)
    ser = SerialEvaluator(modes)
    par = ProcessEvaluator(modes)
    try:
        for i in ins[:3]:                      # warm up both
            ser.evaluate(i); par.evaluate(i)
        ts, tp, same = [], [], True
        for i in ins:
            t0 = time.perf_counter(); rs = ser.evaluate(i); ts.append(time.perf_counter() - t0)
            t0 = time.perf_counter(); rp = par.evaluate(i); tp.append(time.perf_counter() - t0)
            for m in modes:
                same &= rs[m].e_stability == rp[m].e_stability and np.array_equal(rs[m].com, rp[m].com)
    finally:
        par.close()
    ts, tp = np.array(ts) * 1e3, np.array(tp) * 1e3
    la = os.getloadavg()
    print(f"load average {la[0]:.2f} {la[1]:.2f} {la[2]:.2f}; {os.cpu_count()} CPUs; {a.cycles} cycles; results identical: {same}")
    print("| evaluator | median [ms] | p99 [ms] |\n|---|---|---|")
    print(f"| serial (3 modes in turn) | {np.median(ts):.2f} | {np.percentile(ts, 99):.2f} |")
    print(f"| 3 worker processes | {np.median(tp):.2f} | {np.percentile(tp, 99):.2f} |")
    print(f"speed-up serial/parallel: median {np.median(ts) / np.median(tp):.2f}x, p99 {np.percentile(ts, 99) / np.percentile(tp, 99):.2f}x")


if __name__ == "__main__":
    main()
