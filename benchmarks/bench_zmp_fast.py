"""ZMP preview at the thesis's forward speed (25.73 cm/s, commanded at t = 0): fall time, speed and
metrics.servo_saturation (top joints) per variant. Usage: python3 benchmarks/bench_zmp_fast.py
[--duration 20] [--vx 0.2573] [--variants default handoff ...]"""
from __future__ import annotations

import argparse
import sys

from nao_gait_nodes import metrics
from nao_gait_nodes.batch import run_scenario
from nao_sim_bridge import contract

VARIANTS = {   # name: (gait_config overrides, stabilizer overrides)
    "default": ({}, {}),
    "handoff": ({"use_virtual_torque": True}, {"virtual_model": "handoff", "virtual_torque_gain": 0.25}),
    "step_0.25s": ({"footsteps": {"step_duration_s": 0.25}}, {}),
    "step_0.35s": ({"footsteps": {"step_duration_s": 0.35}}, {}),
    "step_0.4s": ({"footsteps": {"step_duration_s": 0.4}}, {}),
    "step_0.35s_x0.1": ({"footsteps": {"step_duration_s": 0.35, "max_step_x_m": 0.10}}, {}),
}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--vx", type=float, default=0.2573)
    ap.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=list(VARIANTS))
    a = ap.parse_args(argv)
    for name in a.variants:
        g, s = VARIANTS[name]
        log = run_scenario({"command": [a.vx, 0.0, 0.0], "duration_s": a.duration},
                           {"gait": "zmp_preview", "gait_config": g, "stabilizer": s})
        m = metrics.summary(log)
        sat = metrics.servo_saturation(log.effort, log.joint_vel, log.servo_tau_s, log.servo_w0,
                                       contract.JOINT_NAMES)[:3]
        top = ", ".join(f"{r['joint']} τ {100 * r['torque_sat']:.0f} % w {100 * r['speed_sat']:.0f} %" for r in sat)
        fell = f"fell at {log.sim_s:.2f} s" if log.fallen else "no fall"
        sp = m["speed_mps"]
        print(f"{name}: {fell}, speed {'n/a' if sp is None else f'{100 * sp:.2f} cm/s'}; {top}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
