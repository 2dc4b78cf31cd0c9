"""The push experiments of seed 001 Section VI on the simulated NAO, in batch mode.

    python3 -m mode_planner_node.experiments --out results/mode_planner [--executor local:2]

1. forward push (+x) while stepping on the spot, ending at the end of the 4th step (VI-B);
2. lateral push (+y, right to left) while walking forward, early and late in a right
   single support (VI-C, Figs. 11-12);

each push starts in that phase of the variant's own unpushed run by default (--push-phase measured:
the run is the same until the push; (b) shortens its first step, so one nominal time would push
(b) and (c) in another phase than (a));

the force acts on the torso body at the paper's point by default (--push-point paper: the hip for
the forward push, the right shoulder for the lateral ones; torso_com = the torso's CoM, every figure
before issue 9 part D);

each for the variants (a) footsteps only, (b) footsteps + timing, (c) + mode switching: the largest
0.1 s impulse survived (no fall within 3 s, metrics.survived_impulse) in N s, N s/kg and
Δv/√(g z0) (metrics.impulse_figures). Plus: run and hop forced for 3 s on the spot, measured for
flight (metrics.flight_phases: both feet below 5 % m g for >= 20 ms) and for the knee/ankle torques
and speeds they asked of the motors. Runs fan out through nao_gait_nodes.evaluation.executor.make_executor.
Writes results.md, results.json and plots (step timeline with the selected mode per cycle and the
inclination, the capability map).
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from nao_gait_nodes.evaluation import metrics
from nao_gait_nodes.evaluation.executor import make_executor

from .config import load_config, model_mass_kg

VARIANTS = {
    "a": {"modify_timing": False, "mode_switching": False},          # footsteps only
    "b": {"mode_switching": False},                                   # + timing
    "c": {},                                                          # + mode switching
}
VARIANT_NAMES = {"a": "(a) footsteps", "b": "(b) + timing", "c": "(c) + mode switching"}


def push_times(cfg: dict, step_starts=None) -> dict:
    """Push start times [s] in the step phases of Section VI: the forward push ends with the 4th step,
    the lateral ones act early (0.01 s after its double support) and late (ending 0.01 s before its
    end) in the 5th step, a right single support (steps 1, 3, 5, ... support on the right foot).
    ``step_starts``: the start times of the run's steps 1, 2, ... (``step_starts_of``, from the same
    variant unpushed); None = the planner's nominal timeline (config): the first step starts at
    start_delay and lasts first_step_duration, the others step_duration. Variant (b) already
    shortens the first, weight-shifting step unpushed (0.6 -> 0.46 s, measured), so the nominal
    times put its lateral late push into the next, left single support."""
    if step_starts is None:
        t1 = float(cfg["start_delay_s"]) + float(cfg["first_step_duration_s"])
        T = float(cfg["step_duration_s"])
        step_starts = [float(cfg["start_delay_s"])] + [t1 + k * T for k in range(5)]
    if len(step_starts) < 6:
        raise ValueError(f"push_times needs the starts of steps 1-6, got {len(step_starts)}")
    s5, s6 = float(step_starts[4]), float(step_starts[5])     # step 5 (right support) runs [s5, s6)
    r = float(cfg["double_support_ratio"])
    d = metrics.PUSH_DURATION_S
    return {"forward_on_spot": s5 - d, "lateral_early": s5 + r * (s6 - s5) + 0.01, "lateral_late": s6 - d - 0.01}


def step_starts_of(history) -> list:
    """Start times [s] of the steps of a mode planner run, from its history (one entry per 20 ms
    cycle): the first entry starts step 1; a step period falling back to a lower one starts the next
    step, which began where the previous one's last committed duration T0 ended (exact, not rounded
    to the planner cycle)."""
    if not history:
        return []
    starts, prev = [float(history[0]["t_s"])], history[0]
    for h in history[1:]:
        if h["period"] < prev["period"]:
            starts.append(starts[-1] + float(prev["T0"]))
        prev = h
    return starts


def measured_push_time(scenario: str, variant: str, overrides=None, stabilizer_overrides=None, cfg=None):
    """(push start [s] in the scenario's step phase of this variant's own unpushed run, that run).
    The pushed run is the same as the unpushed one until the push (deterministic), so the push acts
    in the phase the experiment names whatever the timing modification did before it."""
    cfg = cfg or load_config(overrides or {})
    t_end = max(push_times(cfg).values()) + 0.8       # covers steps 1-6 with their durations up to step_T_max
    ref = run_one({"scenario": scenario, "variant": variant, "command": SCENARIOS[scenario]["command"],
                   "overrides": overrides or {}, "stabilizer_overrides": stabilizer_overrides or {}, "duration_s": t_end})
    if ref["fallen"] is not None:
        raise RuntimeError(f"{scenario} ({variant}) falls unpushed at {ref['fallen']:.2f} s")
    return push_times(cfg, step_starts_of(ref["history"]))[scenario], ref


PUSH_POINTS = ("torso_com", "hip", "shoulder", "paper")


def push_points() -> dict:
    """Where the push acts on the torso body, (x, y, z) in the torso frame [m] (None = its CoM,
    0.128 m above the hip pitch axis), from nao_v6_params.yaml links: ``hip`` on the hip pitch axis
    (HipOffsetZ below the torso frame), where the paper pushed ASIMO forward ("the robot's hip was
    pushed from the back", Section VI-B); ``shoulder`` the right shoulder joint (ShoulderOffsetY,
    ShoulderOffsetZ), where it pushed ASIMO sideways ("the robot's right shoulder was pushed from
    right to left", Fig. 11); ``torso_com`` the torso body's CoM (every figure before issue 9 part D)."""
    from nao_sim_bridge.config_util import load_yaml
    from nao_sim_bridge.model import PARAMS_YAML
    L = load_yaml(PARAMS_YAML)["links"]
    return {"torso_com": None, "hip": [0.0, 0.0, -float(L["HipOffsetZ"])],
            "shoulder": [0.0, -float(L["ShoulderOffsetY"]), float(L["ShoulderOffsetZ"])]}


def push_point_of(scenario: str, point: str) -> str:
    """``paper`` = the paper's point for the scenario: the hip for the forward push, the right
    shoulder for the lateral ones (Section VI); any other name is used as given."""
    if point not in PUSH_POINTS:
        raise ValueError(f"push point must be one of {PUSH_POINTS}, got {point!r}")
    if point == "paper":
        return "hip" if SCENARIOS[scenario]["axis"] == 0 else "shoulder"
    return point


SCENARIOS = {
    "forward_on_spot": {"command": [0.0, 0.0, 0.0], "axis": 0},
    "lateral_early": {"command": [0.05, 0.0, 0.0], "axis": 1},
    "lateral_late": {"command": [0.05, 0.0, 0.0], "axis": 1},
}


def run_one(task: dict) -> dict:
    """One batch run (picklable for the executor): task = {scenario, variant, impulse_Ns | mode}."""
    from nao_gait_nodes.evaluation.batch import run_scenario
    gc = {"parallel": False, **task.get("overrides", {}), **VARIANTS[task.get("variant", "c")]}
    if "fixed_mode" in task:
        gc.update(mode_switching=False, fixed_mode=task["fixed_mode"])
    sc = {"command": task["command"], "duration_s": task["duration_s"]}
    if task.get("impulse_Ns"):
        f = [0.0, 0.0, 0.0]
        f[task["axis"]] = task["impulse_Ns"] / metrics.PUSH_DURATION_S
        sc["push"] = {"t_s": task["push_t_s"], "body": "torso", "force_N": f, "duration_s": metrics.PUSH_DURATION_S,
                      "point_m": push_points()[push_point_of(task["scenario"], task.get("push_point", "torso_com"))]}
    log = run_scenario(sc, {"gait": "mode_planner", "gait_config": gc, "log_every_n": 10,
                            "stabilizer": dict(task.get("stabilizer_overrides") or {})})
    return {"task": task, "fallen": log.fallen, "t": log.t, "torso_rpy": log.torso_rpy, "com": log.com,
            "foot_force": log.foot_force, "effort": log.effort, "history": log.gait_history,
            "joint_vel": log.joint_vel, "q_cmd": log.q_cmd, "q_err": log.q_err, "servo_tau_s": log.servo_tau_s, "servo_w0": log.servo_w0,
            "l_sole": log.l_sole, "r_sole": log.r_sole, "l_sole_ref": log.l_sole_ref, "r_sole_ref": log.r_sole_ref,
            "support": log.support, "wall_s": log.wall_s,
            "scenario": log.scenario}


class _Log:            # what metrics.survived_impulse reads
    def __init__(self, r):
        self.fallen, self.scenario = r["fallen"], r["scenario"]


def sweep_task(args) -> dict:
    """survived_impulse for one (scenario, variant): impulses in increasing order, stop at a fall."""
    scen, var, impulses, t_push, mass, overrides, stab_overrides, *rest = args
    point = rest[0] if rest else "torso_com"
    runs = {}
    ref = None
    if t_push is None:       # the phase of this variant's own unpushed run (push_phase measured)
        t_push, ref = measured_push_time(scen, var, overrides, stab_overrides)

    def run_push(J):
        r = run_one({"scenario": scen, "variant": var, "impulse_Ns": J, "axis": SCENARIOS[scen]["axis"],
                     "command": SCENARIOS[scen]["command"], "push_t_s": t_push, "overrides": overrides,
                     "stabilizer_overrides": stab_overrides, "push_point": point,
                     "duration_s": t_push + metrics.PUSH_DURATION_S + metrics.SURVIVE_WINDOW_S + 0.05})
        runs[J] = r
        return _Log(r)
    res = metrics.survived_impulse(run_push, impulses, mass)
    best = res["impulse_Ns"]
    keep = runs.get(best) or (runs[min(runs)] if runs else None)
    dv = None
    if best > 0 and ref is None:   # the CoM velocity the survived push added (against the same run unpushed)
        ref = run_one({"scenario": scen, "variant": var, "command": SCENARIOS[scen]["command"], "overrides": overrides,
                       "stabilizer_overrides": stab_overrides, "duration_s": t_push + metrics.PUSH_DURATION_S + 0.05})
    if best > 0:
        dv = push_com_velocity_change(runs[best], ref, SCENARIOS[scen]["axis"], t_push)
    return {"scenario": scen, "variant": var, "push_t_s": t_push, **res, "example": keep, "dv_com_push_mps": dv,
            "first_fall": next((runs[J] for J, ok in res["tried"] if not ok), None)}


def _cli_impulses(text: str) -> list:
    """--impulses: finite, positive, increasing [N s] (the sweep stops at the first fall)."""
    try:
        vals = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise ValueError(f"--impulses must be comma-separated numbers [N s], got {text!r}") from None
    if not vals or not all(math.isfinite(v) and v > 0 for v in vals) or any(b <= a for a, b in zip(vals, vals[1:])):
        raise ValueError(f"--impulses must be finite, > 0 and increasing [N s], got {text!r}")
    return vals


def _cli_check(variants: str, executor: str) -> None:
    """--variants of VARIANTS, --executor a spec make_executor takes (checked before any run)."""
    bad = [v for v in variants.split(",") if v and v not in VARIANTS]
    if bad or not [v for v in variants.split(",") if v]:
        raise ValueError(f"unknown variant(s) {bad or variants!r}; choose from {','.join(VARIANTS)}")
    from nao_gait_nodes.evaluation.executor import check_spec
    check_spec(executor)


def parse_sets(planner_sets, stabilizer_sets):
    """``--set`` / ``--stabilizer-set`` KEY=YAML pairs -> (planner overrides, stabilizer overrides);
    a pair without ``=`` is a ValueError naming its option (nao_gait_nodes.evaluation.overrides)."""
    from nao_gait_nodes.evaluation.overrides import parse_sets as _parse
    return _parse(planner_sets, "--set"), _parse(stabilizer_sets, "--stabilizer-set")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="results/mode_planner", help="output folder (default results/mode_planner)")
    ap.add_argument("--executor", default="local", help="serial | local[:N] | ray[:ADDRESS] (default local)")
    ap.add_argument("--impulses", default="0.5,1,1.5,2,2.5,3,3.5,4,5",
                    help="comma-separated impulses tried in increasing order [N s] (default %(default)s)")
    ap.add_argument("--scenarios", default=",".join(SCENARIOS), help="comma-separated, of " + ",".join(SCENARIOS))
    ap.add_argument("--variants", default="a,b,c",
                    help="comma-separated, of a (footsteps), b (+ timing), c (+ mode switching) (default %(default)s)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=YAML",
                    help="planner config override for every run, e.g. --set swing_profile=smooth_trapezoid "
                         "(repeatable; top-level keys of config/mode_planner.yaml)")
    ap.add_argument("--stabilizer-set", action="append", default=[], metavar="KEY=YAML",
                    help="stabilizer config override for every run (nao_gait_nodes config/stabilizer.yaml, "
                         "on top of its per_gait mode_planner settings), e.g. --stabilizer-set swing_tilt_compensation=false")
    ap.add_argument("--push-point", default="paper", choices=PUSH_POINTS,
                    help="where the push acts on the torso: its CoM (0.128 m above the hip pitch axis), the hip pitch "
                         "axis, the right shoulder, or paper = the paper's point per experiment (forward: the hip, "
                         "lateral: the right shoulder) (default %(default)s)")
    ap.add_argument("--push-phase", default="measured", choices=("measured", "nominal"),
                    help="when the push starts: measured = in the named step phase of each variant's own unpushed "
                         "run (push_times of step_starts_of); nominal = on the planner's nominal step timeline, "
                         "the same time for every variant (every figure before issue 9 part E) (default %(default)s)")
    ap.add_argument("--no-flight", action="store_true", help="skip the forced run/hop flight runs")
    a = ap.parse_args(argv)
    try:
        overrides, stab_overrides = parse_sets(a.set, a.stabilizer_set)
    except ValueError as e:
        print(e, file=sys.stderr)
        return 2
    try:
        from nao_gait_nodes.control.stabilizer import stabilizer_config
        stabilizer_config(dict(stab_overrides, gait="mode_planner"))
    except (KeyError, ValueError) as e:
        print(f"--stabilizer-set: {e}", file=sys.stderr)
        return 2
    try:
        cfg = load_config(overrides)
    except ValueError as e:
        print(f"--set: {e}", file=sys.stderr)
        return 2
    mass = model_mass_kg()
    z0 = float(cfg["z0_m"])
    times = push_times(cfg)
    try:
        impulses = _cli_impulses(a.impulses)
        _cli_check(a.variants, a.executor)
    except ValueError as e:
        print(f"experiments: error: {e}", file=sys.stderr)
        return 2
    scens = [s for s in a.scenarios.split(",") if s]
    bad = [s for s in scens if s not in SCENARIOS]
    if bad:
        print(f"unknown scenario(s) {bad}; choose from {list(SCENARIOS)}", file=sys.stderr)
        return 2
    variants = [v for v in a.variants.split(",") if v]
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    tasks = [(s, v, impulses, times[s] if a.push_phase == "nominal" else None, mass, overrides, stab_overrides, a.push_point) for s in scens for v in variants]
    flight_tasks = [] if a.no_flight else [{"fixed_mode": m, "command": [0.0, 0.0, 0.0], "duration_s": 3.0,
                                            "overrides": overrides, "stabilizer_overrides": stab_overrides}
                                           for m in ("run", "hop")]
    t0 = time.time()
    progress = lambda d, n: print(f"  {d}/{n} done ({time.time() - t0:.0f} s)", flush=True)
    with make_executor(a.executor) as ex:
        print(f"{len(tasks)} impulse sweeps + {len(flight_tasks)} flight runs on {ex}", flush=True)
        sweeps = ex.map(sweep_task, tasks, progress=progress)
        flights = ex.map(run_one, flight_tasks, progress=progress)
    report = write_results(out, sweeps, flights, mass, z0, times, impulses, overrides, stab_overrides, a.push_point)
    print(report)
    return 0


def mode_switches(history) -> dict:
    """Mode changes of the selected mode over the cycles, and how many of them went between run
    and hop (the oscillation of seed 001 Fig. 11c)."""
    sel = [h["selected"] for h in history]
    ch = [(a, b) for a, b in zip(sel, sel[1:]) if a != b]
    return {"mode_changes": len(ch), "run_hop_switches": sum(1 for a, b in ch if {a, b} == {"run", "hop"}),
            "cycles_per_mode": {m: sel.count(m) for m in sorted(set(sel))}}


def push_com_velocity_change(run, unpushed, axis: int, t_push: float, window_s: float = 0.02) -> float:
    """The true CoM velocity the push added along ``axis`` [m/s]: the mean velocity over ``window_s``
    after the 0.1 s push ends, minus that of the same run without the push (``unpushed``: identical
    up to the push, so the gait's own sway cancels), from the logged simulator CoM. J/m if the
    whole impulse reached the CoM; less where the stance foot's ground reaction takes a share (a
    push low on the body), more where it pushes along (high above the CoM). It includes what the
    robot's own reaction during the 0.1 s did (a step shortened inside the push changes it)."""
    t_end = t_push + metrics.PUSH_DURATION_S

    def mean_v(r):
        t, c = np.asarray(r["t"], float), np.asarray(r["com"], float)[:, axis]
        if t[-1] < t_end + window_s:
            raise ValueError(f"run ends at {t[-1]:.3f} s, before {t_end + window_s:.3f} s (push end + window)")
        return (float(np.interp(t_end + window_s, t, c)) - float(np.interp(t_end, t, c))) / window_s
    return mean_v(run) - mean_v(unpushed)


def walk_cost_peaks(sweep) -> dict:
    """The walking plan's largest e_stability (eq. 23's e of walk, history e_walk) in the survived
    run at the largest impulse and in the first fallen run of a sweep, with that run's fall time:
    the measurement behind the jump gate (config jump_min_walk_cost)."""
    def peak(r):
        e = [h.get("e_walk", 0.0) for h in ((r or {}).get("history") or [])]
        return float(max(e)) if e else None
    ff = sweep.get("first_fall")
    return {"e_walk_max_survived": peak(sweep.get("example") if sweep["impulse_Ns"] > 0 else None),
            "e_walk_max_first_fall": peak(ff), "first_fall_t_s": None if ff is None else ff["fallen"]}


def _flight_summary(r, mass):
    """Flight phases (metrics.flight_phases) and where the servos limit (metrics.servo_saturation:
    the DC motor's torque-speed line of the run's servo model, per joint)."""
    from nao_sim_bridge import contract
    ph = metrics.flight_phases(r["t"], r["foot_force"], mass)
    sat = metrics.servo_saturation(r["effort"], r["joint_vel"], r["servo_tau_s"], r["servo_w0"],
                                   contract.JOINT_NAMES)
    by = {row["joint"]: row for row in sat}
    legs = [by[j] for j in ("LKneePitch", "LAnklePitch", "LHipPitch", "RKneePitch", "RAnklePitch", "RHipPitch")]
    return {"mode": r["task"]["fixed_mode"], "fallen": r["fallen"], "flights": ph,
            "n_flights": len(ph), "longest_flight_s": max((b - a for a, b in ph), default=0.0),
            "min_foot_force_sum_N": float(np.min(np.asarray(r["foot_force"]).sum(axis=1))),
            "servo_saturation": sat[:6], "leg_pitch_saturation": legs}


def write_results(out: Path, sweeps, flights, mass, z0, times, impulses, overrides=None, stab_overrides=None,
                  push_point: str = "torso_com") -> str:
    from . import experiment_plots
    rows = []
    table = ["| experiment | variant | survived impulse [N s] | [N s/kg] | Δv/√(g z0) | tried (impulse: survived) | "
             "modes selected at the survived impulse (cycles) | mode changes (run<->hop) | "
             "max e_walk survived / first fall (fell at [s]) | measured Δv_CoM over the push [m/s] (÷ J/m) |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for s in sweeps:
        fig = metrics.impulse_figures(s["impulse_Ns"], mass, z0)
        tried = ", ".join(f"{J:g}:{'y' if ok else 'n'}" for J, ok in s["tried"])
        table.append(f"| {s['scenario']} (push at {s.get('push_t_s', times[s['scenario']]):.2f} s, {push_point_of(s['scenario'], push_point)}) | {VARIANT_NAMES[s['variant']]} | "
                     f"{fig['impulse_Ns']:.2f} | {fig['impulse_Ns_per_kg']:.3f} | {fig['dv_per_sqrt_gz0']:.3f} | {tried} | "
                     + "{mc} | {n} ({rh}) | {ew} | {dv} |")
        hist = (s["example"] or {}).get("history") or []
        modes = sorted({h["selected"] for h in hist})
        rows.append({"scenario": s["scenario"], "variant": s["variant"], **fig, "tried": s["tried"],
                     "push_t_s": s.get("push_t_s", times[s["scenario"]]), "push_point": push_point_of(s["scenario"], push_point),
                     "modes_selected": modes, **mode_switches(hist),
                     **walk_cost_peaks(s)})
        sw = rows[-1]
        sw["dv_com_push_mps"] = s.get("dv_com_push_mps")
        fmt = lambda v: "-" if v is None else f"{v:.3g}"
        ew = (f"{fmt(sw['e_walk_max_survived'])} / {fmt(sw['e_walk_max_first_fall'])}"
              + (f" ({sw['first_fall_t_s']:.2f})" if sw["first_fall_t_s"] is not None else ""))
        table[-1] = table[-1].format(mc=", ".join(f"{m} {n}" for m, n in sw["cycles_per_mode"].items()) or "-",
                                     n=sw["mode_changes"], rh=sw["run_hop_switches"], ew=ew,
                                     dv="-" if sw["dv_com_push_mps"] is None else
                                     f"{sw['dv_com_push_mps']:.3f} ({sw['dv_com_push_mps'] / (s['impulse_Ns'] / mass):.2f})")
    fl = [_flight_summary(r, mass) for r in flights]
    ftab = ["| forced mode (3 s on the spot) | fell at [s] | flights ≥ 20 ms | longest [s] | min Σ foot force [N] | "
            "most saturated joints (share at torque line / at speed; peak τ/τ_s, ω/ω_0) |", "|---|---|---|---|---|---|"]
    for f in fl:
        top = "; ".join(f"{x['joint']} {x['torque_sat']:.2f}/{x['speed_sat']:.2f} ({x['peak_torque_ratio']:.2f}, "
                        f"{x['peak_speed_ratio']:.2f})" for x in f["servo_saturation"][:3])
        ftab.append(f"| {f['mode']} | {f['fallen'] if f['fallen'] is not None else 'no fall'} | {f['n_flights']} | "
                    f"{f['longest_flight_s']:.3f} | {f['min_foot_force_sum_N']:.2f} | {top} |")
    (out / "results.json").write_text(json.dumps({"mass_kg": mass, "z0_m": z0, "sweeps": rows, "flight": fl,
                                                  "impulses_tried_Ns": impulses, "push_point": push_point,
                                                  "push_points_torso_frame_m": push_points(),
                                                  "config_overrides": overrides or {},
                                                  "stabilizer_overrides": stab_overrides or {}}, indent=1, default=float))
    experiment_plots.timeline(out / "timeline.png", sweeps, mass)
    experiment_plots.capability_map(out / "capability_map.png", rows)
    text = "\n".join(["# Mode planner push experiments (seed 001 Section VI), batch mode", "",
                      f"NAO model mass {mass:.3f} kg, z0 {z0} m; ASIMO: 28 N s = 0.58 N s/kg forward, "
                      "10-14 N s lateral.", "",
                      f"Push point (--push-point {push_point}; in the torso frame [m], None = the torso CoM): "
                      + ", ".join(f"{k} {v}" for k, v in push_points().items()), "",
                      f"Planner config overrides: {overrides}" if overrides else "Planner config: defaults", "",
                      f"Stabilizer config overrides: {stab_overrides}" if stab_overrides else "Stabilizer config: defaults", ""] + table + ["", "Flight (DESIGN §7):", ""] + ftab + [""])
    (out / "results.md").write_text(text)
    return text


if __name__ == "__main__":
    sys.exit(main())
