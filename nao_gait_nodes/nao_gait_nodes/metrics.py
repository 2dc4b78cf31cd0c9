"""The measured figures, exactly as DESIGN.md §7 defines them (ROS-free).

All functions take plain arrays (or a :class:`nao_gait_nodes.batch.WalkLog`, whose fields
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
REJECT_VEL_TOL_MPS = 0.05   # disturbance rejection: |v_com - v_cmd| <= 0.05 m/s ...
REJECT_TILT_DEG = 2.0       # ... and tilt below 2 deg ...
REJECT_HOLD_S = 0.5         # ... for 0.5 s
SURVIVE_WINDOW_S = 3.0      # survived impulse: no fall within 3 s
PUSH_DURATION_S = 0.1       # survived impulse: a 0.1 s push
FLIGHT_LOAD_FRACTION = 0.05  # flight: both feet's FSR sums below 5 % of m g ...
FLIGHT_MIN_S = 0.02          # ... for at least 20 ms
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


def com_swing_offset(t, com, command=(1.0, 0.0), window_s: float = 0.4,
                     t_start: float = STEADY_START_S) -> float:
    """Half the peak-to-peak lateral CoM excursion about its moving mean in steady walking [m].

    Lateral = perpendicular to the commanded direction (y for forward walking, x for sideward).
    window_s: the moving-mean window, one gait cycle (two steps; 0.4 s at the thesis's step
    duration 0.2 s)."""
    d = np.asarray(command, dtype=float)[:2]
    n = float(np.hypot(*d))
    u = d / n if n > 0 else np.array([1.0, 0.0])
    lat = np.array([-u[1], u[0]])
    m = _steady(t, t_start)
    tt = np.asarray(t, float)[m]
    y = np.asarray(com, float)[m, :2] @ lat
    e = y - moving_mean(tt, y, window_s)
    # drop half a window at both ends, where the moving mean is one-sided
    k = (tt >= tt[0] + window_s / 2) & (tt <= tt[-1] - window_s / 2)
    if k.sum() < 2:
        raise ValueError("steady window shorter than the moving-mean window")
    return float(0.5 * (e[k].max() - e[k].min()))


def fell(torso_pos, torso_rpy) -> np.ndarray:
    """Per sample: torso height below 0.2 m or tilt above 45 deg."""
    z = np.atleast_2d(np.asarray(torso_pos, float))[:, 2]
    return (z < FALL_TORSO_Z_M) | (tilt_rad(torso_rpy) > math.radians(FALL_TILT_DEG))


def fall_time(t, torso_pos, torso_rpy) -> Optional[float]:
    """First time of a fall (DESIGN §7), or None."""
    f = fell(torso_pos, torso_rpy)
    return float(np.asarray(t)[np.argmax(f)]) if f.any() else None


def disturbance_rejection_time(t, com_vel, torso_rpy, push_end_s: float, command,
                               smooth_window_s: float = 0.0) -> Optional[float]:
    """From the end of a push until the CoM velocity stays within 0.05 m/s of the commanded
    velocity and the torso tilt below 2 deg for 0.5 s [s]; None if that never happens.

    smooth_window_s: optional moving mean of the CoM velocity (0 = the raw velocity, the
    definition as written; walking sways the CoM, so pass one gait cycle when walking)."""
    t = np.asarray(t, float)
    v = np.asarray(com_vel, float)[:, :2]
    if smooth_window_s > 0:
        v = np.column_stack([moving_mean(t, v[:, i], smooth_window_s) for i in range(2)])
    cmd = np.asarray(command, float)[:2]
    ok = (np.linalg.norm(v - cmd, axis=1) <= REJECT_VEL_TOL_MPS) & \
         (tilt_rad(torso_rpy) < math.radians(REJECT_TILT_DEG))
    start = None
    for i in np.flatnonzero(t >= push_end_s):
        if ok[i]:
            if start is None:
                start = t[i]
            if t[i] - start >= REJECT_HOLD_S:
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


def summary(log, step_duration_s: Optional[float] = None) -> dict:
    """Walking speed, CoM swing offset and fall for a WalkLog of a constant command."""
    out = {"fallen": log.fallen, "sim_s": log.sim_s, "wall_s": log.wall_s,
           "real_time_factor": log.sim_s / log.wall_s if log.wall_s > 0 else float("nan")}
    moving = np.hypot(*log.command[:2]) > 0
    try:
        if moving:
            out["speed_mps"] = walking_speed(log.t, log.torso_pos, log.command)
        if step_duration_s:
            out["com_swing_offset_m"] = com_swing_offset(
                log.t, log.com, log.command if moving else (1.0, 0.0), window_s=2 * step_duration_s)
    except ValueError:            # too short (e.g. it fell early): no steady window
        out.setdefault("speed_mps", None)
        out.setdefault("com_swing_offset_m", None)
    return out
