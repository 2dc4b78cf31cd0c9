"""The measured figures, exactly as DESIGN.md §7 defines them (ROS-free).

All functions take plain arrays (or a :class:`nao_gait_nodes.evaluation.batch.WalkLog`, whose fields
have these names): ``t`` [s], ``torso_pos`` (n, 3) [m], ``torso_rpy`` (n, 3) [rad],
``com`` (n, 3) [m], ``com_vel`` (n, 3) [m/s]. Ground truth is fine here: these are evaluation
figures, never used for control.
"""
from __future__ import annotations

import math
from typing import Callable, Iterable, Optional

import numpy as np

#: DESIGN.md §7 constants
STEADY_START_S = 2.0        # walking speed / swing: the steady window starts 2 s after the start
FALL_TORSO_Z_M = 0.2        # fall: torso height below 0.2 m ...
FALL_TILT_DEG = 45.0        # ... or tilt above 45 deg
REJECT_VEL_TOL_MPS = 0.05   # disturbance rejection: cycle-mean CoM velocity within 0.05 m/s of the pre-push mean ...
REJECT_TILT_DEG = 1.0       # ... and cycle-mean tilt within 1 deg of the pre-push mean, both for one cycle
REJECT_PRE_S = 1.0          # ... the pre-push means over the 1 s before the push
CYCLE_TOLERANCE = 0.05      # CoM swinging offset: only where the measured cycle is within 5 % of 0.4 s
THESIS_CYCLE_S = 0.4        # the thesis's step duration 0.2 s: a gait cycle (two steps) of 0.4 s
SURVIVE_WINDOW_S = 3.0      # survived impulse: no fall within 3 s
PUSH_DURATION_S = 0.1       # survived impulse: a 0.1 s push
FLIGHT_LOAD_FRACTION = 0.05  # flight: both feet's FSR sums below 5 % of m g ...
FLIGHT_MIN_S = 0.02          # ... for at least 20 ms
# Thermal (continuous-torque) report: the RMS torque over a sliding window of this length [s]
# against the motor's continuous torque at the joint. ASSUMPTION: NAO_FACTS gives no thermal time
# constant for the DS6 motors; maxon's catalogues give a winding time constant of the order of
# 10 s for coreless motors of this size (16-22 mm) and a motor time constant of minutes. The
# winding's is the shorter, hence the binding one within a 20 s run; 10 s is taken as its order.
THERMAL_WINDOW_S = 10.0
G_MPS2 = 9.81


def tilt_rad(torso_rpy) -> np.ndarray:
    """Angle between the torso z axis and the vertical, from roll/pitch: acos(cos r · cos p)."""
    rpy = np.atleast_2d(np.asarray(torso_rpy, dtype=float))
    return np.arccos(np.clip(np.cos(rpy[:, 0]) * np.cos(rpy[:, 1]), -1.0, 1.0))


def _steady(t, t_start):
    t = np.asarray(t, dtype=float)
    m = t >= t[0] + t_start
    if m.sum() < 2:
        raise ValueError(f"no steady window: the run ({t[-1] - t[0]:.2f} s) is shorter than "
                         f"{t_start} s plus two samples")
    return m


def walking_speed(t, torso_pos, command, t_start: float = STEADY_START_S) -> float:
    """Torso displacement along the commanded direction over [start + 2 s, end] / duration [m/s].

    command: (vx, vy[, wz]); its horizontal direction is used (ValueError if it is zero)."""
    d = np.asarray(command, dtype=float)[:2]
    n = float(np.hypot(*d))
    if n == 0.0:
        raise ValueError("walking speed needs a non-zero commanded direction")
    m = _steady(t, t_start)
    t = np.asarray(t, float)[m]
    p = np.asarray(torso_pos, float)[m, :2]
    return float((p[-1] - p[0]) @ (d / n) / (t[-1] - t[0]))


def moving_mean(t, x, window_s: float) -> np.ndarray:
    """Centred moving average of x over window_s (shrinking at the ends)."""
    t = np.asarray(t, float)
    x = np.asarray(x, float)
    c = np.concatenate([[0.0], np.cumsum(x)])
    lo = np.searchsorted(t, t - window_s / 2, side="left")
    hi = np.searchsorted(t, t + window_s / 2, side="right")
    return (c[hi] - c[lo]) / (hi - lo)


def fell(torso_pos, torso_rpy) -> np.ndarray:
    """Per sample: torso height below 0.2 m or tilt above 45 deg."""
    z = np.atleast_2d(np.asarray(torso_pos, float))[:, 2]
    return (z < FALL_TORSO_Z_M) | (tilt_rad(torso_rpy) > math.radians(FALL_TILT_DEG))


def fall_time(t, torso_pos, torso_rpy) -> Optional[float]:
    """First time of a fall (DESIGN §7), or None."""
    f = fell(torso_pos, torso_rpy)
    return float(np.asarray(t)[np.argmax(f)]) if f.any() else None


def trailing_mean(t, x, window_s: float) -> np.ndarray:
    """Mean of x over the window_s before each sample (shrinking at the start): "averaged over one
    cycle" that has just ended."""
    t = np.asarray(t, float)
    x = np.asarray(x, float)
    c = np.concatenate([[0.0], np.cumsum(x)])
    lo = np.searchsorted(t, t - window_s, side="right")
    hi = np.arange(1, len(t) + 1)
    lo = np.minimum(lo, hi - 1)
    return (c[hi] - c[lo]) / (hi - lo)


def gait_cycle_s(t, com, t_start: float = STEADY_START_S, detrend_s: float = 2.0,
                 max_cycle_s: float = 2.0, peak_fraction: float = 0.8,
                 min_correlation: float = 0.3, min_sway_m: float = 0.0005) -> Optional[float]:
    """The measured gait cycle (two steps, DESIGN §7) [s]: the lag of the first autocorrelation
    peak of the lateral (world y) CoM in steady walking (from t_start), after removing its drift
    (moving mean over detrend_s; half of that is dropped at both ends). The first local maximum
    after the first zero crossing that reaches peak_fraction of the highest within max_cycle_s is
    taken (multiples of the cycle correlate about as well). None if there is no periodic sway
    (the detrended sway's standard deviation is below min_sway_m [m], or that peak's normalised
    autocorrelation is below min_correlation)."""
    t = np.asarray(t, float)
    m = t >= t[0] + t_start
    if m.sum() < 10:
        return None
    tt = t[m]
    y = np.asarray(com, float)[m, 1]
    x = y - moving_mean(tt, y, detrend_s)
    keep = (tt >= tt[0] + detrend_s / 2) & (tt <= tt[-1] - detrend_s / 2)
    x = x[keep]
    dt = float(np.median(np.diff(tt)))
    n = len(x)
    if n < 10:
        return None
    x = x - x.mean()
    if x.std() < min_sway_m:
        return None
    ac = np.correlate(x, x, mode="full")[n - 1:]
    if ac[0] <= 0:
        return None
    ac = ac / (ac[0] * (n - np.arange(n)) / n)       # unbiased, normalised to ac[0] = 1
    neg = np.flatnonzero(ac < 0)
    hi = min(n - 1, int(round(max_cycle_s / dt)))
    if not len(neg) or int(neg[0]) >= hi:
        return None
    lo = int(neg[0])
    seg = ac[lo:hi + 1]
    peaks = [i for i in range(1, len(seg) - 1) if seg[i] >= seg[i - 1] and seg[i] >= seg[i + 1]
             and seg[i] >= peak_fraction * seg.max()]
    if not peaks or seg[peaks[0]] < min_correlation:
        return None
    k = lo + peaks[0]
    a, b, c = ac[k - 1], ac[k], ac[k + 1]             # parabolic refinement of the peak
    den = a - 2 * b + c
    return float((k + (0.5 * (a - c) / den if den != 0 else 0.0)) * dt)


def gait_cycles(t, com, cycle_s: float, t_start: float = STEADY_START_S):
    """The individual gait cycles of steady walking: [(t_begin, t_end), ...] between consecutive
    upward crossings of the lateral (world y) CoM through its moving mean over ``cycle_s``
    (the measured cycle, :func:`gait_cycle_s`). Crossings closer than half a cycle are merged
    (the first one is kept), so servo chatter near the mean does not split a cycle."""
    t = np.asarray(t, float)
    m = t >= t[0] + t_start
    tt = t[m]
    y = np.asarray(com, float)[m, 1]
    if len(tt) < 3:
        return []
    e = y - moving_mean(tt, y, cycle_s)
    k = (tt >= tt[0] + cycle_s / 2) & (tt <= tt[-1] - cycle_s / 2)
    idx = np.flatnonzero(k[1:] & k[:-1] & (e[:-1] < 0) & (e[1:] >= 0)) + 1
    ups = []
    for i in idx:
        if not ups or tt[i] - ups[-1] >= 0.5 * cycle_s:
            ups.append(float(tt[i]))
    return list(zip(ups[:-1], ups[1:]))


def com_swing_per_cycle(t, com, command=(1.0, 0.0), cycle_config: Optional[dict] = None,
                        nominal_cycle_s: float = THESIS_CYCLE_S, t_start: float = STEADY_START_S) -> dict:
    """CoM swinging offset (DESIGN §7): for each measured gait cycle of steady walking, half the
    peak-to-peak of the lateral CoM about its mean over that cycle; the median over the cycles and
    the largest. Lateral = perpendicular to the commanded direction (world y for forward walking
    and standing). ``realised``: the measured cycle is within 5 % of ``nominal_cycle_s`` (0.4 s,
    the thesis's step duration 0.2 s); the thesis's figure is ``offset_m`` only then (else None:
    the step was not realised; ``median_m`` is still given).

    Returns {"cycle_s" (autocorrelation), "cycles" (count), "cycle_median_s" (per-cycle
    durations), "median_m", "max_m", "realised", "offset_m"}; values None where no cycle was found."""
    out = {"cycle_s": None, "cycles": 0, "cycle_median_s": None, "median_m": None, "max_m": None,
           "realised": False, "offset_m": None}
    t = np.asarray(t, float)
    com = np.asarray(com, float)
    if len(t) < 10:
        return out
    cyc = gait_cycle_s(t, com, t_start=t_start, **(cycle_config or {}))
    out["cycle_s"] = cyc
    if cyc is None:
        return out
    d = np.asarray(command, dtype=float)[:2]
    n = float(np.hypot(*d))
    u = d / n if n > 0 else np.array([1.0, 0.0])
    lat = com[:, :2] @ np.array([-u[1], u[0]])
    offs, durs = [], []
    for a, b in gait_cycles(t, com, cyc, t_start):
        k = (t >= a) & (t < b)
        if k.sum() < 3:
            continue
        offs.append(0.5 * (lat[k].max() - lat[k].min()))
        durs.append(b - a)
    if not offs:
        return out
    out.update(cycles=len(offs), cycle_median_s=float(np.median(durs)), median_m=float(np.median(offs)),
               max_m=float(np.max(offs)))
    out["realised"] = bool(abs(cyc - nominal_cycle_s) <= CYCLE_TOLERANCE * nominal_cycle_s)
    out["offset_m"] = out["median_m"] if out["realised"] else None
    return out


def drift(t, torso_pos, torso_rpy, command, t_start: float = STEADY_START_S) -> dict:
    """Drift (DESIGN §7) of a run: the torso's displacement perpendicular to the commanded
    direction divided by the distance walked along it [cm per m] (straight commands only, else
    None), and the heading change over the run [deg] minus the commanded turn (wz x duration).
    Position and heading at either end = the torso's averaged over the first / last 0.5 s (the
    torso sways and wobbles in yaw every step); the commanded turn is taken over the same span.
    The ratio needs a run that reaches steady walking (at least ``t_start``, the 2 s steady start of
    the walking speed): over a shorter run the robot has walked a few centimetres, mostly its first
    step, and the ratio is noise (a 1 s run printed hundreds of cm per m "over 0.00 m"); there
    ``drift_cm_per_m`` is None, the displacements are still given.
    Returns {"along_m", "perp_m", "drift_cm_per_m", "heading_change_deg"}."""
    t = np.asarray(t, float)
    p = np.asarray(torso_pos, float)[:, :2]
    yaw = np.unwrap(np.asarray(torso_rpy, float)[:, 2])
    cmd = np.asarray(command, float)
    wz = float(cmd[2]) if len(cmd) > 2 else 0.0
    w = 0.5
    first, last = t <= t[0] + w, t >= t[-1] - w
    dpsi = float(yaw[last].mean() - yaw[first].mean()) - wz * float(t[last].mean() - t[first].mean())
    out = {"along_m": None, "perp_m": None, "drift_cm_per_m": None, "heading_change_deg": math.degrees(dpsi)}
    n = float(np.hypot(*cmd[:2]))
    if n > 0 and wz == 0.0:
        u = cmd[:2] / n
        dp = p[last].mean(axis=0) - p[first].mean(axis=0)
        along, perp = float(dp @ u), float(dp @ np.array([-u[1], u[0]]))
        out.update(along_m=along, perp_m=perp,
                   drift_cm_per_m=100.0 * abs(perp) / along if along > 0 and t[-1] - t[0] >= t_start else None)
    return out


def disturbance_rejection_time(t, com_vel, torso_rpy, push_t_s: float, push_end_s: float, cycle_s: float,
                               pre_s: float = REJECT_PRE_S) -> Optional[float]:
    """Disturbance rejection time (DESIGN §7) [s]: from the end of the push until the CoM velocity
    averaged over one measured gait cycle (``cycle_s``) is within 0.05 m/s of its mean over the
    ``pre_s`` (1 s) before the push, and the torso tilt averaged over one cycle is within 1 deg of
    its pre-push mean, and both stay so for one cycle. The averages are over the cycle that ends
    at each instant. None if that never happens before the run ends, or there is no pre-push
    stretch."""
    t = np.asarray(t, float)
    pre = (t >= push_t_s - pre_s) & (t < push_t_s)
    if pre.sum() < 2 or not (cycle_s and cycle_s > 0):
        return None
    v = np.asarray(com_vel, float)[:, :2]
    tilt = tilt_rad(torso_rpy)
    v_ref, tilt_ref = v[pre].mean(axis=0), tilt[pre].mean()
    vm = np.column_stack([trailing_mean(t, v[:, i], cycle_s) for i in range(2)])
    tm = trailing_mean(t, tilt, cycle_s)
    ok = (np.linalg.norm(vm - v_ref, axis=1) <= REJECT_VEL_TOL_MPS) & \
         (np.abs(tm - tilt_ref) <= math.radians(REJECT_TILT_DEG))
    start = None
    for i in np.flatnonzero(t >= push_end_s):
        if ok[i]:
            if start is None:
                start = t[i]
            if t[i] - start >= cycle_s:
                return float(start - push_end_s)
        else:
            start = None
    return None


def flight_phases(t, foot_force, mass_kg: float) -> list:
    """DESIGN §7 flight: the intervals (t_start, t_end) [s] where both feet's FSR sums
    (``foot_force`` (n, 2) [N]) are below 5 % of m g for at least 20 ms."""
    t = np.asarray(t, float)
    f = np.asarray(foot_force, float)
    air = np.all(f < FLIGHT_LOAD_FRACTION * mass_kg * G_MPS2, axis=1)
    out, start = [], None
    for i in range(len(t)):
        if air[i] and start is None:
            start = t[i]
        if start is not None and (not air[i] or i == len(t) - 1):
            end = t[i]
            if end - start >= FLIGHT_MIN_S - 1e-9:
                out.append((float(start), float(end)))
            start = None
    return out


def impulse_figures(impulse_Ns: float, mass_kg: float, com_height_m: float) -> dict:
    """A push impulse as N s, N s/kg and the size-free Δv/√(g z0) (Δv = impulse/m; DESIGN §7/§9)."""
    dv = impulse_Ns / mass_kg
    return {"impulse_Ns": impulse_Ns, "impulse_Ns_per_kg": dv,
            "dv_per_sqrt_gz0": dv / math.sqrt(G_MPS2 * com_height_m)}


def survived_impulse(run_push: Callable[[float], object], impulses_Ns: Iterable[float],
                     mass_kg: float) -> dict:
    """The largest push impulse with no fall within 3 s of the push (DESIGN §7).

    run_push(impulse_Ns) runs one scenario with a 0.1 s push of force impulse/0.1 s (at a stated
    gait phase and direction, chosen by the caller) and returns an object with ``fallen``
    (first fall time or None) and ``scenario['push']['t_s']``. impulses_Ns are tried in
    increasing order; the search stops at the first fall.
    Returns {"impulse_Ns", "impulse_Ns_per_kg", "tried": [(impulse, survived), ...]}."""
    if mass_kg <= 0:
        raise ValueError("mass_kg must be > 0")
    best, tried = 0.0, []
    for J in sorted(float(j) for j in impulses_Ns):
        log = run_push(J)
        t_push = float(log.scenario["push"]["t_s"])
        ok = log.fallen is None or log.fallen > t_push + PUSH_DURATION_S + SURVIVE_WINDOW_S
        tried.append((J, bool(ok)))
        if not ok:
            break
        best = J
    return {"impulse_Ns": best, "impulse_Ns_per_kg": best / mass_kg, "tried": tried}


def servo_saturation(effort, joint_vel, tau_s, w_0, names, torque_share: float = 0.98,
                     speed_share: float = 0.95) -> list:
    """Where the servos limit a run: per joint, the share of samples at the torque ceiling of the
    DC motor's line (|tau| >= torque_share x tau_s (1 -/+ w / w_0) in the direction of the
    torque, the force range sim.py sets each step) and at the speed limit (|w| >= speed_share x
    w_0), and the peaks |tau| / tau_s and |w| / w_0. effort, joint_vel: (n, J); tau_s, w_0: (J,).
    Returns rows {"joint", "torque_sat", "speed_sat", "peak_torque_ratio", "peak_speed_ratio"}
    sorted by torque_sat + speed_sat, largest first."""
    tau = np.asarray(effort, float)
    w = np.asarray(joint_vel, float)
    ts = np.asarray(tau_s, float)
    w0 = np.asarray(w_0, float)
    if tau.shape != w.shape or tau.shape[1:] != ts.shape or ts.shape != w0.shape:
        raise ValueError("servo_saturation: effort/joint_vel (n, J) and tau_s/w_0 (J,) must agree")
    up = ts * np.clip(1.0 - w / w0, 0.0, 1.0)
    lo = ts * np.clip(1.0 + w / w0, 0.0, 1.0)
    at_torque = ((tau > 0) & (tau >= torque_share * up)) | ((tau < 0) & (-tau >= torque_share * lo))
    at_speed = np.abs(w) >= speed_share * w0
    rows = [{"joint": n, "torque_sat": float(at_torque[:, j].mean()), "speed_sat": float(at_speed[:, j].mean()),
             "peak_torque_ratio": float(np.abs(tau[:, j]).max() / ts[j]),
             "peak_speed_ratio": float(np.abs(w[:, j]).max() / w0[j])} for j, n in enumerate(names)]
    return sorted(rows, key=lambda r: -(r["torque_sat"] + r["speed_sat"]))


def thermal_load(t, effort, tau_cont, names, window_s: float = THERMAL_WINDOW_S) -> list:
    """Continuous-torque (thermal) load per joint: the RMS torque over the whole run and the
    largest RMS over a sliding window of window_s (the whole run where it is shorter), against
    tau_cont, the motor's continuous torque at the joint (model/motors.py: continuous torque x
    gear ratio x the gear efficiency eta of the servo model; nan where the model has none).
    Time-weighted (t need not be evenly sampled). t: (n,); effort: (n, J); tau_cont: (J,).
    Returns rows {"joint", "rms_Nm", "window_rms_Nm", "tau_cont_Nm", "ratio" (window_rms /
    tau_cont), "window_s"} sorted by ratio, largest first (nan ratios last)."""
    t = np.asarray(t, float)
    tau = np.asarray(effort, float)
    tc = np.asarray(tau_cont, float)
    if tau.ndim != 2 or tau.shape[0] != t.shape[0] or tau.shape[1:] != tc.shape or len(names) != tc.shape[0]:
        raise ValueError("thermal_load: t (n,), effort (n, J), tau_cont (J,) and names (J) must agree")
    if len(t) < 2 or not window_s > 0:
        raise ValueError("thermal_load: needs >= 2 samples and window_s > 0")
    dt = np.diff(t)
    if np.any(dt <= 0):
        raise ValueError("thermal_load: t must increase")
    e = 0.5 * (tau[1:] ** 2 + tau[:-1] ** 2) * dt[:, None]          # trapezoid energy per interval
    E = np.vstack([np.zeros((1, tau.shape[1])), np.cumsum(e, axis=0)])
    span = float(t[-1] - t[0])
    w = min(float(window_s), span)
    j = np.searchsorted(t, t + w - 1e-12)                             # window [t_i, t_i + w]
    ok = j < len(t)
    i0 = np.nonzero(ok)[0]
    win = (E[j[ok]] - E[i0]) / (t[j[ok]] - t[i0])[:, None] if len(i0) else (E[-1:] / span)
    rms = np.sqrt(E[-1] / span)
    wrms = np.sqrt(np.max(win, axis=0))
    rows = [{"joint": n, "rms_Nm": float(rms[k]), "window_rms_Nm": float(wrms[k]), "tau_cont_Nm": float(tc[k]),
             "ratio": float(wrms[k] / tc[k]) if np.isfinite(tc[k]) and tc[k] > 0 else float("nan"), "window_s": w}
            for k, n in enumerate(names)]
    return sorted(rows, key=lambda r: -r["ratio"] if np.isfinite(r["ratio"]) else np.inf)


def servo_report_lines(t, effort, joint_vel, tau_s, w_0, tau_cont, names, top: int = 3,
                       window_s: float = THERMAL_WINDOW_S) -> list:
    """The servo lines every report prints (run.sh's bag_report, the scenario runner): the top
    joints of servo_saturation and of thermal_load. Reports only; nothing is enforced."""
    sat = servo_saturation(effort, joint_vel, tau_s, w_0, names)[:top]
    th = thermal_load(t, effort, tau_cont, names, window_s)[:top]
    return ["servo saturation (share of samples at the DC line's torque / 95 % speed): " + ", ".join(
                f"{r['joint']} {100 * r['torque_sat']:.1f} % / {100 * r['speed_sat']:.1f} %" for r in sat),
            f"thermal: largest {th[0]['window_s']:.1f} s RMS torque"
            + (f" (the whole run: shorter than the {window_s:g} s window)" if th[0]["window_s"] < window_s else "")
            + " / continuous torque at the joint: " + ", ".join(
                f"{r['joint']} {r['window_rms_Nm']:.2f} / {r['tau_cont_Nm']:.2f} N m = {r['ratio']:.2f}"
                + (" (ABOVE)" if r["ratio"] > 1 else "") for r in th)]


def run_figures(t, torso_pos, torso_rpy, com, command, step_duration_s: float) -> dict:
    """A run's walking figures for the reports (run.sh's bag_report, the batch runner's command
    line): ``speed_mps`` (moving commands only; None when shorter than the steady start), the
    :func:`drift` keys and ``swing`` (:func:`com_swing_per_cycle` against the nominal cycle
    2 x step_duration_s)."""
    cmd = np.zeros(3)
    c = np.asarray(command, dtype=float).reshape(-1)
    cmd[:len(c)] = c
    out = {}
    moving = bool(np.hypot(*cmd[:2]) > 0)
    if moving:
        try:
            out["speed_mps"] = walking_speed(t, torso_pos, cmd)
        except ValueError:          # shorter than the 2 s steady start
            out["speed_mps"] = None
    out.update(drift(t, torso_pos, torso_rpy, cmd))
    out["swing"] = com_swing_per_cycle(t, com, cmd if moving else (1.0, 0.0), nominal_cycle_s=2 * step_duration_s)
    return out


def report_lines(r: dict, command, step_duration_s: float) -> list:
    """The text every run report prints (run.sh's bag_report, ``python -m
    nao_gait_nodes.evaluation.batch``): ``r`` = :func:`run_figures` plus ``sim_s``, ``fell`` (and
    optionally ``fall_time_s``), ``pushes`` and ``servo_lines``."""
    cmd = np.asarray(command, dtype=float).reshape(-1)
    fell = "no fall"
    if r["fell"]:
        fell = "FELL" + (f" at {r['fall_time_s']:.2f} s" if r.get("fall_time_s") is not None else "")
    out = [f"run: {r['sim_s']:.2f} s of sim time, {fell}, {r['pushes']} push(es)"]
    if "speed_mps" in r:
        sp = "— (run shorter than the 2 s steady start)" if r["speed_mps"] is None else f"{100 * r['speed_mps']:.2f} cm/s"
        out.append(f"walking speed along the command: {sp} (commanded {100 * float(np.hypot(*cmd[:2])):.1f} cm/s)")
    if r["drift_cm_per_m"] is not None:
        out.append(f"drift: {r['drift_cm_per_m']:.2f} cm per m walked ({100 * r['perp_m']:+.1f} cm over "
                   f"{r['along_m']:.2f} m), heading change {r['heading_change_deg']:+.2f} deg")
    elif r.get("along_m") is not None:
        out.append(f"drift: — (run shorter than the 2 s steady start; {100 * r['perp_m']:+.1f} cm across over "
                   f"{r['along_m']:.2f} m), heading change {r['heading_change_deg']:+.2f} deg")
    else:
        out.append(f"heading change beyond the command: {r['heading_change_deg']:+.2f} deg")
    sw = r["swing"]
    if sw["median_m"] is None:
        out.append("CoM swinging offset: — (no periodic sway found after the 2 s steady start)")
    else:
        nominal = 2 * step_duration_s
        out.append(f"CoM swinging offset: {1000 * sw['median_m']:.2f} mm median, {1000 * sw['max_m']:.2f} mm max over "
                   f"{sw['cycles']} measured cycles of {sw['cycle_s']:.3f} s "
                   f"({'within' if sw['realised'] else 'NOT within'} 5 % of {nominal:.2f} s"
                   f"{'' if sw['realised'] else ': the step was not realised, not the thesis figure'})")
    return out + list(r.get("servo_lines", []))


def summary(log, step_duration_s: Optional[float] = None) -> dict:
    """Walking speed, drift, CoM swing per measured cycle and fall for a WalkLog of a constant command."""
    out = {"fallen": log.fallen, "sim_s": log.sim_s, "wall_s": log.wall_s,
           "real_time_factor": log.sim_s / log.wall_s if log.wall_s > 0 else float("nan")}
    T = step_duration_s if step_duration_s else 0.5 * THESIS_CYCLE_S
    out["speed_mps"] = None
    if len(log.t) > 1:
        f = run_figures(log.t, log.torso_pos, log.torso_rpy, log.com, log.command, T)
        out["speed_mps"] = f.pop("speed_mps", None)
        sw = f.pop("swing")
        out.update(f)                                  # the drift keys
    else:
        sw = com_swing_per_cycle(log.t, log.com, nominal_cycle_s=2 * T)   # no cycle: the empty figure
    out.update({f"swing_{k}": v for k, v in sw.items()})
    return out
