"""The heading hold's yaw swing and the ZMP preview's forward-speed shortfall, traced to the contact
(issue 8, part p8y). Batch runs from t = 0, per gait and per contact impedance d (sim.yaml
``contact.impedance_d``; 0.95 is the default), with the heading hold and line hold as configured.

Per run it prints:
* ``heading``: metrics.drift's heading change over the run [deg] (minus the commanded turn) and
  the drift [cm/m] (straight runs);
* ``swing``: the heading error of the 0.5 s trailing means of the torso yaw against the commanded
  heading psi_0 + wz t, over [1 s, end]: RMS and max |.| [deg] (the figure p8z called "±2-3 deg");
* ``unloaded``: the plan's single-support phases in which the support sole carried less than half
  the robot's weight on average over the phase's first quarter (the post-landing bounce), and the
  mean |yaw change| of the support sole over those first quarters [deg];
* ``slip``: the support sole's displacement along its own yaw over each single support [mm, mean]
  and the forward progress per step, measured against planned (single-support means of the
  support sole, along the sole yaw) -- where ZMP preview's ~1.8 % of the thesis speed goes.

Usage: python3 benchmarks/bench_heading_contact.py [--gaits zmp_preview lipm3d walk2014]
       [--runs fwd side turn fast] [--impedance-d 0.95 0.1] [--heading JSON] [--stabilizer JSON] [--gait-config JSON] [--turn-wz 0.15] [--duration 20] [--jobs 2]
fwd / side = the scenario runner's forward / sideward commands (config/scenarios.yaml), turn = 0.1
m/s with 0.15 rad/s, fast = the thesis's forward speed (scenarios forward_thesis).
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from concurrent.futures import ProcessPoolExecutor

import numpy as np

GAITS = ("zmp_preview", "lipm3d", "walk2014")
RUNS = ("fwd", "side", "turn", "fast")
TURN_VX_MPS, TURN_WZ_RADPS = 0.1, 0.15         # the turning run, 20 s (at 0.3 rad/s, the start test's
                                               # rate, ZMP preview falls at 10.25 s and Walk2014 at 6.45 s)
UNLOADED_SHARE = 0.5                           # "unloaded": support force < this share of m g


def command_of(gait: str, run: str, turn_wz: float = TURN_WZ_RADPS) -> list:
    from nao_gait_nodes.gaits.footsteps import load_config
    sc = load_config("scenarios")
    if run == "fwd":
        return [float(sc["commands"][gait]["forward"]), 0.0, 0.0]
    if run == "side":
        return [0.0, float(sc["commands"][gait]["sideward"]), 0.0]
    if run == "turn":
        return [TURN_VX_MPS, 0.0, float(turn_wz)]
    if run == "fast":
        return [float(sc["scenarios"]["forward_thesis"]["commands"][gait]), 0.0, 0.0]
    raise ValueError(f"run must be one of {RUNS}, got {run!r}")


def single_supports(sup: np.ndarray) -> list:
    """(first, end, side) index ranges of the plan's single-support phases (side +1 left, -1 right)."""
    out, i = [], 0
    while i < len(sup):
        if sup[i] != 0:
            j = i
            while j < len(sup) and sup[j] == sup[i]:
                j += 1
            out.append((i, j, int(sup[i])))
            i = j
        else:
            i += 1
    return out


def figures(log, command, t_from_s: float = 2.0) -> dict:
    from nao_gait_nodes.evaluation import metrics
    t = log.t
    cmd = np.asarray(command, float)
    dr = metrics.drift(t, log.torso_pos, log.torso_rpy, cmd)
    yaw = np.unwrap(log.torso_rpy[:, 2])
    ref = yaw[0] + cmd[2] * (t - t[0])
    c = np.concatenate([[0.0], np.cumsum(yaw - ref)])
    lo = np.searchsorted(t, t - 0.5, side="right")
    err = np.degrees((c[np.arange(1, len(t) + 1)] - c[lo]) / (np.arange(1, len(t) + 1) - lo))
    m = t >= 1.0
    mg = float(np.nanmedian(log.foot_force[t < 0.25].sum(axis=1)))
    n_unl, yaw_unl, slip, fwd_m, fwd_p, P, Q = 0, [], [], [], [], [], []
    for i, j, s in single_supports(log.support):
        if t[i] < t_from_s or j >= len(t):
            continue
        k = 0 if s == 1 else 1
        sole, sole_ref = (log.l_sole, log.l_sole_ref) if s == 1 else (log.r_sole, log.r_sole_ref)
        q = i + max(1, (j - i) // 4)
        if log.foot_force[i:q, k].mean() < UNLOADED_SHARE * mg:
            n_unl += 1
            yaw_unl.append(abs(math.degrees(sole[q, 3] - sole[i, 3])))
        y = sole[i:j, 3].mean()
        dxy = sole[j - 1, :2] - sole[i, :2]
        slip.append(dxy[0] * math.cos(y) + dxy[1] * math.sin(y))
        P.append((sole[i:j, :2].mean(axis=0), y))
        Q.append((sole_ref[i:j, :2].mean(axis=0), sole_ref[i:j, 3].mean()))
    for (a, ya), (b, yb) in zip(P[:-1], P[1:]):
        yy = 0.5 * (ya + yb)
        fwd_m.append((b - a) @ np.array([math.cos(yy), math.sin(yy)]))
    for (a, ya), (b, yb) in zip(Q[:-1], Q[1:]):
        yy = 0.5 * (ya + yb)
        fwd_p.append((b - a) @ np.array([math.cos(yy), math.sin(yy)]))
    phases = max(len(slip), 1)
    return {"fallen": log.fallen, "heading_deg": dr["heading_change_deg"], "drift_cm_per_m": dr["drift_cm_per_m"],
            "swing_rms_deg": float(np.sqrt(np.mean(err[m] ** 2))), "swing_max_deg": float(np.abs(err[m]).max()),
            "unloaded": f"{n_unl}/{phases}", "unloaded_yaw_deg": float(np.mean(yaw_unl)) if yaw_unl else 0.0,
            "slip_mm": 1e3 * float(np.mean(slip)) if slip else float("nan"),
            "fwd_step_mm": 1e3 * float(np.mean(fwd_m)) if fwd_m else float("nan"),
            "fwd_step_plan_mm": 1e3 * float(np.mean(fwd_p)) if fwd_p else float("nan")}


def one(task):
    gait, run, d, duration, heading, turn_wz, stab, gait_cfg = task
    from nao_gait_nodes.evaluation.batch import run_scenario
    cmd = command_of(gait, run, turn_wz)
    cfg = {"gait": gait, "heading_hold": heading, "stabilizer": stab}
    if gait_cfg:
        cfg["gait_config"] = gait_cfg
    if d is not None:
        cfg["sim"] = {"contact": {"impedance_d": d}}
    log = run_scenario({"command": cmd, "duration_s": duration}, cfg)
    return gait, run, d, cmd, figures(log, cmd)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("--gaits", nargs="+", choices=GAITS, default=list(GAITS))
    ap.add_argument("--runs", nargs="+", choices=RUNS, default=["fwd", "side", "turn"])
    ap.add_argument("--impedance-d", nargs="+", type=float, default=[0.95],
                    help="contact impedances d to compare (sim.yaml contact.impedance_d; default 0.95)")
    ap.add_argument("--heading", type=json.loads, default={},
                    help='heading_hold overrides for every run, JSON, e.g. \'{"integral_time_s": 3.0}\'')
    ap.add_argument("--stabilizer", type=json.loads, default={},
                    help='stabilizer overrides for every run, JSON, e.g. \'{"swing_tilt_compensation": false}\'')
    ap.add_argument("--gait-config", type=json.loads, default={},
                    help='gait config overrides for every run, JSON, e.g. \'{"use_virtual_torque": false}\'')
    ap.add_argument("--turn-wz", type=float, default=TURN_WZ_RADPS,
                    help=f"turn rate of the turn run [rad/s] (default {TURN_WZ_RADPS})")
    ap.add_argument("--duration", type=float, default=20.0, help="seconds per run (default 20)")
    ap.add_argument("--jobs", type=int, default=1, help="parallel batch runs (the machine is shared)")
    a = ap.parse_args(argv)
    for d in a.impedance_d:
        if not (0.0 < d < 1.0):
            ap.error(f"--impedance-d must be in (0, 1), got {d}")
    if a.duration <= 2.0 or a.jobs < 1:
        ap.error("--duration must be > 2 s and --jobs >= 1")
    if not all(isinstance(x, dict) for x in (a.heading, a.stabilizer, a.gait_config)):
        ap.error("--heading, --stabilizer and --gait-config must be JSON objects")
    tasks = [(g, r, d, a.duration, a.heading, a.turn_wz, a.stabilizer, a.gait_config) for d in a.impedance_d for g in a.gaits for r in a.runs]
    print(f"{len(tasks)} runs of {a.duration:g} s, {a.jobs} at a time", file=sys.stderr, flush=True)
    with ProcessPoolExecutor(max_workers=a.jobs) as ex:
        for n, (g, r, d, cmd, f) in enumerate(ex.map(one, tasks), 1):
            fell = f"fell {f['fallen']:.2f} s" if f["fallen"] is not None else "no fall"
            drift = "" if f["drift_cm_per_m"] is None else f", drift {f['drift_cm_per_m']:.2f} cm/m"
            print(f"[{n}/{len(tasks)}] {g:12s} {r:5s} d={d:g} cmd={cmd}: {fell}; heading {f['heading_deg']:+.2f} deg{drift}; "
                  f"swing rms {f['swing_rms_deg']:.2f} max {f['swing_max_deg']:.2f} deg; unloaded {f['unloaded']} "
                  f"(yaw {f['unloaded_yaw_deg']:.2f} deg); slip {f['slip_mm']:+.2f} mm/support; "
                  f"step {f['fwd_step_mm']:.2f} of {f['fwd_step_plan_mm']:.2f} mm", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
