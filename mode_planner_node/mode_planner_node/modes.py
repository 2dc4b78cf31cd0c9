"""Locomotion modes walk / run / hop (seed 001, Sections IV-A and V-A, Fig. 5) and the gait
timeline they define: CoM height and its acceleration, desired ZMP, support polygons, contact.

A *step* i has a support foot (side +1 left / -1 right, pose f_i = x, y) that carries the robot
for its duration T_i; at its end the next support foot lands at f_{i+1}:

* walk: [double support r_ds T | single support]; the ZMP moves linearly from the previous support
  to f_i in double support and stays at f_i (+ zmp offset) in single support; z constant;
* run:  [support T - T_f | flight T_f]; the other foot lands next (alternating);
* hop:  [support T - T_f | flight T_f]; the *same* foot lands again (hopping on the support leg).

CoM height (the "acceleration in height for COG ... heuristically determined"): every support
part takes (z, z_dot) from its touch-down value to (z0, v_to) at its end with a two-piece constant
z_dd (solved exactly, :func:`two_piece_height`); v_to = g T_f / 2 when a flight follows, else 0.
In flight z_dd = -g (ballistic). For walking this gives z_dd = 0; for a steady run the constant
z_dd = g T_f / (T - T_f). Preparing a jump from walking mid-step (Section V-C) is the same rule
applied to the remaining support time.

Footsteps (Fig. 5): f = v_des + v_offset,i; per-mode limits are a box around the nominal place in
the support frame (world axes: this planner does not turn), :func:`footstep_box`.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import List, Optional, Sequence

import numpy as np

CONTACT_NONE, CONTACT_SINGLE, CONTACT_DOUBLE = 0, 1, 2


@dataclass(frozen=True)
class ModeLimits:
    """The per-mode settings of config `mode.<name>`."""
    name: str
    flight_s: float
    double_support_ratio: float
    step_T_min_s: float
    step_T_max_s: float
    step_x_min_m: float
    step_x_max_m: float
    step_y_out_m: float
    step_y_in_m: float

    @property
    def jumps(self) -> bool:
        return self.flight_s > 0

    @property
    def alternates(self) -> bool:
        """walk/run land the other foot; hop lands the same foot."""
        return self.name != "hop"


def mode_limits(cfg: dict, name: str) -> ModeLimits:
    m = cfg["mode"][name]
    lim = ModeLimits(name=name, **{k: float(m[k]) for k in (
        "flight_s", "double_support_ratio", "step_T_min_s", "step_T_max_s", "step_x_min_m",
        "step_x_max_m", "step_y_out_m", "step_y_in_m")})
    if not (0 < lim.step_T_min_s <= lim.step_T_max_s) or lim.flight_s >= lim.step_T_min_s:
        raise ValueError(f"mode {name}: need 0 < step_T_min_s <= step_T_max_s and flight_s < step_T_min_s")
    return lim


@dataclass
class Step:
    """Step i: ``side`` supports at ``pose`` (x, y) from ``t_start`` for ``T`` seconds in ``mode``.
    ``zmp_from``: where the walking double support starts the ZMP (the previous support point)."""
    side: int
    pose: np.ndarray
    t_start: float
    T: float
    mode: str
    zmp_from: np.ndarray
    ds_ratio: Optional[float] = None     # walking double-support ratio of this step (None: the mode's)

    @property
    def t_end(self) -> float:
        return self.t_start + self.T


def two_piece_height(z_s: float, v_s: float, z_e: float, v_e: float, T: float):
    """(a1, a2): z_dd = a1 on the first half of [0, T], a2 on the second, taking (z_s, v_s) to
    (z_e, v_e) exactly (two linear equations of the double integrator)."""
    h = 0.5 * T
    # v_e = v_s + (a1 + a2) h ;  z_e = z_s + 2 v_s h + 1.5 a1 h^2 + 0.5 a2 h^2
    s = (v_e - v_s) / h
    a1 = ((z_e - z_s - 2.0 * v_s * h) / (h * h) - 0.5 * s)
    return a1, s - a1


@dataclass
class Timeline:
    """Samples k = 0..n-1 at t_now + k dt (every array (n,) or (n, 2))."""
    t: np.ndarray
    z: np.ndarray
    z_dd: np.ndarray
    p_des: np.ndarray          # desired ZMP (world x, y)
    box_lo: np.ndarray         # support polygon as a world box (x_min, y_min); NaN in flight
    box_hi: np.ndarray
    contact: np.ndarray        # CONTACT_NONE / SINGLE / DOUBLE
    step_of: np.ndarray        # index of the step each sample belongs to
    k_start: np.ndarray        # sample index of each step's start (len steps + 1, last = end)
    z_end: float
    v_end: float


def foot_box(pose, side: int, sole: dict, margin: float):
    """World box (lo, hi) of a sole at ``pose`` (x, y; yaw 0), outline from nao_v6_params `sole`."""
    x0, x1 = sole["heel_x"] + margin, sole["toe_x"] - margin
    if side > 0:
        y0, y1 = sole["inner_y"] + margin, sole["outer_y"] - margin
    else:
        y0, y1 = -sole["outer_y"] + margin, -sole["inner_y"] - margin
    p = np.asarray(pose, float)
    return np.array([p[0] + x0, p[1] + y0]), np.array([p[0] + x1, p[1] + y1])


@dataclass
class TimelineSkeleton:
    """The part of a :class:`Timeline` that depends on the steps' timing and modes only, not on
    their poses: sample bounds, height profile, contact and per-step blend weights. The footstep
    descent of one cycle changes poses only, so its candidates share one skeleton."""
    k_start: np.ndarray
    t: np.ndarray
    z: np.ndarray
    z_dd: np.ndarray
    contact: np.ndarray
    step_of: np.ndarray
    z_end: float
    v_end: float
    parts: list                # per step: (ka, kb, kf, ds mask or None, ZMP blend a or None)


def timing_key(steps: Sequence[Step]) -> tuple:
    """What :func:`timeline_skeleton` reads from the steps (for caching it within a cycle)."""
    return tuple((s.t_start, s.T, s.mode, s.ds_ratio) for s in steps)


def timeline_skeleton(steps: Sequence[Step], limits: dict, t_now: float, z_now: float, zd_now: float,
                      cfg: dict) -> TimelineSkeleton:
    """The pose-free part of :func:`build_timeline` (same arguments but the sole and other_pose)."""
    dt = float(cfg["sample_dt_s"])
    g = float(cfg["g_mps2"])
    z0 = float(cfg["z0_m"])
    k_bounds = [0]
    for s in steps:
        k_bounds.append(max(k_bounds[-1] + 1, int(round((s.t_end - t_now) / dt))))
    n = k_bounds[-1]
    t = t_now + dt * np.arange(n)
    z = np.empty(n); z_dd = np.empty(n)
    contact = np.empty(n, dtype=int); step_of = np.empty(n, dtype=int)
    zc, vc = float(z_now), float(zd_now)
    parts = []
    for i, s in enumerate(steps):
        lim = limits[s.mode]
        ka, kb = k_bounds[i], k_bounds[i + 1]
        step_of[ka:kb] = i
        # flight at the end of a jumping step, kept whole (it cannot be shortened once airborne)
        n_fl = int(round(lim.flight_s / dt)) if lim.jumps else 0
        n_fl = min(n_fl, kb - ka - 1) if kb - ka > 1 else 0
        kf = kb - n_fl
        # sample time of each sample relative to the step start (step 0 may have begun before t_now)
        tau = t[ka:kb] - s.t_start
        # support part [ka, kf): height from (zc, vc) to (z0, v_to); flight [kf, kb): ballistic
        v_to = 0.5 * g * n_fl * dt if n_fl else 0.0
        Ts = (kf - ka) * dt
        if kf > ka:
            a1, a2 = two_piece_height(zc, vc, z0, v_to, Ts)
            j = np.arange(kf - ka)
            zdd_s = np.where(j < 0.5 * (kf - ka), a1, a2)
            # a support part of a few samples asks for an unbounded z_dd (MEASURED: -159 m/s^2 and
            # z = 0.87 m in a hop plan 20 ms before its take-off); the legs give at most this
            zmax = cfg.get("max_height_accel_mps2")
            if zmax is not None:
                zdd_s = np.clip(zdd_s, -float(zmax), float(zmax))
            z_dd[ka:kf] = zdd_s
            # exact double integration of the piecewise-constant acceleration (sample start values)
            vv = vc + np.concatenate([[0.0], np.cumsum(zdd_s * dt)])
            zz = zc + np.concatenate([[0.0], np.cumsum(vv[:-1] * dt + 0.5 * zdd_s * dt * dt)])
            z[ka:kf] = zz[:-1]
            zc, vc = float(zz[-1]), float(vv[-1])
        if kb > kf:
            j = np.arange(kb - kf) * dt
            z_dd[kf:kb] = -g
            z[kf:kb] = zc + vc * j - 0.5 * g * j * j
            T_fl = (kb - kf) * dt
            zc, vc = zc + vc * T_fl - 0.5 * g * T_fl * T_fl, vc - g * T_fl
        r_ds = lim.double_support_ratio if s.ds_ratio is None else s.ds_ratio
        if lim.name == "walk" and r_ds > 0:
            T_ds = r_ds * s.T
            ds = tau < T_ds
            a = np.clip(tau / T_ds, 0.0, 1.0)[:, None]
            contact[ka:kb] = np.where(ds, CONTACT_DOUBLE, CONTACT_SINGLE)
        else:
            ds, a = None, None
            contact[ka:kb] = CONTACT_SINGLE
        if kb > kf:
            contact[kf:kb] = CONTACT_NONE
        parts.append((ka, kb, kf, ds, a))
    return TimelineSkeleton(k_start=np.array(k_bounds), t=t, z=z, z_dd=z_dd, contact=contact,
                            step_of=step_of, z_end=zc, v_end=vc, parts=parts)


def build_timeline(steps: Sequence[Step], limits: dict, t_now: float, z_now: float, zd_now: float,
                   cfg: dict, sole: dict, other_pose: np.ndarray,
                   skeleton: Optional[TimelineSkeleton] = None) -> Timeline:
    """Sample the gait of ``steps`` (the first one running at ``t_now``) every ``sample_dt_s``.

    limits: mode name -> ModeLimits; other_pose: the non-supporting foot's pose at t_now (the
    walking double support of step 0 spans it). ``skeleton``: :func:`timeline_skeleton` of the
    same steps' timing (:func:`timing_key`), when already computed (it is not copied: read-only)."""
    sk = timeline_skeleton(steps, limits, t_now, z_now, zd_now, cfg) if skeleton is None else skeleton
    margin = float(cfg["polygon_margin_m"])
    zoff = np.array([float(cfg["zmp_offset_x_m"]), 0.0])
    n = len(sk.t)
    p = np.empty((n, 2))
    lo = np.full((n, 2), np.nan); hi = np.full((n, 2), np.nan)
    prev_pose = np.asarray(other_pose, float)
    prev_side = -steps[0].side
    for s, (ka, kb, kf, ds, a) in zip(steps, sk.parts):
        # ZMP and support polygon
        target = s.pose + zoff
        blo, bhi = foot_box(s.pose, s.side, sole, margin)
        if ds is not None:
            p[ka:kb] = s.zmp_from + a * (target - s.zmp_from)
            olo, ohi = foot_box(prev_pose, prev_side, sole, margin)
            lo[ka:kb] = np.where(ds[:, None], np.minimum(blo, olo), blo)
            hi[ka:kb] = np.where(ds[:, None], np.maximum(bhi, ohi), bhi)
        else:
            p[ka:kb] = target
            lo[ka:kb] = blo
            hi[ka:kb] = bhi
        if kb > kf:
            lo[kf:kb] = np.nan
            hi[kf:kb] = np.nan
        prev_pose, prev_side = s.pose, s.side
    return Timeline(t=sk.t, z=sk.z, z_dd=sk.z_dd, p_des=p, box_lo=lo, box_hi=hi, contact=sk.contact,
                    step_of=sk.step_of, k_start=sk.k_start, z_end=sk.z_end, v_end=sk.v_end)


def nominal_steps(first: Step, n_steps: int, v_des_xy, modes: Sequence[str], limits: dict,
                  cfg: dict, T_nominal: Optional[Sequence[float]] = None) -> List[Step]:
    """The command's steps from the running step ``first`` (Fig. 5): the walking frame advances
    v_des T per step; the landing foot goes to frame + v_offset (the other foot for walk/run,
    the same one after a hop step). ``modes[i]`` is the mode of step i (i >= 1; step 0 keeps its own)."""
    half = 0.5 * float(cfg["foot_spacing_y_m"])
    zoff = np.array([float(cfg["zmp_offset_x_m"]), 0.0])
    steps = [first]
    frame = first.pose - np.array([0.0, first.side * half])
    v = np.asarray(v_des_xy, float)
    for i in range(1, n_steps):
        prev = steps[-1]
        mode = modes[i]
        frame = frame + v * prev.T
        # the foot landing at the end of step i-1: the other one after walk/run, the same after a hop
        side = -prev.side if limits[prev.mode].alternates else prev.side
        T = float(cfg["step_duration_s"]) if T_nominal is None else float(T_nominal[i])
        T = float(np.clip(T, limits[mode].step_T_min_s, limits[mode].step_T_max_s))
        steps.append(Step(side=side, pose=frame + np.array([0.0, side * half]), t_start=prev.t_end,
                          T=T, mode=mode, zmp_from=prev.pose + zoff))
    return steps


def footstep_box(support: Step, nominal: np.ndarray, side: int, lim: ModeLimits):
    """Fig. 5: the landing place of foot ``side`` may lie in this world box around its nominal
    place: x in [x_min, x_max] of the advance, y outward up to y_out and inward (towards the
    support foot, under it for hop) up to y_in."""
    nominal = np.asarray(nominal, float)
    lo = nominal + np.array([lim.step_x_min_m, 0.0])
    hi = nominal + np.array([lim.step_x_max_m, 0.0])
    if side > 0:                  # left foot: inward is -y
        lo[1], hi[1] = nominal[1] - lim.step_y_in_m, nominal[1] + lim.step_y_out_m
    else:
        lo[1], hi[1] = nominal[1] - lim.step_y_out_m, nominal[1] + lim.step_y_in_m
    return lo, hi


_ZERO_SHIFT = np.zeros(2)
_ZERO_SHIFT.flags.writeable = False
_ZMP_OFFSETS = {}


def _zmp_offset(x_m: float) -> np.ndarray:
    """The ZMP's offset (x_m, 0) from a sole as a read-only array, made once per value."""
    zoff = _ZMP_OFFSETS.get(x_m)
    if zoff is None:
        zoff = _ZMP_OFFSETS[x_m] = np.array([x_m, 0.0])
        zoff.flags.writeable = False
    return zoff


def with_poses(steps: List[Step], poses: dict, durations: dict, cfg: dict) -> List[Step]:
    """A copy of ``steps`` with step i's pose / duration replaced (later steps re-timed and their
    ZMP start points and, for the cyclic steps, poses shifted along with the modified one)."""
    zoff = _zmp_offset(float(cfg["zmp_offset_x_m"]))
    out = []
    shift = _ZERO_SHIFT
    prev = None
    for i, s in enumerate(steps):
        T = durations.get(i, s.T)
        if i in poses:
            shift = np.asarray(poses[i], float) - s.pose
            pose = np.asarray(poses[i], float)
        else:
            pose = s.pose + shift if i > 0 else s.pose
        if prev is None:
            t0, zf = s.t_start, s.zmp_from
        else:
            t0, zf = prev.t_start + prev.T, prev.pose + zoff
        # Step(...) rather than dataclasses.replace: the same fields, a third of the cost (~10 % of a
        # planner cycle went to replace's field introspection)
        prev = Step(s.side, pose, t0, T, s.mode, zf, s.ds_ratio)      # (positional: half the cost of keywords)
        out.append(prev)
    return out


def with_durations(template: List[Step], durations: dict) -> List[Step]:
    """``with_poses(steps, {}, durations, cfg)`` given ``template = with_poses(steps, {}, {}, cfg)``:
    the template's steps with step i's duration replaced and the later ones re-timed. A duration
    moves no pose or ZMP start point, so the steps keep the template's arrays (the same values
    with_poses computes for each, shared rather than recomputed; never written in place)."""
    out = []
    prev = None
    for i, s in enumerate(template):
        t0 = s.t_start if prev is None else prev.t_start + prev.T
        prev = Step(s.side, s.pose, t0, durations.get(i, s.T), s.mode, s.zmp_from, s.ds_ratio)
        out.append(prev)
    return out
