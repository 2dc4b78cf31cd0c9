"""The parallel walk/run/hop planner as a gait (seed 001, Sections IV-V; DESIGN.md §9).

:class:`ModePlanner` implements nao_gait_nodes.gaits.gait_api.GaitGenerator, so the batch runner, the
scenario runner and the gait node use it like any gait (registered as ``mode_planner`` through
the ``nao_gait_nodes.gaits`` entry point of this package). Every 20 ms cycle:

1. from the state manager's prediction (CoM x, y, z and velocities at this start) and the
   stabilizer's virtual torque, build one PlannerInput;
2. evaluate walk, run and hop on it (parallel.py: worker processes, or serially);
3. rank them (ranking.py, eqs. 22-23; run/hop only while the walking plan fails: the jump gate,
   ``jump_min_walk_cost``) and commit the winner's timing, next footstep and mode;
4. return the winner's trajectory as a Plan: CoM with its height, ground ZMP, DCM, soles, support
   (+1 left, -1 right, 0 double) and ``flight`` (1 where no foot touches: support "none").

The cycle's ranking is in :attr:`ModePlanner.last_ranking`; mode changes are appended to
:attr:`ModePlanner.events` ("t=...: walk -> run").
"""
from __future__ import annotations

import math
from typing import Dict, List, Optional

import numpy as np

from nao_gait_nodes.gaits.footsteps import SWING_PROFILES, smooth01, smooth_trapezoid01, swing_pose
from nao_gait_nodes.gaits.gait_api import Plan, RobotState, standing_plan

from .config import load_config
from .modes import CONTACT_DOUBLE, CONTACT_NONE, Step
from .parallel import make_evaluator
from .planner import ModeResult, PlannerInput
from .ranking import allowed_modes, rank


class ModePlanner:
    """GaitGenerator of the Honda parallel mode planner; see the module docstring."""

    name = "mode_planner"

    def __init__(self, config: Optional[dict] = None):
        self.cfg = load_config(config)
        c = self.cfg
        if c["dcm_feedback"] not in ("imu", "kinematic"):
            raise ValueError(f"dcm_feedback must be 'imu' or 'kinematic', got {c['dcm_feedback']!r}")
        if c["start_from"] not in ("predicted", "plan"):
            raise ValueError(f"start_from must be 'predicted' or 'plan', got {c['start_from']!r}")
        if c["swing_profile"] not in SWING_PROFILES:
            raise ValueError(f"swing_profile must be one of {SWING_PROFILES}, got {c['swing_profile']!r}")
        if c["swing_profile"] == "smooth_trapezoid":
            smooth_trapezoid01(0.5, float(c["swing_ramp_fraction"]))      # checks the ramp fraction
        self.modes = list(c["modes"]) if c["mode_switching"] else [c["fixed_mode"]]
        self._config = config
        self._evaluator = None
        self.events: List[str] = []
        self.last_ranking: Optional[dict] = None
        self.history: List[dict] = []
        self._cmd = np.zeros(2)

    # ------------------------------------------------------------------ GaitGenerator
    def reset(self, state: RobotState, l_sole, r_sole) -> None:
        c = self.cfg
        self.l0, self.r0 = np.asarray(l_sole, float), np.asarray(r_sole, float)
        self.ground_z = 0.5 * (self.l0[2] + self.r0[2])
        self.t_first = float(state.t_s) + float(c["start_delay_s"])
        self.current: Optional[Step] = None
        self.com_xy0 = 0.5 * (self.l0[:2] + self.r0[:2]) + np.array([float(c["zmp_offset_x_m"]), 0.0])
        self._last: Optional[ModeResult] = None
        self.selected = self.modes[0]
        self._imu_applied = np.zeros(2)
        self._fk = None
        self._kdcm = None
        self._last_plan = None
        self._swing_from_now = None
        self.last_dcm_error = np.zeros(2)
        self._prev_support_pose, self._prev_support_side = None, None
        self._measured_t, self._measured_side_of = None, None
        self._v_plan = np.zeros(2)      # the ramped command the steps are planned for (start from rest)
        self.events = []
        self.history = []
        if self._evaluator is None:
            n = c["parallel_processes"]          # (no more processes than modes: one when only walk is planned)
            self._evaluator = make_evaluator(self.modes, self._config, bool(c["parallel"]),
                                             None if n is None else min(int(n), len(self.modes)),
                                             cost_memory_cycles=int(c["parallel_cost_memory_cycles"]),
                                             spin_s=float(c["parallel_spin_s"]))

    def set_command(self, vx: float, vy: float, wz: float) -> None:
        """Walk command; the turn wz is not planned (this planner keeps the heading: R_z = I)."""
        c = self.cfg
        v = np.array([vx, vy], dtype=float)
        if not np.all(np.isfinite(v)) or not math.isfinite(wz):
            raise ValueError(f"command must be finite, got {(vx, vy, wz)}")
        self._cmd = np.clip(v, [-c["max_vx_mps"], -c["max_vy_mps"]], [c["max_vx_mps"], c["max_vy_mps"]])

    def close(self) -> None:
        if self._evaluator is not None:
            self._evaluator.close()
            self._evaluator = None

    # ------------------------------------------------------------------ the cycle
    def _start_state(self, t: float, state: RobotState):
        """(CoM (3,), CoM velocity (3,), virtual acceleration (2,)) this cycle starts from.

        start_from = predicted: the state manager's prediction (the plan plus the stabilizer's
        desired-model correction δc, δċ). start_from = plan: the own last plan at t; the
        stabilizer's virtual torque still enters through eq. (12). Measured on the MuJoCo NAO:
        with ``predicted`` the stabilizer keeps its δc while the next plan has absorbed it, so it
        is counted twice every cycle and stepping on the spot diverged laterally within 0.6 s."""
        pred = state.predicted
        virt = np.asarray(pred.get("virt_acc", np.zeros(2)), float) if pred is not None else np.zeros(2)
        if pred is not None and self.cfg["start_from"] == "predicted":
            return np.asarray(pred["com"], float), np.asarray(pred["com_vel"], float), virt
        if self._last is not None:                      # own last plan at t
            i = int(np.clip(np.searchsorted(self._last.t, t - 1e-9), 0, len(self._last.t) - 1))
            com = self._last.com[i].copy(); com[2] += self.ground_z
            return com, self._last.com_vel[i].copy(), virt
        return (np.array([*self.com_xy0, self.ground_z + float(self.cfg["z0_m"])]), np.zeros(3), virt)

    def _advance(self, t: float) -> None:
        c = self.cfg
        zoff = np.array([float(c["zmp_offset_x_m"]), 0.0])
        if self.current is None:
            # the first step: a longer double support shifts the weight from the centre onto the
            # right foot (from the centre the DCM would run off the foot within one 0.3 s step)
            self.current = Step(side=-1, pose=self.r0[:2].copy(), t_start=self.t_first,
                                T=float(c["first_step_duration_s"]), mode="walk", zmp_from=self.com_xy0.copy(),
                                ds_ratio=float(c["first_step_double_support_ratio"]))
            self.swing_from = self.l0[:2].copy()
            self.T_next = float(c["step_duration_s"])
            self.f_next = None
            self.next_side = None
            self.next_mode = self.current.mode
        while t >= self.current.t_end - 1e-9:
            cur = self.current
            alternates = self.cfg["mode"][cur.mode]["flight_s"] == 0 or cur.mode != "hop"
            if self.f_next is None or self.next_side is None:   # no plan committed: nominal
                half = 0.5 * float(c["foot_spacing_y_m"])
                side = -cur.side if alternates else cur.side
                frame = cur.pose - np.array([0.0, cur.side * half]) + self._v_plan * cur.T
                self.f_next, self.next_side = frame + np.array([0.0, side * half]), side
            self._prev_support_pose, self._prev_support_side = cur.pose.copy(), cur.side
            if self.next_side == -cur.side:
                self.swing_from = cur.pose.copy()
            else:                                             # hop: the lifted foot is carried along
                self.swing_from = self.swing_from + (self.f_next - cur.pose)
            self.current = Step(side=self.next_side, pose=np.asarray(self.f_next, float).copy(),
                                t_start=cur.t_end, T=self.T_next, mode=self.next_mode,
                                zmp_from=cur.pose + zoff)
            self._ramp_command(self.current.T)
            self.f_next, self.next_side = None, None
            self.T_next = float(c["step_duration_s"])

    def _ramp_command(self, T: float) -> None:
        """Per step, the planned command approaches the user's by at most a T (start from rest).

        Honda's footsteps are v_des + v_offset,i for a robot already walking at v_des; from a
        standing start the NAO cannot take a full-speed step (MEASURED: 0.2 m/s from t = 0 placed
        the first landing 0.12 m ahead after the 0.6 s weight shift and fell at 1.4 s). The ramp
        keeps each step's advance inside the walking step limits while the DCM accelerates."""
        a = float(self.cfg["command_accel_mps2"])
        d = self._cmd - self._v_plan
        self._v_plan = self._v_plan + np.clip(d, -a * T, a * T)

    def plan(self, t_s: float, state: RobotState) -> Plan:
        c = self.cfg
        t = float(t_s)
        com, vel, virt = self._start_state(t, state)
        if t < self.t_first - 1e-9:
            return standing_plan(t, float(c["plan_horizon_s"]), float(c["sample_dt_s"]), com[:2],
                                 float(c["z0_m"]), self.l0, self.r0)
        self._advance(t)
        if c["measured_footholds"]:
            self._measure_foothold(t, state)
        cur = self.current
        z = float(com[2] - self.ground_z)
        # the height the planner starts from stays where the NAO's legs can hold the CoM: a run/hop
        # plan abandoned mid-jump for walking left its own (z, z_dot) running away (MEASURED: z =
        # 0.71 m, z_dot = -3.1 m/s at 2.52 s after a 2.1 N s forward push; DCM ~3e4 m in the Plan)
        z_lo, z_hi = (float(c["z0_m"]) + float(d) for d in c["start_height_band_m"])
        if not (z_lo <= z <= z_hi) or abs(float(vel[2])) > float(c["start_height_rate_max_mps"]):
            vel = vel.copy()
            z = float(np.clip(z, z_lo, z_hi))
            vel[2] = float(np.clip(vel[2], -float(c["start_height_rate_max_mps"]), float(c["start_height_rate_max_mps"])))
        if c["dcm_feedback"] == "kinematic":
            vel = vel.copy()
            vel[:2] += self._kinematic_dcm_increment(state, com, vel, z, cur)
        elif c["imu_feedback"]:
            vel = vel.copy()
            vel[:2] += self._imu_dcm_increment(state, z)
        period = int(min(max((t - cur.t_start) / cur.T, 0.0), 0.999999) * int(c["step_periods"]))
        m = self._mass()
        inp = PlannerInput(t_now=t, x0=np.array([[com[0], vel[0]], [com[1], vel[1]]]), z=z, z_dot=float(vel[2]),
                           tau_virt=m * z * virt, current=cur, other_pose=self.swing_from.copy(),
                           v_des=self._v_plan.copy(), period=period, T_next=self.T_next,
                           f_next=None if self.f_next is None else np.asarray(self.f_next).copy(),
                           theta0=self._theta_at(t, 0), theta_d0=self._theta_at(t, 1),
                           swing_now=self._swing_at(t, -cur.side))
        results = self._evaluator.evaluate(inp)
        costs = {k: (r.e_stability, r.e_energy) for k, r in results.items()}
        prev = self.selected
        jumping = [k for k in self.modes if float(c["mode"][k]["flight_s"]) > 0]
        allowed = allowed_modes(costs, jumping, self.modes[0], c["jump_min_walk_cost"])
        best, e = rank(costs, self.modes, float(c["w1"]), float(c["w2"]), float(c["stability_eps"]),
                       current=prev, switch_margin=float(c["switch_margin"]), allowed=allowed)
        win = results[best]
        self.last_ranking = {"t_s": t, "selected": best,
                             "modes": {k: {"stability": costs[k][0], "energy": costs[k][1], "total": e[k]}
                                       for k in costs}}
        self.history.append({"t_s": t, "selected": best, "step_mode": win.steps[0].mode,
                             "period": period, **{f"e_{k}": e[k] for k in e}, "allowed": list(allowed),
                             "T0": win.steps[0].T, "f1": win.steps[1].pose.copy(), "side": cur.side,
                             "dcm_error": self.last_dcm_error.copy(), "theta0": float(inp.theta0[0]),
                             "theta_peak": float(np.max(np.abs(win.theta[:, 0]))) if len(win.theta) else 0.0,
                             "roll0": float(inp.theta0[1]),
                             "roll_peak": float(np.max(np.abs(win.theta[:, 1]))) if len(win.theta) else 0.0,
                             # each mode's own plan of the running step and the next landing (what a
                             # switch would have committed): where run / hop step longer or earlier
                             "per_mode": {k: {"mode0": r.steps[0].mode, "T0": r.steps[0].T,
                                              "f1": r.steps[1].pose.copy(), "mode1": r.steps[1].mode}
                                          for k, r in results.items()}})
        if best != prev:
            self.events.append(f"t={t:.3f}: planner mode {prev} -> {best}")
        self.selected = best
        # commit: this step's duration and mode, the next landing, its duration and mode
        self.current = Step(side=cur.side, pose=cur.pose, t_start=cur.t_start, T=win.steps[0].T,
                            mode=win.steps[0].mode, zmp_from=cur.zmp_from, ds_ratio=cur.ds_ratio)
        self.f_next, self.next_side = win.steps[1].pose.copy(), win.steps[1].side
        self.T_next, self.next_mode = win.steps[1].T, win.steps[1].mode
        self._last = win
        self._swing_from_now = self._swing_at(t, -cur.side) if c["retarget_swing"] else None
        plan = self._to_plan(win)
        self._last_plan = plan
        return plan

    def _swing_at(self, t: float, side: int):
        """(x, y) of foot ``side`` in the last Plan at t (None before the first step's plan)."""
        p = self._last_plan
        if p is None:
            return None
        i = int(np.clip(np.searchsorted(p.t_s, t - 1e-9), 0, len(p.t_s) - 1))
        return np.asarray((p.l_sole if side > 0 else p.r_sole)[i, :2], float).copy()

    def _measure_foothold(self, t: float, state: RobotState) -> None:
        """The running step's support foot where it landed (kinematic odometry), not where it was
        planned: while both feet are down (the double support of walking; the first cycle of a
        run/hop step), support = previous support's place + the measured displacement between
        the soles (leg FK of the measured joint angles, rotated by the IMU roll and pitch; yaw is
        not planned, R_z = I). Off by default (``measured_footholds``)."""
        cur = self.current
        if cur is None or not (cur.t_start != self._measured_t or self._in_double(cur, t)):
            return
        if self._fk is None:
            from nao_gait_nodes.control.kinematics import LegKinematics, rpy_matrix
            self._fk, self._rpy = LegKinematics(), rpy_matrix
        soles = self._fk.fk_joints(np.asarray(state.joint_pos, float))
        R = self._rpy(float(state.torso_rpy[0]), float(state.torso_rpy[1]), 0.0)
        sup, oth = ("left", "right") if cur.side > 0 else ("right", "left")
        d = R @ (soles[sup][0] - soles[oth][0])
        if self._prev_support_pose is None or cur.side == self._prev_support_side:
            return                                         # hop (same foot) or first step: keep the plan
        cur.pose = np.asarray(self._prev_support_pose, float) + d[:2]
        self._measured_t, self._measured_side_of = cur.t_start, cur.side

    def _in_double(self, cur: Step, t: float) -> bool:
        lim = self.cfg["mode"][cur.mode]
        ds = cur.ds_ratio if cur.ds_ratio is not None else float(lim["double_support_ratio"])
        return float(lim["flight_s"]) == 0 and t - cur.t_start < ds * cur.T

    def _kinematic_dcm_increment(self, state: RobotState, com, vel, z: float, cur: Step) -> np.ndarray:
        """The measured DCM error beyond the deadband, as a CoM velocity change [m/s] (every cycle).

        Measured: xi_m = c_rel + v_rel / omega of the CoM relative to the running step's support
        sole (state_estimation.KinematicDcm: encoders + IMU + the model). Planned: the start state's
        xi_p = c + c_dot / omega - f_support. The part of xi_m - xi_p beyond ``kinematic_dcm_deadband_m``
        moves the start DCM (as the velocity omega * excess; the CoM position stays on the plan, so
        the stabilizer's reference stays continuous) every cycle, so the planner plans from the
        measured DCM up to the deadband. Before the first step (double support on both feet) none."""
        c = self.cfg
        if self._kdcm is None:
            from .state_estimation import KinematicDcm
            self._kdcm = KinematicDcm()
        w = math.sqrt(float(c["g_mps2"]) / max(z, 1e-3))
        c_rel, v_rel = self._kdcm.relative(state.joint_pos, state.joint_vel, float(state.torso_rpy[0]),
                                           float(state.torso_rpy[1]), state.gyro, cur.side)
        xi_m = c_rel + v_rel / w
        xi_p = np.asarray(com[:2], float) + np.asarray(vel[:2], float) / w - np.asarray(cur.pose, float)
        err = xi_m - xi_p
        dead = np.asarray(c["kinematic_dcm_deadband_m"], float)
        excess = np.sign(err) * np.maximum(np.abs(err) - dead, 0.0)
        self.last_dcm_error = err
        return excess * w

    def _imu_dcm_increment(self, state: RobotState, z: float) -> np.ndarray:
        """The measured DCM error beyond the deadband, as a CoM velocity change [m/s] (each part once).

        The inclination error of eq. (1)'s geometry: Δx = z0 Δθ, Δẋ = z0 ω_gyro (pitch -> x,
        roll -> -y), its DCM ξ = Δx + Δẋ/ω. Nominal stepping tilts the NAO every step, so only the
        part beyond ``imu_dcm_deadband_m`` counts; it enters the start state once (the plan keeps
        it), until ξ falls back inside the deadband."""
        c = self.cfg
        w = math.sqrt(float(c["g_mps2"]) / max(z, 1e-3))
        roll, pitch = float(state.torso_rpy[0]), float(state.torso_rpy[1])
        gx, gy = float(state.gyro[0]), float(state.gyro[1])
        xi = np.array([z * pitch + z * gy / w, -z * roll - z * gx / w])
        dead = np.asarray(c["imu_dcm_deadband_m"], float)
        excess = np.sign(xi) * np.maximum(np.abs(xi) - dead, 0.0)
        inc = np.zeros(2)
        for a in range(2):
            if excess[a] == 0.0 or np.sign(excess[a]) != np.sign(self._imu_applied[a]) and self._imu_applied[a] != 0:
                self._imu_applied[a] = 0.0
            if abs(excess[a]) > abs(self._imu_applied[a]):
                inc[a] = excess[a] - self._imu_applied[a]
                self._imu_applied[a] = excess[a]
        return inc * w

    def _theta_at(self, t: float, which: int) -> np.ndarray:
        """The flywheel angle (which=0) or rate (1) of the last plan at t (zeros before the first)."""
        if self._last is None:
            return np.zeros(2)
        arr = self._last.theta if which == 0 else self._last.theta_d
        i = int(np.clip(np.searchsorted(self._last.t, t - 1e-9), 0, len(self._last.t) - 1))
        return np.asarray(arr[i], float).copy()

    def _mass(self) -> float:
        ev = self._evaluator
        ctx = getattr(ev, "ctx", None)
        if ctx is not None:
            return ctx.mass_kg
        from .config import model_mass_kg
        return float(self.cfg["mass_kg"]) if self.cfg["mass_kg"] is not None else model_mass_kg()

    # ------------------------------------------------------------------ Plan
    def _feet(self, res: ModeResult, t: float):
        """Sole poses (x, y, z) and support at time t from the winner's steps."""
        c = self.cfg
        gz = self.ground_z
        steps = res.steps
        i = 0
        while i < len(steps) - 1 and t >= steps[i].t_end - 1e-9:
            i += 1
        s = steps[i]
        lim = c["mode"][s.mode]
        tau = t - s.t_start
        # the swinging foot lifts from the previous support (walk/run); after a hop it is the held foot
        swing_from = steps[i - 1].pose if i > 0 and steps[i - 1].side != s.side else self.swing_from
        sup = np.array([*s.pose, gz, 0.0])
        land = steps[i + 1] if i + 1 < len(steps) else s
        fl = float(lim["flight_s"])
        flight = fl > 0 and tau >= s.T - fl - 1e-9
        h = float(c["swing_height_m"])
        if land.side != s.side:             # walk / run: the other foot swings to the next support
            if fl > 0:
                ph = tau / s.T
            else:
                T_ds = float(lim["double_support_ratio"]) * s.T
                ph = (tau - T_ds) / (s.T - T_ds)
            swing = swing_pose(np.array([*swing_from, gz, 0.0]), np.array([*land.pose, gz, 0.0]), ph, h,
                               c["swing_profile"], float(c["swing_ramp_fraction"]))
            if i == 0 and self._swing_from_now is not None:
                swing[:2] = self._retarget(swing_from, land.pose, ph, self._phase_now)
            if flight:                       # the take-off foot leaves the ground too
                sup[2] += float(c["flight_foot_lift_m"]) * math.sin(math.pi * (tau - (s.T - fl)) / fl)
            feet = {s.side: sup, -s.side: swing}
            double = fl == 0 and tau < float(lim["double_support_ratio"]) * s.T
        else:                                # hop: the support foot jumps to its next place
            if flight:
                ph = (tau - (s.T - fl)) / fl
                sup = swing_pose(np.array([*s.pose, gz, 0.0]), np.array([*land.pose, gz, 0.0]), ph,
                                 float(c["flight_foot_lift_m"]), c["swing_profile"], float(c["swing_ramp_fraction"]))
            held = np.array([*(swing_from + (s.pose - steps[0].pose)), gz + h, 0.0])
            feet = {s.side: sup, -s.side: held}
            double = False
        support = 0.0 if double else float(s.side)
        return feet[1], feet[-1], support, flight

    def _swing_phase(self, res: ModeResult, t: float) -> float:
        """Swing phase of the running step 0 at t (as in :meth:`_feet`)."""
        s = res.steps[0]
        lim = self.cfg["mode"][s.mode]
        tau = t - s.t_start
        if float(lim["flight_s"]) > 0:
            return tau / s.T
        T_ds = float(lim["double_support_ratio"]) * s.T
        return (tau - T_ds) / (s.T - T_ds)

    def _retarget(self, p_from, p_to, ph: float, ph_now: float) -> np.ndarray:
        """The swing's (x, y) re-targeted mid-swing: from where the last plan had the foot at
        t_now (phase ph_now) to the (possibly modified) landing p_to over the remaining phase,
        with the remaining part of the same blend s(ph) (``swing_profile``):

            p(ph) = p_now + (s(ph) - s(ph_now)) / (1 - s(ph_now)) (p_to - p_now)

        continuous at t_now, exact at the landing, and equal to the original blend
        p_from + s(ph) (p_to - p_from) while the landing does not change."""
        if self.cfg["swing_profile"] == "quintic":
            blend = smooth01
        else:
            blend = lambda x: smooth_trapezoid01(x, float(self.cfg["swing_ramp_fraction"]))
        p_now = self._swing_from_now
        s_now = float(blend(float(np.clip(ph_now, 0.0, 1.0))))
        if ph_now <= 0.0:
            p_now = np.asarray(p_from, float)        # still on the ground at lift-off: the usual blend
        if s_now >= 1.0 - 1e-9:
            return np.asarray(p_to, float).copy()
        s = float(blend(float(np.clip(ph, 0.0, 1.0))))
        if ph <= ph_now:
            return np.asarray(p_now, float).copy()
        return p_now + (s - s_now) / (1.0 - s_now) * (np.asarray(p_to, float) - p_now)

    def _to_plan(self, res: ModeResult) -> Plan:
        n = len(res.t)
        self._phase_now = self._swing_phase(res, float(res.t[0]))
        L = np.empty((n, 4)); R = np.empty((n, 4)); sup = np.empty(n); flight = np.zeros(n)
        for k, tk in enumerate(res.t):
            l, r, s, f = self._feet(res, float(tk))
            L[k], R[k], sup[k], flight[k] = l, r, s, float(f)
        L[:, 3], R[:, 3] = self.l0[3], self.r0[3]
        com = res.com.copy()
        com[:, 2] += self.ground_z
        zmp = np.where(np.isnan(res.zmp), res.com[:, :2], res.zmp)    # flight: no ZMP, the CoM's ground point
        return Plan(t_s=res.t, com=com, zmp=zmp, dcm=res.dcm, l_sole=L, r_sole=R, support=sup,
                    torso_pitch=res.theta[:, 0], com_vel=res.com_vel, zmp_ref=res.zmp_des,
                    ankle_offset=np.zeros((n, 2)), flight=flight, torso_roll=res.theta[:, 1])
