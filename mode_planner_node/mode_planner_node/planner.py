"""One 20 ms planning cycle of one locomotion mode (seed 001, Fig. 6, the generalized gait
planner): from the predicted state and the virtual torque, build the mode's timeline (modes.py),
solve the cyclic-gait criterion (cyclic_gait.py, eqs. 8-14), limit the torque and hand the rest
to the flywheel (torque_limits.py, eqs. 15-18), modify timing then footsteps
(step_modification.py, eqs. 19-21), and return the trajectory and costs for the ranking
(ranking.py, eqs. 22-23).

:func:`evaluate_mode` is a pure function of (PlannerInput, mode, PlannerContext): the serial and
the parallel evaluation (parallel.py) call it with the same arguments and get identical results.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Dict, List, Optional

import numpy as np
import yaml

from .config import load_config, model_mass_kg
from .cyclic_gait import (ConstantPendulumFactors, cyclic_factors, solve_cyclic, target_gait_terms, template_torque,
                          zmp_torque_factor)
from .ltvip import discretize
from . import planner_jit
from .modes import (CONTACT_NONE, Step, Timeline, build_timeline, footstep_box, mode_limits,
                    nominal_steps, timeline_skeleton, timing_key, with_durations, with_poses)
from .ranking import energy_cost
from .step_modification import descend
from .torque_limits import (Flywheel, friction_limit, ground_room, limit_support, upper_body_pitch_inertia,
                            upper_body_roll_inertia)


@dataclass
class PlannerContext:
    """What does not change between cycles (built once per process)."""
    cfg: dict
    mass_kg: float
    sole: dict
    limits: dict
    flywheel: Flywheel
    sole_box: np.ndarray = None     # planner_jit.sole_box of the sole (the timeline kernel's foot_box offsets)
    # the constant-height pendulums' (A, B, cyclic factors) across cycles (_Problem._pendulum): a function
    # of (height, height acceleration, samples) alone, so every cycle's candidates reuse them
    pendulum_cache: dict = field(default_factory=dict)

    @classmethod
    def build(cls, config: Optional[dict] = None) -> "PlannerContext":
        cfg = load_config(config)
        from nao_sim_bridge.model import PARAMS_YAML
        with open(PARAMS_YAML) as f:
            sole = yaml.safe_load(f)["sole"]
        m = float(cfg["mass_kg"]) if cfg["mass_kg"] is not None else model_mass_kg()
        I = cfg["flywheel_inertia_kgm2"]
        I = float(I) if I is not None else upper_body_pitch_inertia()
        I_roll = cfg["flywheel_roll_inertia_kgm2"]
        I_roll = float(I_roll) if I_roll is not None else upper_body_roll_inertia()
        fw = Flywheel((I, I_roll), (float(cfg["flywheel_max_torque_Nm"]), float(cfg["flywheel_roll_max_torque_Nm"])),
                      (float(cfg["flywheel_max_angle_rad"]), float(cfg["flywheel_roll_max_angle_rad"])),
                      tuple(bool(a) for a in cfg["flywheel_axes"]),
                      _return_hz(cfg))
        limits = {name: mode_limits(cfg, name) for name in cfg["mode"]}
        box = planner_jit.sole_box(sole, float(cfg["polygon_margin_m"]))
        if cfg["cycle_cache"] and planner_jit.ENABLED:   # the fast cycle's kernels: loaded now, not in the first cycle
            planner_jit.warm_up(cfg, limits, box)
        return cls(cfg=cfg, mass_kg=m, sole=sole, limits=limits, flywheel=fw, sole_box=box)

    def share(self, key, value):
        """Keep ``value`` in :attr:`pendulum_cache` under ``key`` (at most ``pendulum_cache_entries``:
        a full cache starts afresh) and return it."""
        if len(self.pendulum_cache) >= int(self.cfg["pendulum_cache_entries"]):
            self.pendulum_cache.clear()
        self.pendulum_cache[key] = value
        return value


def _return_hz(cfg: dict):
    """Flywheel.return_hz from the config: None where neither wheel returns (eqs. 16-18 alone)."""
    hz = (cfg["flywheel_return_hz"], cfg["flywheel_roll_return_hz"])
    if any(h is not None and float(h) < 0 for h in hz):
        raise ValueError(f"flywheel return frequencies must be null or >= 0, got {hz}")
    hz = tuple(0.0 if h is None or not on else float(h) for h, on in zip(hz, cfg["flywheel_axes"]))
    return None if hz == (0.0, 0.0) else hz


@dataclass
class PlannerInput:
    """The state a cycle plans from (identical for every mode)."""
    t_now: float
    x0: np.ndarray              # (2, 2): per axis [position, velocity] of the CoM (the prediction)
    z: float                    # CoM height [m] and its rate
    z_dot: float
    tau_virt: np.ndarray        # (2,) the stabilizer's virtual torque [N m]
    current: Step               # the step running at t_now (its mode = the executing one)
    other_pose: np.ndarray      # (2,) the non-supporting foot at t_now
    v_des: np.ndarray           # (2,) walk command [m/s]
    period: int                 # step period of t_now in the current step (Section V-C)
    T_next: float               # the next step's planned duration (kept between cycles)
    f_next: Optional[np.ndarray] = None   # the current swing's planned landing (kept between cycles)
    theta0: np.ndarray = field(default_factory=lambda: np.zeros(2))     # flywheel angle [rad] and rate now
    theta_d0: np.ndarray = field(default_factory=lambda: np.zeros(2))
    swing_now: Optional[np.ndarray] = None   # (2,) the swinging foot's planned (x, y) at t_now (None: no reach limit)


def swing_reach_box(lo, hi, swing_now, reach_m: float):
    """The Fig. 5 box [lo, hi] of the running swing's landing intersected with what the swing foot
    can still reach: |f - swing_now| <= reach_m per axis (reach = swing_reach_speed * time left).
    Where the two do not overlap, the box collapses onto its point nearest the reachable square."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    p = np.asarray(swing_now, float)
    lo2 = np.clip(np.maximum(lo, p - reach_m), lo, hi)
    hi2 = np.clip(np.minimum(hi, p + reach_m), lo2, hi)
    return lo2, hi2


@dataclass
class ModeResult:
    mode: str
    e_stability: float
    e_energy: float
    steps: List[Step]
    alpha: np.ndarray
    n_evaluations: int
    modified: Dict[str, bool] = field(default_factory=dict)
    # trajectory over the plan horizon (samples of sample_dt_s from t_now)
    t: Optional[np.ndarray] = None
    com: Optional[np.ndarray] = None        # (h, 3)
    com_vel: Optional[np.ndarray] = None    # (h, 3)
    zmp: Optional[np.ndarray] = None        # (h, 2) ground ZMP (NaN in flight)
    zmp_des: Optional[np.ndarray] = None
    dcm: Optional[np.ndarray] = None        # (h, 2)
    theta: Optional[np.ndarray] = None      # (h, 2) flywheel angles [torso pitch, torso roll] [rad]
    theta_d: Optional[np.ndarray] = None
    contact: Optional[np.ndarray] = None
    z_dd: Optional[np.ndarray] = None
    friction_limited: int = 0


def _mode_sequence(inp: PlannerInput, mode: str, cfg: dict) -> List[str]:
    """Section V-C: the current step becomes ``mode`` only before the jump period; later the
    executing mode finishes the step and ``mode`` starts at the next one."""
    cur = inp.current.mode
    first = mode if (inp.period < int(cfg["jump_until_period"]) and cur != mode
                     and not _in_flight(inp, cfg)) else cur
    return [first, mode, mode, mode, mode]


def _in_flight(inp: PlannerInput, cfg: dict) -> bool:
    fl = float(cfg["mode"][inp.current.mode]["flight_s"])
    return fl > 0 and inp.t_now >= inp.current.t_end - fl - 1e-9


class _Problem:
    """The cost of eq. (19) for one mode as a function of the modification variables."""

    def __init__(self, inp: PlannerInput, mode: str, ctx: PlannerContext):
        self.inp, self.mode, self.ctx = inp, mode, ctx
        cfg = ctx.cfg
        self.dt = float(cfg["sample_dt_s"])
        seq = _mode_sequence(inp, mode, cfg)
        T0 = inp.current.T
        if seq[0] != inp.current.mode:   # switched now: its duration inside the new mode's range (Fig. 5)
            lim0 = ctx.limits[seq[0]]
            T0 = min(max(T0, lim0.step_T_min_s, inp.t_now - inp.current.t_start + self.dt + lim0.flight_s),
                     max(lim0.step_T_max_s, inp.t_now - inp.current.t_start + self.dt + lim0.flight_s))
        first = Step(side=inp.current.side, pose=np.asarray(inp.current.pose, float),
                     t_start=inp.current.t_start, T=T0, mode=seq[0],
                     zmp_from=np.asarray(inp.current.zmp_from, float), ds_ratio=inp.current.ds_ratio)
        Tn = [first.T, inp.T_next] + [float(cfg["step_duration_s"])] * 3
        self.nominal = nominal_steps(first, 5, inp.v_des, seq, ctx.limits, cfg, Tn)
        # the footstep limits (Fig. 5) are boxes around the *nominal* places; the cycle starts
        # from the landing committed last cycle (if the landing foot is still the same one)
        self.base_steps = self.nominal
        if inp.f_next is not None:
            fn = np.asarray(inp.f_next, float)
            lo, hi = footstep_box(first, self.nominal[1].pose, self.nominal[1].side, ctx.limits[first.mode])
            if np.all(fn >= lo - 1e-12) and np.all(fn <= hi + 1e-12):
                self.base_steps = with_poses(self.nominal, {1: fn}, {}, cfg)
        tau_v = np.asarray(inp.tau_virt, float) if cfg["use_virtual_torque"] else np.zeros(2)
        dead = np.asarray(cfg["virtual_torque_deadband_Nm"], float)
        tau_v = np.sign(tau_v) * np.maximum(np.abs(tau_v) - dead, 0.0)
        self.tau_virt_vec = tau_v
        self.n_virt = max(1, int(round(float(cfg["planner_dt_s"]) / self.dt)))
        # within a cycle many candidates share their footstep-free part (_Timing: every footstep
        # candidate of one timing; eq. (5)'s A, B and the cyclic factors of eqs. 7-9, 13 once per
        # distinct (z, z_dd, k_c0, k_ce), a constant-height pendulum's across timings), the
        # gradient's footstep candidates are evaluated stacked, and exact costs are memoised.
        # The cached values are the ones a recomputation gives (results identical bit for bit), and the
        # per-sample loops (timeline, support limit, flywheel, exact cyclic factors) run as planner_jit's
        # kernels; cycle_cache: false evaluates every candidate on its own with the NumPy code (the
        # reference of the tests and the bench).
        self._cache = {} if cfg["cycle_cache"] else None
        # the kernels where Numba compiles them (NAO_JIT=0: the cache with the NumPy code; the kernels
        # would run as plain Python, slower than NumPy) and the wheels have no return to upright
        # (Flywheel.distribute_with_return, issue 9 part G: the NumPy code)
        self._jit = self._cache is not None and planner_jit.ENABLED and ctx.flywheel.return_hz is None
        self._costs, self._parts = {}, {}       # within-cycle memo of evaluated candidates
        self._kept = {}                         # _J_kernels' outputs of the exact ones
        self._wheel = (planner_jit.wheel_args(ctx.flywheel, self.dt, inp.theta0, inp.theta_d0) if self._jit
                       else None)           # the kernels' flywheel arguments (the cycle's)
        self._other_pose = np.asarray(inp.other_pose, float)
        self._zmp_offset_x = float(cfg["zmp_offset_x_m"])

    def _skeleton(self, steps):
        """The timeline's pose-free part (modes.timeline_skeleton; its kernel, planner_jit), cached
        within the cycle by timing."""
        if self._cache is None:
            return None
        key = timing_key(steps)
        sk = self._cache.get(key)
        if sk is None:
            inp = self.inp
            skeleton = planner_jit.timeline_skeleton if self._jit else timeline_skeleton
            sk = self._cache[key] = skeleton(steps, self.ctx.limits, inp.t_now, inp.z, inp.z_dot, self.ctx.cfg)
        return sk

    def _pendulum(self, z, z_dd, m, g, k_c0, k_ce):
        """(A, B, cyclic factors) of eq. (5) for this height profile, cached within the cycle; a
        constant profile (every approximate-model candidate, walking at z0) shares its factors across
        timings (cyclic_gait.ConstantPendulumFactors) and across cycles (PlannerContext.pendulum_cache:
        they depend on the height, its acceleration and the sample count alone; at most
        ``pendulum_cache_entries`` kept, then it starts afresh)."""
        if self._cache is None:
            A, B = discretize(z, z_dd, m, self.dt, g)
            return A, B, None
        key = (z.tobytes(), z_dd.tobytes())
        hit = self._cache.get(key)
        if hit is None:
            shared = self.ctx.pendulum_cache if (len(z) and np.all(z == z[0]) and np.all(z_dd == z_dd[0])) else None
            if shared is not None:
                hit = shared.get(key)
            if hit is None:
                A, B = discretize(z, z_dd, m, self.dt, g)
                const = None
                if shared is not None:
                    ckey = ("constant pendulum", z[:1].tobytes(), z_dd[:1].tobytes())
                    const = shared.get(ckey)
                    if const is None:
                        const = self.ctx.share(ckey, ConstantPendulumFactors(A, B))
                    A.flags.writeable = B.flags.writeable = False     # shared by later cycles: never written
                hit = (A, B, {}, const)
                if shared is not None:
                    self.ctx.share(key, hit)
            self._cache[key] = hit
        A, B, fac, const = hit
        f = fac.get((k_c0, k_ce))
        if f is None:
            factors = planner_jit.cyclic_factors if self._jit else cyclic_factors
            f = fac[(k_c0, k_ce)] = (const(len(A), k_c0, k_ce) if const is not None
                                     else factors(A, B, k_c0, k_ce))
        return A, B, f

    def _lti_profile(self, n: int):
        """The approximate model's height profile over n samples: z = z0, z_dd = 0 (read-only arrays,
        kept with the constant pendulums across cycles in the fast cycle)."""
        shared = self.ctx.pendulum_cache if self._cache is not None else None
        key = ("lti profile", n)
        hit = shared.get(key) if shared is not None else None
        if hit is None:
            hit = (np.full(n, float(self.ctx.cfg["z0_m"])), np.zeros(n))
            if shared is not None:
                hit[0].flags.writeable = hit[1].flags.writeable = False
                self.ctx.share(key, hit)
        return hit

    def _timing(self, steps4, approx: bool) -> "_Timing":
        """Everything of eq. (19)'s cost that the footsteps do not change, cached by timing."""
        if self._cache is None:
            return _Timing.build(self, steps4, approx, None)
        key = ("timing", approx, timing_key(steps4))
        tm = self._cache.get(key)
        if tm is None:
            tm = self._cache[key] = _Timing.build(self, steps4, approx, self._skeleton(steps4))
        return tm

    def _timeline(self, steps4, tm: "_Timing"):
        """The candidate's timeline and the support boxes its model uses (approximate model:
        flight samples take the landing foot's box). Cached skeleton: build_timeline's kernel
        (planner_jit, its numbers); no cache: build_timeline."""
        ctx, inp = self.ctx, self.inp
        if tm.cached and self._jit:
            tl = planner_jit.build_timeline(steps4, tm.sk, ctx.cfg, ctx.sole_box, inp.other_pose)
        else:
            tl = build_timeline(steps4, ctx.limits, inp.t_now, inp.z, inp.z_dot, ctx.cfg, ctx.sole, inp.other_pose,
                                skeleton=tm.sk)
        return (tl,) + tm.model_boxes(tl.box_lo, tl.box_hi)

    def _residual(self, tm: "_Timing", tau_req, tau_gr, lo, hi):
        """Eq. (19): 1/2 sum |tau_req - tau_ground - tau_wheel|^2 dt and the wheel (eqs. 16-18);
        with a wheel return (flywheel_return_hz) also the torque the return hands to the ground
        (torque_limits.ground_room: only what the polygon still holds), else zeros."""
        res = tau_req - tau_gr
        fw = self.ctx.flywheel
        if fw.return_hz is None:
            tau_w, theta, theta_d = fw.distribute(res, self.dt, self.inp.theta0, self.inp.theta_d0)
            extra = None
        else:
            cfg = self.ctx.cfg
            room_lo, room_hi = ground_room(tau_gr, tm.z_dd, lo, hi, tm.contact, self.ctx.mass_kg, float(cfg["g_mps2"]))
            tau_w, theta, theta_d, extra = fw.distribute_with_return(res, self.dt, self.inp.theta0, self.inp.theta_d0,
                                                                     room_lo, room_hi)
        err = res - tau_w
        return 0.5 * float(np.sum(err * err)) * self.dt, tau_w, theta, theta_d, extra   # [N^2 m^2 s]

    def cost_and_parts(self, steps: List[Step], approx: bool = False):
        ctx, cfg, inp = self.ctx, self.ctx.cfg, self.inp
        g, m = float(cfg["g_mps2"]), ctx.mass_kg
        memo = self._memo(steps, approx)
        if memo is not None and memo in self._parts:
            return self._parts[memo]
        if memo is not None and memo in self._kept:      # costed by _J_kernels: its kernel outputs
            return self._parts_of_kept(memo)
        tm = self._timing(steps[:4], approx)
        tl, lo, hi = self._timeline(steps[:4], tm)
        tau_des = tm.zmp_torque * tl.p_des                          # cyclic_gait.zmp_torque (eq. 3)
        if not self._jit:
            sol = solve_cyclic(tm.A, tm.B, inp.x0, tau_des, tm.tau_virt, tm.tmpl, tm.k_c0, tm.k_ce,
                               steps[2].pose, steps[4].pose, factors=tm.fac, terms=tm.terms)
            tau_gr, p_gr = limit_support(sol.tau_req, tm.z_dd, lo, hi, tm.contact, m, g)
            J, tau_w, theta, theta_d, extra = self._residual(tm, sol.tau_req, tau_gr, lo, hi)
            if extra is not None:      # the wheel's return: its reaction moves the ground ZMP (inside the polygon)
                with np.errstate(invalid="ignore"):
                    p_gr = p_gr - extra / (m * (g + tm.z_dd))[:, None]
        else:       # eqs. 10-19 after eq. (9)'s products in one kernel (planner_jit.cyclic_cost): same numbers
            Js, sol, tau_gr, p_gr, tau_w, theta, theta_d = planner_jit.cyclic_cost(
                tm, tau_des, steps[2].pose, steps[4].pose, ctx.flywheel, self.dt, inp.theta0, inp.theta_d0,
                lo, hi, m, g, wheel=self._wheel)
            J = float(Js[0])
        out = J, dict(tl=tl, A=tm.A, B=tm.B, sol=sol, tau_gr=tau_gr, p_gr=p_gr, tau_w=tau_w, theta=theta,
                      theta_d=theta_d, z=tm.z, z_dd=tm.z_dd, k_c0=tm.k_c0)
        if memo is not None:
            self._parts[memo] = out
        return out

    def _parts_of_kept(self, memo):
        """cost_and_parts of a candidate :meth:`_J_kernels` costed (its kernel outputs, kept)."""
        tm, p, lo, hi, J, dcm, out, q_free = self._kept.pop(memo)
        _, sol, tau_gr, p_gr, tau_w, theta, theta_d = planner_jit.cyclic_outputs(tm, J, dcm, out, q_free, True, True)
        sk = tm.sk
        tl = Timeline(t=sk.t, z=sk.z, z_dd=sk.z_dd, p_des=p[0], box_lo=lo[0], box_hi=hi[0], contact=sk.contact,
                      step_of=sk.step_of, k_start=sk.k_start, z_end=sk.z_end, v_end=sk.v_end)
        res = self._parts[memo] = float(J[0]), dict(tl=tl, A=tm.A, B=tm.B, sol=sol, tau_gr=tau_gr, p_gr=p_gr,
                                                     tau_w=tau_w, theta=theta, theta_d=theta_d, z=tm.z, z_dd=tm.z_dd,
                                                     k_c0=tm.k_c0)
        return res

    def _memo(self, steps, approx):
        """Key of a candidate (what its cost reads from the steps) for the within-cycle memo of
        exact costs: the descent re-evaluates its start point, and the plan its final candidate
        (the approximate model's candidates never repeat: not memoised)."""
        if self._cache is None or approx:
            return None
        return tuple((s.side, s.t_start, s.T, s.mode, s.ds_ratio, s.pose.tobytes(), np.asarray(s.zmp_from).tobytes())
                     for s in steps[:5])

    def J(self, steps, approx=False) -> float:
        memo = self._memo(steps, approx)
        if memo is not None:
            hit = self._costs.get(memo)
            if hit is not None:
                return hit
        try:
            J = self._J_kernels(steps, approx, memo) if self._jit else self.cost_and_parts(steps, approx)[0]
        except (ValueError, np.linalg.LinAlgError):
            J = math.inf
        if memo is not None:
            self._costs[memo] = J
        return J

    def _J_kernels(self, steps, approx, memo=None) -> float:
        """Eq. (19) of one candidate by the kernels, the cost alone: the numbers of
        :meth:`cost_and_parts` (the candidate as a stack of one, as :meth:`_J_stacked`), without
        building its Timeline and CyclicSolution; an exact candidate (``memo``: its key) keeps its
        kernel outputs, from which cost_and_parts builds them if it becomes the plan."""
        ctx, inp = self.ctx, self.inp
        steps4 = steps[:4]
        tm = self._timing(steps4, approx)
        kb, kf, has_ds, ds, a = tm.sk.kernel_args
        n = tm.n
        p, lo, hi = np.empty((3, 1, n, 2))
        places = np.array([[s.pose for s in steps4], [s.zmp_from for s in steps4],
                           [steps[2].pose, steps[4].pose, steps[2].pose, steps[4].pose]], float)  # (3, 4, 2)
        planner_jit.timeline_poses(kb, kf, has_ds, ds, a, places[0:1], places[1:2],
                                   np.array([s.side for s in steps4], dtype=np.int64), self._other_pose,
                                   self._zmp_offset_x, ctx.sole_box, p, lo, hi)
        lo, hi = tm.model_boxes(lo, hi)
        s_c0, s_ce = places[2, 0:1], places[2, 1:2]        # (1, 2): f_2 and f_4 (the cyclic gait's s_c0, s_ce)
        J, dcm, out, q_free = planner_jit.cyclic_cost_stacked(tm, tm.zmp_torque * p, s_c0, s_ce, lo, hi, self._wheel)
        if memo is not None:
            self._kept[memo] = (tm, p, lo, hi, J, dcm, out, q_free)
        return float(J[0])

    def J_many(self, candidates: List[List[Step]], approx=False) -> np.ndarray:
        """Eq. (19) of several candidates; those that share one timing (the footstep candidates of
        the approximated gradient, eq. 20) are evaluated together (with the kernels): their
        timelines stacked, eqs. (9-19) in one go over the stack (planner_jit.cyclic_cost; the
        flywheel, a recursion in time, per candidate). Each cost is the one :meth:`J` gives for the
        candidate alone, bit for bit (tested)."""
        if not self._jit or len(candidates) < 2 or \
                len({timing_key(c[:4]) for c in candidates}) != 1:
            return np.array([self.J(c, approx) for c in candidates])
        try:
            return self._J_stacked(candidates, approx)
        except (ValueError, np.linalg.LinAlgError):
            return np.array([self.J(c, approx) for c in candidates])

    def _J_stacked(self, candidates, approx):
        ctx = self.ctx
        steps4 = [c[:4] for c in candidates]
        sides = [s.side for s in steps4[0]]
        if any([s.side for s in c] != sides for c in steps4):       # (planner_jit.timeline_poses_many's rule)
            raise ValueError("stacked candidates need one timing and one foot order")
        tm = self._timing(steps4[0], approx)
        C, n = len(candidates), tm.n
        kb, kf, has_ds, ds, a = tm.sk.kernel_args
        p, lo, hi = np.empty((3, C, n, 2))
        places = np.array([[[s.pose for s in c] for c in steps4], [[s.zmp_from for s in c] for c in steps4]], float)
        planner_jit.timeline_poses(kb, kf, has_ds, ds, a, places[0], places[1], np.array(sides, dtype=np.int64),
                                   self._other_pose, self._zmp_offset_x, ctx.sole_box, p, lo, hi)
        lo, hi = tm.model_boxes(lo, hi)
        cyc = np.array([[c[2].pose for c in candidates], [c[4].pose for c in candidates]], float)   # (2, C, 2)
        J = planner_jit.cyclic_cost_stacked(tm, tm.zmp_torque * p, cyc[0], cyc[1], lo, hi, self._wheel)[0]
        for steps, Jc in zip(candidates, J):
            memo = self._memo(steps, approx)
            if memo is not None:
                self._costs[memo] = float(Jc)
        return J


@dataclass
class _Timing:
    """The footstep-free part of one candidate's eq. (19) cost: its timeline skeleton, the model's
    height profile (the LTVIP, or for the approximate model of eqs. 20-21 the constant-height LIP
    always in contact), eq. (5)'s A, B and cyclic factors, the template torque (eq. 12), the
    virtual torque over the first planner period, the footstep-free terms of eq. (13), and
    eq. (3)'s torque factor -m (g + z_dd) per sample."""
    sk: object
    n: int
    k_c0: int
    k_ce: int
    z: np.ndarray
    z_dd: np.ndarray
    contact: np.ndarray
    A: np.ndarray
    B: np.ndarray
    fac: object
    tmpl: np.ndarray
    tau_virt: np.ndarray
    terms: object
    zmp_torque: np.ndarray          # (n, 1): tau_des = this * p_des
    box_from: Optional[np.ndarray]  # approximate model: the sample whose support box each sample uses
    cached: bool                    # within the cycle cache (else built for one candidate)
    jit_args: Optional[tuple] = None    # planner_jit.timing_args (the kernels' per-timing arguments)

    def model_boxes(self, lo, hi):
        """The support boxes (..., n, 2) of the model: the timeline's, or for the approximate model
        with flight samples the landing foot's box there (none left at the end: unbounded)."""
        if self.box_from is None:
            return lo, hi
        lo, hi = lo[..., self.box_from, :], hi[..., self.box_from, :]
        lo[np.isnan(lo)] = -np.inf
        hi[np.isnan(hi)] = np.inf
        return lo, hi

    @classmethod
    def build(cls, pb: "_Problem", steps4, approx: bool, skeleton) -> "_Timing":
        ctx, cfg, inp = pb.ctx, pb.ctx.cfg, pb.inp
        g, m = float(cfg["g_mps2"]), ctx.mass_kg
        sk = skeleton if skeleton is not None else timeline_skeleton(steps4, ctx.limits, inp.t_now, inp.z, inp.z_dot, cfg)
        n = len(sk.t)
        k_c0, k_ce = int(sk.k_start[2]), int(sk.k_start[4])
        box_from = None
        if approx:               # the LTI pendulum of [8]: constant height, always in contact
            z, z_dd = pb._lti_profile(n)
            contact = np.maximum(sk.contact, 1)
            air = sk.contact == CONTACT_NONE
            box_from = np.arange(n) if air.any() else None
            for j in np.nonzero(air)[0][::-1]:   # flight samples: the landing foot's box (next step's support)
                box_from[j] = box_from[min(j + 1, n - 1)]
        else:
            z, z_dd, contact = sk.z, sk.z_dd, sk.contact
        A, B, fac = pb._pendulum(z, z_dd, m, g, k_c0, k_ce)
        if fac is None:
            fac = cyclic_factors(A, B, k_c0, k_ce)
        w_single = float(cfg["template_single_support_weight"])
        if pb._jit:         # template torque, eq. (3)'s factor, eq. (15)'s m (g + z_dd) and the held tau_virt
            tmpl, zmp_t, f_z, air, tau_virt = planner_jit.timing_terms(contact, z_dd, m, g, k_c0, w_single,
                                                                       pb.n_virt, pb.tau_virt_vec)
        else:
            tau_virt = np.zeros((n, 2))
            tau_virt[:min(pb.n_virt, k_c0)] = pb.tau_virt_vec
            tmpl = template_torque(contact, z_dd, m, g, k_c0, w_single)
            zmp_t = zmp_torque_factor(m, g, z_dd)
        terms = target_gait_terms(fac, inp.x0, tau_virt, tmpl, k_c0)
        tm = cls(sk=sk, n=n, k_c0=k_c0, k_ce=k_ce, z=z, z_dd=z_dd, contact=contact, A=A, B=B, fac=fac,
                 tmpl=tmpl, tau_virt=tau_virt, terms=terms, zmp_torque=zmp_t,
                 box_from=box_from, cached=skeleton is not None)
        if pb._jit:
            tm.jit_args = (float(fac.lambda_q), terms.q_template, terms.tau_virt, terms.tau_template, k_c0, f_z, air)
        return tm


def evaluate_mode(inp: PlannerInput, mode: str, ctx: PlannerContext,
                  modify_timing: Optional[bool] = None, modify_footsteps: Optional[bool] = None) -> ModeResult:
    """Plan ``mode`` from ``inp``: timing first, then footsteps (eqs. 19-21), then the trajectory."""
    cfg = ctx.cfg
    mc = cfg["modification"]
    do_T = cfg["modify_timing"] if modify_timing is None else modify_timing
    do_f = cfg["modify_footsteps"] if modify_footsteps is None else modify_footsteps
    pb = _Problem(inp, mode, ctx)
    steps = pb.base_steps
    J = pb.J(steps)
    n_eval = 1
    modified = {"timing": False, "footsteps": False}
    lims = ctx.limits
    # --- 1) step durations T_0 (if still allowed in this step period) and T_1
    eps = float(cfg["stability_eps"])
    if do_T and J > eps:
        idx = [1] if inp.period >= int(cfg["modify_timing_until_period"]) else [0, 1]
        if _in_flight(inp, cfg):
            idx = [1]
        lo, hi = [], []
        for i in idx:
            lim = lims[steps[i].mode]
            lo_i = lim.step_T_min_s
            if i == 0:   # cannot end before now (plus one sample and the flight)
                lo_i = max(lo_i, inp.t_now - steps[0].t_start + pb.dt + lim.flight_s)
            lo.append(lo_i)
            hi.append(max(lim.step_T_max_s, lo_i))
        base = with_poses(steps, {}, {}, cfg)       # (what every at_T shares: modes.with_durations)

        def at_T(v):
            return with_durations(base, {i: float(T) for i, T in zip(idx, v)})
        v0 = np.array([steps[i].T for i in idx])
        v, J2, ne = descend(lambda v: pb.J(at_T(v)), lambda v: pb.J(at_T(v), approx=True), v0,
                            np.array(lo), np.array(hi), [float(mc["dT_s"])] * len(idx),
                            [float(mc["step_T_s"])] * len(idx), int(mc["iterations"]), int(mc["backtracks"]),
                            J_approx_many=lambda vs: pb.J_many([at_T(v) for v in vs], approx=True))
        n_eval += ne
        if J2 < J:
            steps, J, modified["timing"] = at_T(v), J2, True
    # --- 2) footsteps f_1 (while the current swing may still change) and f_2
    if do_f and J > eps:
        idx = [2] if (inp.period >= int(cfg["modify_footstep_until_period"]) or _in_flight(inp, cfg)) else [1, 2]
        lo, hi = [], []
        for i in idx:
            lim = lims[steps[i - 1].mode]
            blo, bhi = footstep_box(steps[i - 1], pb.nominal[i].pose if i == 1 else
                                    pb.nominal[i].pose + (steps[1].pose - pb.nominal[1].pose),
                                    steps[i].side, lim)
            v_reach = cfg.get("swing_reach_speed_mps")
            if i == 1 and v_reach is not None and inp.swing_now is not None and steps[1].side != steps[0].side:
                # the running swing lands at the end of step 0 (its duration as modified above)
                blo, bhi = swing_reach_box(blo, bhi, inp.swing_now,
                                           float(v_reach) * max(steps[0].t_end - inp.t_now, 0.0))
            lo += list(blo)
            hi += list(bhi)
        base = steps

        def at_f(v):
            return with_poses(base, {i: v[2 * j:2 * j + 2] for j, i in enumerate(idx)}, {}, cfg)
        v0 = np.concatenate([steps[i].pose for i in idx])
        df = float(mc["df_m"])
        v, J2, ne = descend(lambda v: pb.J(at_f(v)), lambda v: pb.J(at_f(v), approx=True), v0,
                            np.array(lo), np.array(hi), [df] * len(v0), [float(mc["step_f_m"])] * len(v0),
                            int(mc["iterations"]), int(mc["backtracks"]),
                            J_approx_many=lambda vs: pb.J_many([at_f(v) for v in vs], approx=True))
        n_eval += ne
        if J2 < J:
            steps, J, modified["footsteps"] = at_f(v), J2, True
    J, parts = pb.cost_and_parts(steps)
    res = ModeResult(mode=mode, e_stability=J, e_energy=energy_cost(parts["z_dd"], parts["k_c0"]),
                     steps=steps, alpha=parts["sol"].alpha, n_evaluations=n_eval, modified=modified)
    _trajectory(res, pb, parts)
    return res


def _trajectory(res: ModeResult, pb: _Problem, parts: dict) -> None:
    """Forward-simulate eq. (5) over the plan horizon with tau_ground + tau_wheel (friction-limited)."""
    cfg, ctx, inp = pb.ctx.cfg, pb.ctx, pb.inp
    g, m, mu = float(cfg["g_mps2"]), ctx.mass_kg, float(cfg["friction_mu"])
    tl = parts["tl"]
    h = min(len(tl.t), max(2, int(round(float(cfg["plan_horizon_s"]) / pb.dt)) + 1))
    A, B = parts["A"], parts["B"]
    tau = parts["tau_gr"] + parts["tau_w"]
    n_fric = 0
    # the scalars as Python floats (the same doubles as NumPy's scalars and elementwise operations,
    # without their call overhead); eq. (5)'s product A[k] x stays NumPy's BLAS (it rounds with a fused
    # multiply-add): ndarray.dot, the same dgemv as the @ operator (measured: identical on 2e5 random
    # products), a third of its call cost; the rest of eq. (5), + B[k] u, in floats
    tau_l, z_l, zdd_l, B_l = tau[:h].tolist(), tl.z[:h].tolist(), tl.z_dd[:h].tolist(), B[:h].tolist()
    x0 = np.array(inp.x0, float)
    xs = ([x0[0]], [x0[1]])                  # per axis the states [position, velocity] of samples 0..h-1
    for k in range(h - 1):
        Ak, (b0, b1), tau_k, z_k, zdd_k = A[k], B_l[k], tau_l[k], z_l[k], zdd_l[k]
        for a in (0, 1):
            xa = xs[a][-1]
            t_ka = tau_k[a]
            u = friction_limit(t_ka, xa.item(0), z_k, zdd_k, m, g, mu)
            if abs(u - t_ka) > 1e-9:
                n_fric += 1
            y0, y1 = Ak.dot(xa).tolist()
            xs[a].append(np.array((y0 + b0 * u, y1 + b1 * u)))
    x = np.stack([np.array(xs[0]), np.array(xs[1])], axis=1)      # (h, 2 axes, [position, velocity])
    z = tl.z[:h]
    zd = np.concatenate([[inp.z_dot], inp.z_dot + np.cumsum(tl.z_dd[:h - 1] * pb.dt)])
    res.t = tl.t[:h]
    res.com = np.column_stack([x[:, 0, 0], x[:, 1, 0], z])
    res.com_vel = np.column_stack([x[:, 0, 1], x[:, 1, 1], zd])
    res.zmp = parts["p_gr"][:h]
    res.zmp_des = tl.p_des[:h]
    # omega of eq. (4); in flight (z_dd = -g) the pendulum has no omega and the DCM is undefined:
    # there the Plan carries the LIP DCM of the height, omega = sqrt(g / z) (the DCM the touch-down
    # starts from if the height stays), so the published DCM stays finite (it was ~1e4 m: the state
    # manager rejected such plans)
    w = np.sqrt(np.where(tl.contact[:h] == CONTACT_NONE, g, np.maximum(g + tl.z_dd[:h], 1e-9)) / z)
    res.dcm = res.com[:, :2] + res.com_vel[:, :2] / w[:, None]
    res.theta = np.vstack([inp.theta0, parts["theta"][:h - 1]])     # sample k = state at t_k
    res.theta_d = np.vstack([inp.theta_d0, parts["theta_d"][:h - 1]])
    res.contact = tl.contact[:h]
    res.z_dd = tl.z_dd[:h]
    res.friction_limited = n_fric
