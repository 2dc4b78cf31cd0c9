"""The mode planner's virtual torque: counted twice? Unpushed walking check per setting (issue 9 part C).

With ``stabilizer.virtual_model: local`` the stabilizer integrates its own desired-model correction δc
and the mode planner also applies the mean τ_virt above ``virtual_torque_deadband_Nm`` (eq. 12): above
the deadband the torque displaces the model twice. Settings (planner overrides, stabilizer overrides):
``default`` (both), ``handoff`` (stabilizer virtual_model handoff: δc = 0, only the torque it cannot
realise about the plan ZMP clamped into the sole is handed on), ``no_virt`` (planner
use_virtual_torque false: only δc), ``handoff_db0.5_1`` / ``handoff_db0`` (handoff, deadband
[0.5, 1.0] / [0, 0] N m).
Per setting: 8 s batch from t = 0 at 0.2 m/s forward and on the spot (vx 0), the figures of
metrics.summary and |τ_virt| (the stabilizer's, every logged sample after 1 s) median / p99 / max.
The push figures come from ``python3 -m mode_planner_node.experiments --push-point torso_com`` with the same overrides
(README "The parallel walk/run/hop planner", "Virtual torque counted twice?").
Usage: python3 benchmarks/bench_mode_planner_virtual.py [--settings default handoff ...] [--duration 8]"""
from __future__ import annotations

import argparse

import numpy as np

SETTINGS = {"default": ({}, {}),
            "handoff": ({}, {"virtual_model": "handoff"}),
            "no_virt": ({"use_virtual_torque": False}, {}),
            "handoff_db0.5_1": ({"virtual_torque_deadband_Nm": [0.5, 1.0]}, {"virtual_model": "handoff"}),
            "handoff_db0": ({"virtual_torque_deadband_Nm": [0.0, 0.0]}, {"virtual_model": "handoff"})}


def main(argv=None) -> int:
    from nao_gait_nodes.evaluation import metrics
    from nao_gait_nodes.evaluation.batch import run_scenario
    from nao_gait_nodes.evaluation.scenarios import default_step_duration
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--settings", nargs="+", default=list(SETTINGS), choices=list(SETTINGS))
    ap.add_argument("--duration", type=float, default=8.0, help="sim seconds per run (default %(default)s)")
    ap.add_argument("--vx", type=float, nargs="+", default=[0.2, 0.0], help="forward commands [m/s]")
    a = ap.parse_args(argv)
    print("| setting | vx [m/s] | fell at [s] | speed [m/s] | drift [cm/m] | |τ_virt| x median/p99/max [N m] | y |")
    print("|---|---|---|---|---|---|---|")
    for name in a.settings:
        gc, st = SETTINGS[name]
        for vx in a.vx:
            log = run_scenario({"command": [vx, 0.0, 0.0], "duration_s": a.duration},
                               {"gait": "mode_planner", "gait_config": gc, "stabilizer": st})
            s = metrics.summary(log, step_duration_s=default_step_duration("mode_planner"))
            tv = np.abs(np.asarray(log.tau_virt)[np.asarray(log.t) > 1.0])
            f = ["/".join(f"{v:.2f}" for v in (np.median(tv[:, i]), np.percentile(tv[:, i], 99), tv[:, i].max()))
                 for i in (0, 1)]
            fmt = lambda v, p: "-" if v is None else f"{v:.{p}f}"   # noqa: E731
            print(f"| {name} | {vx} | {s['fallen'] or 'no fall'} | {fmt(s['speed_mps'], 3)} | "
                  f"{fmt(s['drift_cm_per_m'], 2)} | {f[0]} | {f[1]} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
