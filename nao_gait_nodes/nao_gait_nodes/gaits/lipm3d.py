"""3D-LIPM gait after Graf & Röfer 2010 (thesis slides "A 3D LIPM gait", Algorithm 1). ROS-free.

Model
-----
The CoM moves as a 3D linear inverted pendulum about an origin fixed on the
support foot (the support sole centre shifted by ``r``). Per horizontal axis
(thesis slide "3D LIPM", Graf & Röfer eq. (1)-(2), Kajita 2001)::

    x(t)  = x_0 cosh(k_c t) + ẋ_0 sinh(k_c t) / k_c,      k_c = sqrt(g / h)
    ẋ(t)  = k_c x_0 sinh(k_c t) + ẋ_0 cosh(k_c t)

The gait has no double-support phase: one pendulum hands over to the next
when the two-pendulum connection conditions hold (slide "Two facing inverted
pendulums")::

    r̄_y + s̄_y + r_y = x̄_y(t̄_b) + x_y(t_e)        (positions meet)
    ẋ_y(t_e)        = ẋ̄_y(t̄_b)                     (velocities meet)

and Algorithm 1 finds the switch time t_e (see :func:`step_duration`).

Which form of Algorithm 1 is implemented
----------------------------------------
The slides write the conditions in "facing" coordinates: each pendulum's
lateral coordinate is measured from its own origin *towards the other
pendulum*, so both x_0y and x̄_0y are positive apex distances and the sum of
the two CoM coordinates is the origin distance r̄_y + s̄_y + r_y. In those
coordinates the CoM leaves the current pendulum with ẋ_y(t_e) > 0 and enters
the next one moving towards its origin, i.e. at a time t̄_b < 0 before the
next apex. The velocity condition then reads, as magnitudes,
x_0y sinh(k_c t_e) = x̄_0y sinh(k_c |t̄_b|), so

    t̄_b = -(1/k_c) arcsinh( x_0y sinh(k_c t_e) / x̄_0y )

The slides' lines 3 and 8 print this without the minus sign (that is the same
equation written with signed world coordinates, where x_0y and x̄_0y have
opposite signs); line 8 (the red x_0y) recomputes t̄_b once more from the
*current* pendulum's apex x_0y and the converged t_e, so that the returned
(t_e, t̄_b) pair satisfies the velocity condition exactly. That is what
:func:`step_duration` does. The update Δt_e = residual / (2 ẋ_y(t_e)) is the
slide's quasi-Newton step (d/dt_e of x̄_y(t̄_b) + x_y(t_e) ≈ 2 ẋ_y(t_e) near a
symmetric hand-over).

Sagittal direction
------------------
The switch time comes from the lateral pendulum; in the sagittal direction
the next origin (the landing foot) is placed so that the CoM velocity at the
end of the *next* step equals the steady-state hand-over velocity of the
commanded speed (a one-step dead-beat choice of s̄_x, see
:func:`sagittal_origin`). In steady walking this gives the symmetric
pendulum with step length v·T.

Closed loop
-----------
Graf & Röfer re-initialise the pendulum from the observed CoM at every
motion frame. :meth:`Lipm3dGait.plan` does the same: the CoM state used to
re-plan the current step is the planned state plus ``closed_loop_gain`` times
the innovation (observed − planned). The observation comes, by
``closed_loop_source``, from the sensors (:class:`SensorComEstimator`: leg
forward kinematics of the joint encoders, the model's CoM and the IMU tilt,
relative to the support sole), from ``RobotState.predicted`` (the state
manager's stabilizer-corrected model state) or from an estimator set by
:meth:`Lipm3dGait.set_com_estimator`. A steady innovation is a tracking bias
of the lower tiers, not a pendulum state: a slow filter
(``innovation_bias_tau_s``) removes it, and each innovation is bounded
(``max_innovation_*``), so a biased or noisy estimate cannot throw the
pendulum, while a push (a sudden innovation) re-times the step through
Algorithm 1 and moves the next foot placement.

Plan
----
CoM from the pendulum pieces; ZMP = the pendulum origin (support sole centre
+ r); the swing sole moves on a minimum-jerk profile with a 16φ²(1−φ)² lift;
``support`` is ±1, and 0 while the swing sole is planned lower than
``double_support_height_m`` (both feet share the ground around the hand-over,
which the pendulum itself makes instantly). The landing targets come from the
command (lateral and turning strides on the steps of the leading foot, as in
footsteps.py) with the sagittal placement of :func:`sagittal_origin`; the
step timing is Algorithm 1's, so the fixed-timing FootstepPlanner is not used.
The sideward stride is vy times the cycle (``lateral_stride_period``: the two
last single supports as timed, or 2 T); the sagittal placement is clamped to
``max_step_x_m``, and a clamped placement cannot take a speed error back (the
pendulum then runs away: 0.325 m/s with 0.10 m, issue 8 part B).

The observer re-times every step through Algorithm 1 (Graf & Röfer: the support
foot alternates when the connection conditions hold, so the step lasts what the
observed lateral state gives, not ``step_duration_s``); with ``closed_loop_gain``
0 the steps last T. The apex distance sets the duration steeply
(T = 2 arcosh(D / 2x_0) / k_c: 1 mm closer to the support origin is ~16 ms more
per step at T = 0.2 s), so a millimetre-size systematic error of the observed
lateral state stretches every step. Two were found on the simulated NAO (issue 8
part U, sway run, T = 0.2 s): the observer's velocity low-pass lags the ground
truth by 40 ms at the gait frequency, which near each apex reads as motion towards
the support foot (removed by ``innovation_velocity_filtered``: steps 0.242 ->
0.220 s); and the loaded support hip roll sags, so the feet land ~2.3 mm narrower
than planned and relative to each support foot the CoM is ~1.5 mm closer than
planned, an offset that alternates with the support side (removed below the gait, by the
stabilizer's servo-sag feed-forward, on for lipm3d: steps 0.201 s).
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, List, Optional, Tuple

import numpy as np

from nao_gait_nodes.gaits.gait_api import Plan, RobotState, feet_side_by_side, settle_plan, standing_plan

from nao_gait_nodes import CONFIG_DIR  # noqa: E402  (the package's config/)


# ---------------------------------------------------------------------------
# configuration
# ---------------------------------------------------------------------------
# the package's one config loader (YAML defaults + checked overrides), re-exported here
from nao_gait_nodes.gaits.footsteps import load_config  # noqa: E402,F401


def clamp_command(cfg: dict, vx: float, vy: float, wz: float) -> np.ndarray:
    """The walk command (vx, vy [m/s], wz [rad/s]) clamped to the gait's speed limits
    (cfg keys max_speed_x_mps, max_speed_back_mps, max_speed_y_mps, max_turn_radps)."""
    for n, v in (("vx", vx), ("vy", vy), ("wz", wz)):
        if not math.isfinite(float(v)):
            raise ValueError(f"set_command: {n} must be finite, got {v}")
    return np.array([
        float(np.clip(vx, -cfg["max_speed_back_mps"], cfg["max_speed_x_mps"])),
        float(np.clip(vy, -cfg["max_speed_y_mps"], cfg["max_speed_y_mps"])),
        float(np.clip(wz, -cfg["max_turn_radps"], cfg["max_turn_radps"]))])


def _positive(cfg: dict, *keys: str) -> None:
    for k in keys:
        v = cfg[k]
        if not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
            raise ValueError(f"parameter {k} must be a positive number, got {v!r}")


# ---------------------------------------------------------------------------
# pendulum equations
# ---------------------------------------------------------------------------
def pendulum_constant(g_mps2: float, h_m: float) -> float:
    """k_c = sqrt(g / h) [1/s] (thesis slide "3D LIPM")."""
    if g_mps2 <= 0 or h_m <= 0:
        raise ValueError(f"g and h must be positive, got g={g_mps2}, h={h_m}")
    return math.sqrt(g_mps2 / h_m)


def lipm_state(x0, xd0, t, k_c: float):
    """Analytic LIPM solution (thesis slide "3D LIPM"; Graf & Röfer eq. (1), (2)).

    x(t) = x_0 cosh(k_c t) + ẋ_0 sinh(k_c t)/k_c;  ẋ(t) = k_c x_0 sinh(k_c t) + ẋ_0 cosh(k_c t).
    Works element-wise on arrays. Returns (x, ẋ).
    """
    if k_c <= 0:
        raise ValueError(f"k_c must be positive, got {k_c}")
    t = np.asarray(t, dtype=float)
    c, s = np.cosh(k_c * t), np.sinh(k_c * t)
    return x0 * c + xd0 * s / k_c, k_c * x0 * s + xd0 * c


def apex_from_state(x: float, xd: float, k_c: float, min_apex_m: float = 1e-4) -> Tuple[float, float]:
    """Apex form of a lateral pendulum state: x(τ) = x_0 cosh(k_c τ) with τ = time since the apex.

    From the orbital energy: x_0² = x² − ẋ²/k_c², τ = artanh(ẋ / (k_c x)) / k_c.
    Where the state has no apex on this side of the origin (x ≤ 0 or
    |ẋ| ≥ k_c x: the CoM passes over the origin), x_0 is clamped to
    ``min_apex_m`` and τ is taken from the position, so the step is ended as soon
    as the connection conditions allow. Returns (x_0, τ).
    """
    if x > 0 and abs(xd) < k_c * x:
        x0 = math.sqrt(max(x * x - (xd / k_c) ** 2, 0.0))
        if x0 >= min_apex_m:
            return x0, math.atanh(xd / (k_c * x)) / k_c
    x0 = min_apex_m
    tau = math.acosh(max(x, x0) / x0) / k_c
    return x0, math.copysign(tau, xd if xd != 0 else 1.0)


@dataclass
class StepDurationResult:
    t_e: float          # end of the current single support, relative to its apex [s]
    t_b_next: float     # start of the next single support, relative to the next apex [s] (< 0)
    iterations: int
    converged: bool
    residual_m: float   # r̄_y + s̄_y + r_y − (x̄_y(t̄_b) + x_y(t_e)) at the result


def step_duration(x0y: float, x0y_next: float, origin_distance_m: float, k_c: float,
                  t_e_guess: Optional[float] = None, eps_s: float = 1e-6,
                  max_iterations: int = 50) -> StepDurationResult:
    """Algorithm 1 of the thesis (Graf & Röfer 2010): the switch time t_e.

    ``x0y`` / ``x0y_next``: apex distances x_0y, x̄_0y (> 0) of the current and next
    pendulum in facing coordinates; ``origin_distance_m`` = r̄_y + s̄_y + r_y.
    Iterates t̄_b = −arcsinh(x_0y sinh(k_c t_e)/x̄_0y)/k_c, ẋ_y(t_e) = k_c x_0y sinh(k_c t_e),
    Δt_e = (r̄_y + s̄_y + r_y − (x̄_y(t̄_b) + x_y(t_e))) / (2 ẋ_y(t_e)) until |Δt_e| < ε,
    then recomputes t̄_b (line 8). See the module docstring for the sign of t̄_b.
    If the two pendulums cannot meet later than the apex (x_0y + x̄_0y ≥ distance)
    the result is t_e = 0 with ``converged=False``.
    """
    for name, v in (("x0y", x0y), ("x0y_next", x0y_next), ("origin distance", origin_distance_m),
                    ("k_c", k_c), ("eps_s", eps_s)):
        if not math.isfinite(v) or v <= 0:
            raise ValueError(f"step_duration: {name} must be positive and finite, got {v}")

    def tb_of(te):
        return -math.asinh(x0y * math.sinh(k_c * te) / x0y_next) / k_c

    def residual(te):
        tb = tb_of(te)
        return origin_distance_m - (x0y_next * math.cosh(k_c * tb) + x0y * math.cosh(k_c * te))

    if x0y + x0y_next >= origin_distance_m:
        return StepDurationResult(0.0, 0.0, 0, False, residual(0.0))
    if t_e_guess is None or not t_e_guess > 0:
        # line 1: the symmetric hand-over of the mean apex, x̄_0 cosh(k t) = distance / 2
        t_e_guess = math.acosh(max(origin_distance_m / (x0y + x0y_next), 1.0 + 1e-9)) / k_c
        t_e_guess = max(t_e_guess, 1e-3)
    te = t_e_guess
    for i in range(1, max_iterations + 1):
        xd_te = k_c * x0y * math.sinh(k_c * te)                 # line 4
        dte = residual(te) / (2.0 * xd_te)                      # line 5
        new = te + dte                                          # line 6
        if new <= 0:                                            # keep the iterate after the apex
            new = te / 2.0
        te = new
        if abs(dte) < eps_s:                                    # line 7
            return StepDurationResult(te, tb_of(te), i, True, residual(te))  # line 8
    return StepDurationResult(te, tb_of(te), max_iterations, False, residual(te))


@functools.lru_cache(maxsize=1024)
def apex_for_duration(distance_in_m: float, distance_out_m: float, step_duration_s: float,
                      k_c: float) -> float:
    """Apex distance x_0y that makes a phase last ``step_duration_s`` in periodic walking.

    A phase entered across origin distance D_in and left across D_out, with equal
    apex distances on both pendulums, lasts (arcosh(D_in/2x_0) + arcosh(D_out/2x_0))/k_c
    (from the connection conditions with x_0y = x̄_0y). Solved for x_0 by bisection;
    for D_in = D_out = D this is x_0 = D / (2 cosh(k_c T / 2)).

    A pure function of its four floats, memoised: every 20 ms plan asks again for the phases it
    planned before (the same pendulum origins while the command holds), 36 bisection steps each.
    """
    if min(distance_in_m, distance_out_m, step_duration_s, k_c) <= 0:
        raise ValueError("apex_for_duration: distances, duration and k_c must be positive")
    lo, hi = 1e-9, 0.5 * min(distance_in_m, distance_out_m)

    def dur(a):
        return (math.acosh(max(distance_in_m / (2 * a), 1.0)) + math.acosh(max(distance_out_m / (2 * a), 1.0))) / k_c

    if dur(hi) >= step_duration_s:
        return hi
    for _ in range(200):            # duration falls monotonically with the apex distance
        mid = 0.5 * (lo + hi)
        if dur(mid) > step_duration_s:
            lo = mid
        else:
            hi = mid
        if hi - lo < 1e-12:
            break
    return 0.5 * (lo + hi)


def com_swing_offset(step_duration_s, origin_distance_m: float, k_c: float):
    """CoM swinging offset of periodic LIPM walking [m] vs. step duration T.

    Half peak-to-peak lateral excursion: the CoM crosses the midline at the
    hand-over and turns at the apex x_0 = D/(2 cosh(k_c T/2)) from the origin, so
    offset(T) = D/2 · (1 − 1/cosh(k_c T/2)) with D the distance of the pendulum
    origins. Monotonically increasing in T (thesis figure "CoM swinging offset vs.
    step duration"); array input allowed.
    """
    if origin_distance_m <= 0 or k_c <= 0:
        raise ValueError("com_swing_offset: origin distance and k_c must be positive")
    T = np.asarray(step_duration_s, dtype=float)
    if np.any(T < 0):
        raise ValueError("com_swing_offset: step duration must be >= 0")
    return 0.5 * origin_distance_m * (1.0 - 1.0 / np.cosh(0.5 * k_c * T))


def steady_handover_speed(step_length_m: float, step_duration_s: float, k_c: float) -> float:
    """Sagittal CoM speed at the hand-over of symmetric periodic walking.

    x(t) = ẋ_0 sinh(k_c t)/k_c on [−T/2, T/2] covers s = 2 ẋ_0 sinh(k_c T/2)/k_c, so the
    hand-over speed is ẋ_0 cosh(k_c T/2) = k_c s / (2 tanh(k_c T/2)).
    """
    if step_duration_s <= 0:
        raise ValueError("step duration must be positive")
    return k_c * step_length_m / (2.0 * math.tanh(0.5 * k_c * step_duration_s))


def sagittal_origin(x_e: float, xd_e: float, next_duration_s: float, target_speed_end: float,
                    k_c: float) -> float:
    """Sagittal position of the next pendulum origin (one-step dead-beat foot placement).

    With the CoM at (x_e, ẋ_e) at the hand-over, the next pendulum starts at
    x̄_b = x_e − ō; its end speed after T̄ is k_c x̄_b sinh(k_c T̄) + ẋ_e cosh(k_c T̄).
    Setting that to ``target_speed_end`` gives ō = x_e − (v* − ẋ_e cosh(k_c T̄))/(k_c sinh(k_c T̄)).
    """
    kt = k_c * next_duration_s
    xb = (target_speed_end - xd_e * math.cosh(kt)) / (k_c * math.sinh(kt))
    return x_e - xb


# ---------------------------------------------------------------------------
# swing foot and frames
# ---------------------------------------------------------------------------
def smooth_step(phi):
    """Minimum-jerk profile 10φ³ − 15φ⁴ + 6φ⁵ on [0, 1] (zero velocity and acceleration at the ends)."""
    phi = np.clip(phi, 0.0, 1.0)
    return phi ** 3 * (10 - 15 * phi + 6 * phi ** 2)


def lift_profile(phi):
    """Swing height profile 16 φ² (1−φ)², 1 at mid swing, zero height and velocity at the ends."""
    phi = np.clip(phi, 0.0, 1.0)
    return 16.0 * phi ** 2 * (1.0 - phi) ** 2


def _rot(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s], [s, c]])


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


@dataclass
class Phase:
    """One single-support phase: a pendulum about ``origin`` in the support foot's yaw frame."""
    side: int                 # +1 left support, -1 right support
    foot: np.ndarray          # support sole pose (x, y, z, yaw), world
    origin: np.ndarray        # pendulum origin (x, y), world
    t0: float                 # time of c0 [s]
    c0: np.ndarray            # CoM (u, w, du, dw) at t0, relative to origin, support frame
    t1: float = math.inf      # hand-over time [s]
    swing_from: np.ndarray = field(default_factory=lambda: np.zeros(4))
    swing_to: np.ndarray = field(default_factory=lambda: np.zeros(4))
    swing_t0: float = 0.0
    lift: bool = True
    x0y: float = 0.0          # apex distance of this pendulum (facing coordinates)
    alg1: Optional[StepDurationResult] = None

    @property
    def yaw(self) -> float:
        return float(self.foot[3])

    def com_local(self, t, k_c):
        """(u, w, du, dw) relative to the origin in the support frame at time(s) t."""
        tau = np.asarray(t, dtype=float) - self.t0
        u, du = lipm_state(self.c0[0], self.c0[2], tau, k_c)
        w, dw = lipm_state(self.c0[1], self.c0[3], tau, k_c)
        return u, w, du, dw

    def com_world(self, t, k_c):
        u, w, du, dw = self.com_local(t, k_c)
        R = _rot(self.yaw)
        pos = np.stack([u, w], axis=-1) @ R.T + self.origin
        vel = np.stack([du, dw], axis=-1) @ R.T
        return pos, vel

    def swing_pose(self, t):
        t = np.asarray(t, dtype=float)
        span = max(self.t1 - self.swing_t0, 1e-6)
        phi = (t - self.swing_t0) / span
        s = smooth_step(phi)[..., None]
        a, b = self.swing_from, self.swing_to.copy()
        b[3] = a[3] + _wrap(b[3] - a[3])
        pose = a + (b - a) * s
        if self.lift:
            pose[..., 2] = pose[..., 2] + self._lift_m * lift_profile(phi)
        return pose

    _lift_m: float = 0.0


# ---------------------------------------------------------------------------
# the observed CoM (closed loop)
# ---------------------------------------------------------------------------
class SensorComEstimator:
    """CoM observed from the sensors, relative to the support sole (Graf & Röfer's closed loop).

    Joint encoders give the support sole in the torso frame (leg forward kinematics) and the
    CoM in the torso frame (the model's masses); the IMU gives the torso roll and pitch. With
    the support sole where the plan put it, com_world = sole + R_torso (c_torso − p_sole).
    The velocity is the difference quotient of the sole-relative CoM, low-pass filtered by
    ω_c / (s + ω_c) (``com_velocity_omega_c_radps``); across a support change the quotient is
    taken relative to the previous support sole at both instants. :meth:`expected_velocity` gives
    the planned velocity through the same filter (the like-with-like velocity innovation).
    Needs :mod:`nao_gait_nodes.control.kinematics` (and MuJoCo for the CoM model).
    """

    def __init__(self, cfg: dict, kinematics=None, com_model=None):
        from nao_gait_nodes.control import kinematics as kin_mod     # lazy: the pure pendulum code needs no MuJoCo
        self._km = kin_mod
        self.kin = kinematics if kinematics is not None else kin_mod.LegKinematics()
        if com_model is None and cfg.get("com_model", "mujoco") == "mujoco":
            com_model = kin_mod.CoMModel()
        self.com_model = com_model
        self.omega_c = float(cfg["com_velocity_omega_c_radps"])
        self._last = None        # (t, side, rel)
        self.vel = np.zeros(2)
        self._expected = None    # (t, filtered planned velocity, planned velocity) of expected_velocity()

    def relative(self, state, support: int) -> np.ndarray:
        """CoM minus support sole, world axes rotated by the torso yaw relative to that sole."""
        side = "left" if support > 0 else "right"
        q = np.asarray(state.joint_pos, dtype=float)
        p_sole, R_sole = self.kin.fk(side, q[self._km.LEG_SLOTS[side]])
        c_t = self.com_model.com_in_torso(q) if self.com_model is not None else self.kin.com_offset
        roll, pitch = float(state.torso_rpy[0]), float(state.torso_rpy[1])
        R_rp = self._km.rpy_matrix(roll, pitch, 0.0)
        Rs = R_rp @ R_sole                       # sole orientation with the torso yaw set to 0
        yaw_sole = math.atan2(Rs[1, 0], Rs[0, 0])
        v = R_rp @ (c_t - p_sole)
        return (_rot(-yaw_sole) @ v[:2])         # in the sole's yaw frame

    def __call__(self, state, l_sole, r_sole, support):
        sole = np.asarray(l_sole if support > 0 else r_sole, dtype=float)
        rel = self.relative(state, support)
        pos = sole[:2] + _rot(sole[3]) @ rel
        t = float(state.t_s)
        if self._last is not None and t > self._last[0]:
            t0, side0, rel0 = self._last
            dt = t - t0
            if side0 == support:
                raw = _rot(sole[3]) @ (rel - rel0) / dt
            else:
                # a support change: the difference quotient of the CoM relative to the previous
                # support sole at both instants (the two soles' planned poses differ from the real
                # ones, so a difference across the two frames would take the landing error for a
                # velocity); the filter then runs on every sample
                prev = np.asarray(l_sole if side0 > 0 else r_sole, dtype=float)
                raw = _rot(prev[3]) @ (self.relative(state, side0) - rel0) / dt
            a = math.exp(-self.omega_c * dt)
            self.vel = a * self.vel + (1 - a) * raw
        self._last = (t, support, rel)
        return pos, self.vel.copy()

    def expected_velocity(self, t_s: float, planned_vel) -> np.ndarray:
        """The planned CoM velocity as this estimator would report it [m/s]: the planned velocity
        through the same filter at the same instants (the mean planned velocity over the interval
        in place of the difference quotient, then ω_c / (s + ω_c), on every sample as in
        :meth:`__call__`). Observed minus this compares like with like: the filter's lag (about
        40 ms at the 2.5 Hz lateral sway of T = 0.2 s with ω_c = 20 rad/s, measured against the
        ground truth) is not taken for a velocity error. Call it once per observation, at the
        observation's time."""
        v = np.asarray(planned_vel, dtype=float).reshape(-1)[:2].copy()
        t = float(t_s)
        if self._expected is None:
            self._expected = (t, v.copy(), v)
            return v.copy()
        t0, vf, v_prev = self._expected
        if t > t0:
            a = math.exp(-self.omega_c * (t - t0))
            vf = a * vf + (1 - a) * 0.5 * (v + v_prev)
        self._expected = (t, vf, v)
        return vf.copy()


# ---------------------------------------------------------------------------
# the gait
# ---------------------------------------------------------------------------
class Lipm3dGait:
    """Closed-loop 3D-LIPM gait (Graf & Röfer 2010) behind the :class:`GaitGenerator` interface."""

    name = "lipm3d"

    def __init__(self, config: Optional[dict] = None):
        self.cfg = load_config("lipm3d", config)
        c = self.cfg
        _positive(c, "g_mps2", "com_height_m", "step_duration_s", "min_step_duration_s",
                  "max_step_duration_s", "foot_spacing_m", "eps_s", "max_iterations", "horizon_s",
                  "plan_dt_s", "plan_period_s", "stop_settle_s", "stop_stance_tolerance_m")
        if c["lateral_stride_period"] not in ("nominal", "measured"):
            raise ValueError(f"lateral_stride_period must be nominal or measured, got {c['lateral_stride_period']!r}")
        if c["closed_loop_source"] not in ("sensors", "predicted", "none"):
            raise ValueError(f"closed_loop_source must be sensors, predicted or none, got {c['closed_loop_source']!r}")
        if not isinstance(c["innovation_velocity_filtered"], bool):   # YAML "no" as a string would be truthy
            raise ValueError(f"innovation_velocity_filtered must be true or false, got {c['innovation_velocity_filtered']!r}")
        if not 0.0 <= c["closed_loop_gain"] <= 1.0:
            raise ValueError(f"closed_loop_gain must be in [0, 1], got {c['closed_loop_gain']}")
        if c["foot_spacing_m"] + 2 * c["r_y_m"] <= 0:
            raise ValueError("foot_spacing_m + 2 r_y_m must be positive (pendulum origins must not cross)")
        self.k_c = pendulum_constant(c["g_mps2"], c["com_height_m"])
        self._cmd = np.zeros(3)
        self._phase: Optional[Phase] = None
        self._stand: Optional[dict] = None
        self._estimator: Optional[Callable] = None
        self._bias = np.zeros(4)
        self._bias_t: Optional[float] = None
        self._durations: List[float] = []
        self.last_phases: List[Phase] = []

    # -- interface -----------------------------------------------------------
    def set_com_estimator(self, fn: Optional[Callable]) -> None:
        """``fn(state, l_sole, r_sole, support) -> (com_xy, com_vel_xy)`` in world [m, m/s], or None.

        l_sole / r_sole: the planned sole poses at the state's time, support: +1 left, -1 right.
        Its result is blended into the pendulum state at every plan (closed loop)."""
        self._estimator = fn

    def reset(self, state: RobotState, l_sole: np.ndarray, r_sole: np.ndarray) -> None:
        l_sole = np.asarray(l_sole, dtype=float).reshape(-1)
        r_sole = np.asarray(r_sole, dtype=float).reshape(-1)
        if l_sole.shape != (4,) or r_sole.shape != (4,):
            raise ValueError("reset: l_sole and r_sole must be (x, y, z, yaw)")
        mid = 0.5 * (l_sole[:2] + r_sole[:2])
        yaw = math.atan2(math.sin(l_sole[3]) + math.sin(r_sole[3]), math.cos(l_sole[3]) + math.cos(r_sole[3]))
        mid = mid + _rot(yaw) @ np.array([self.cfg["r_x_m"], 0.0])   # standing CoM above the origins' midpoint
        self._stand = {"l": l_sole.copy(), "r": r_sole.copy(), "com": np.array([mid[0], mid[1]]),
                       "t": float(state.t_s) if state is not None else 0.0}
        self._phase = None
        self._settle = None
        self._cmd = np.zeros(3)
        self._bias = np.zeros(4)
        self._bias_t = None
        self._durations = []     # the last two completed single-support durations [s]

    def set_command(self, vx: float, vy: float, wz: float) -> None:
        self._cmd = clamp_command(self.cfg, vx, vy, wz)

    @property
    def command(self) -> np.ndarray:
        return self._cmd.copy()

    @property
    def phase(self) -> Optional[Phase]:
        return self._phase

    def plan(self, t_s: float, state: RobotState) -> Plan:
        if self._stand is None:
            raise ValueError("plan() called before reset()")
        t_s = float(t_s)
        if self._phase is None:
            if not np.any(self._cmd != 0):
                return self._standing_plan(t_s)
            self._settle = None
            self._bias, self._bias_t = np.zeros(4), None       # a new walk: no tracking bias known yet
            self._durations = []
            self._phase = self._start_phase(t_s)
        ph = self._phase
        # hand-overs that are due
        guard = 0
        while t_s >= ph.t1 and guard < 20:
            if self._stops_at_handover(ph):
                return self._standing_plan(t_s)
            if not getattr(ph, "start", False):
                self._durations = (self._durations + [float(ph.t1 - ph.swing_t0)])[-2:]
            ph = self._next_phase(ph)
            guard += 1
        self._phase = ph
        # closed loop: re-initialise the pendulum from the (blended) CoM state at t_s
        pos, vel = ph.com_world(t_s, self.k_c)
        meas = self._measure(state, ph, t_s)
        vel_expected = vel
        expected = getattr(self._estimator, "expected_velocity", None)
        if meas is not None and expected is not None and self.cfg["innovation_velocity_filtered"]:
            # the velocity innovation against the planned velocity as the observer reports it
            # (its low-pass lag is no state error; Graf & Roefer's B-Human walk likewise compares
            # the measurement with the expected state of the measurement's time)
            vel_expected = expected(t_s, vel)
        gain = self.cfg["closed_loop_gain"]
        if meas is not None and gain > 0:
            # blend, with the innovation bounded (a bad estimate cannot throw the pendulum)
            # a steady offset between the observed and the planned CoM (position and velocity)
            # is a tracking bias of the lower tiers (CoM model, servo sag, slipping feet), not a
            # pendulum state: a slow filter (time constant innovation_bias_tau_s) estimates it
            # and only the rest is fed back
            raw = np.concatenate([meas[0] - pos, meas[1] - vel_expected])
            tau = self.cfg["innovation_bias_tau_s"]
            if tau > 0:
                # first-order low-pass over the time since the previous plan() (the planner's
                # period, plan_period_s = 0.02 s, before the first), starting from no bias: a
                # start-up transient must not be taken for a steady bias
                dt = (t_s - self._bias_t) if self._bias_t is not None else self.cfg["plan_period_s"]
                a = 1.0 - math.exp(-max(dt, 0.0) / tau)
                self._bias = self._bias + a * (raw - self._bias)
                self._bias_t = t_s
                raw = raw - self._bias
            dp = np.clip(raw[:2], -self.cfg["max_innovation_m"], self.cfg["max_innovation_m"])
            dv = np.clip(raw[2:], -self.cfg["max_innovation_mps"], self.cfg["max_innovation_mps"])
            pos = pos + gain * dp
            vel = vel + gain * dv
        R = _rot(ph.yaw)
        ph.c0 = np.concatenate([R.T @ (pos - ph.origin), R.T @ vel])
        ph.t0 = t_s
        self._schedule(ph, t_s)
        # predict the following phases open loop
        phases = [ph]
        t_end = t_s + self.cfg["horizon_s"]
        while phases[-1].t1 < t_end and len(phases) < 50:
            nxt = self._next_phase(phases[-1])
            self._schedule(nxt, nxt.t0)
            phases.append(nxt)
        self.last_phases = phases
        return self._sample(phases, t_s, t_end)

    # -- phases --------------------------------------------------------------
    def _measure(self, state, ph: Phase, t_s):
        src = self.cfg["closed_loop_source"]
        if self._estimator is None and src == "sensors" and state is not None:
            self._estimator = SensorComEstimator(self.cfg)
        if self._estimator is not None:
            l, r = self._feet_at(ph, t_s)
            out = self._estimator(state, l, r, ph.side)
        elif state is not None and hasattr(state, "com") and hasattr(state, "com_vel"):
            out = (state.com, state.com_vel)
        elif src == "predicted" and isinstance(getattr(state, "predicted", None), dict) and "com" in state.predicted:
            # the state manager's prediction of the (stabilizer-corrected) model state at t_s
            pred = state.predicted
            if abs(float(pred.get("t_s", t_s)) - t_s) > 0.5 * self.cfg["plan_dt_s"]:
                return None
            out = (pred["com"], pred["com_vel"])
        else:
            return None
        if out is None:
            return None
        p, v = (np.asarray(a, dtype=float).reshape(-1)[:2] for a in out)
        if not (np.all(np.isfinite(p)) and np.all(np.isfinite(v))):
            raise ValueError("CoM estimate must be finite")
        return p, v

    def _feet_at(self, ph: Phase, t):
        sw = ph.swing_pose(t)
        return (ph.foot.copy(), sw) if ph.side > 0 else (sw, ph.foot.copy())

    def _origin_of(self, foot: np.ndarray, side: int) -> np.ndarray:
        off = np.array([self.cfg["r_x_m"], side * self.cfg["r_y_m"]])
        return foot[:2] + _rot(foot[3]) @ off

    def _start_phase(self, t_s: float) -> Phase:
        """First pendulum: origin under the foot that swings first, CoM at rest at the midpoint.

        The CoM then falls towards the other foot and Algorithm 1 hands over to it;
        the first real step is taken by the foot above this origin."""
        st = self._stand
        side = 1 if self._cmd[1] >= 0 else -1          # first swing foot: towards a sideward command
        foot = st["l"] if side > 0 else st["r"]
        other = st["r"] if side > 0 else st["l"]
        origin = self._origin_of(foot, side)
        R = _rot(foot[3])
        rel = R.T @ (st["com"] - origin)
        ph = Phase(side=side, foot=foot.copy(), origin=origin, t0=t_s,
                   c0=np.array([rel[0], rel[1], 0.0, 0.0]),
                   swing_from=other.copy(), swing_to=other.copy(), swing_t0=t_s, lift=False)
        ph.start = True
        return ph

    def _next_phase(self, ph: Phase) -> Phase:
        """Hand over at ph.t1: the swing foot lands on its target and becomes the support."""
        k = self.k_c
        pos, vel = ph.com_world(ph.t1, k)
        foot = ph.swing_to.copy()
        side = -ph.side
        origin = self._origin_of(foot, side)
        R = _rot(foot[3])
        c0 = np.concatenate([R.T @ (pos - origin), R.T @ vel])
        nxt = Phase(side=side, foot=foot, origin=origin, t0=ph.t1, c0=c0,
                    swing_from=ph.foot.copy(), swing_to=ph.foot.copy(), swing_t0=ph.t1, lift=True)
        nxt._lift_m = self.cfg["foot_lift_m"]
        nxt.v_prev = self._step_speed(ph)
        return nxt

    def _nominal_target(self, ph: Phase, first: bool) -> np.ndarray:
        """Nominal landing pose of the swing foot (support frame offsets from the command)."""
        c = self.cfg
        T = c["step_duration_s"]
        vx, vy, wz = self._cmd
        swing_side = -ph.side
        lat = swing_side * c["foot_spacing_m"]
        if not first and vy != 0 and np.sign(vy) == swing_side:
            # sideward stride per cycle = vy x the cycle's duration: 2 T (nominal), or the two last
            # single supports as Algorithm 1 and the closed loop timed them (lateral_stride_period)
            cycle = 2.0 * T
            if c["lateral_stride_period"] == "measured" and len(self._durations) == 2:
                cycle = float(sum(self._durations))
            lat += float(np.clip(vy * cycle, -c["max_step_y_m"], c["max_step_y_m"]))
        dyaw = 0.0 if first else float(wz * T * (1.0 if np.sign(wz) == swing_side or wz == 0 else 0.0) * 2.0)
        R = _rot(ph.yaw)
        xy = ph.foot[:2] + R @ np.array([0.0, lat])
        return np.array([xy[0], xy[1], ph.foot[2], _wrap(ph.yaw + dyaw)])

    def _step_speed(self, ph: Phase) -> float:
        """Sagittal speed aimed at by the step after ``ph``: the command, reached in increments of
        at most ``speed_change_per_step_mps`` per step (an acceleration limit)."""
        if getattr(ph, "v_aim", None) is None:
            prev = getattr(ph, "v_prev", 0.0)
            dv = float(np.clip(self._cmd[0] - prev, -self.cfg["speed_change_per_step_mps"],
                               self.cfg["speed_change_per_step_mps"]))
            ph.v_aim = prev + dv
        return ph.v_aim

    def _schedule(self, ph: Phase, t_now: float) -> None:
        """Algorithm 1 for ph.t1 and the sagittal foot placement for ph.swing_to."""
        c, k = self.cfg, self.k_c
        T = c["step_duration_s"]
        first = getattr(ph, "start", False)
        span = ph.t1 - ph.swing_t0 if math.isfinite(ph.t1) else math.inf
        frozen = (not first) and math.isfinite(span) and (t_now - ph.swing_t0) > c["swing_freeze_fraction"] * span
        target = ph.swing_to.copy() if frozen else self._nominal_target(ph, first)
        # lateral: facing coordinates of the current pendulum (towards the next origin)
        R = _rot(ph.yaw)
        nxt_origin = self._origin_of(target, -ph.side)
        d_vec = R.T @ (nxt_origin - ph.origin)
        D = -ph.side * d_vec[1]
        if D <= 1e-3:
            raise ValueError(f"pendulum origins do not face each other (distance {D:.4f} m); check foot_spacing_m/r_y_m")
        x_now = -ph.side * ph.c0[1]
        xd_now = -ph.side * ph.c0[3]
        x0, tau = apex_from_state(x_now, xd_now, k)
        D_after = c["foot_spacing_m"] + 2 * c["r_y_m"]
        x0_next = apex_for_duration(D, D_after, T, k)
        res = step_duration(x0, x0_next, D, k, eps_s=c["eps_s"], max_iterations=int(c["max_iterations"]))
        ph.x0y, ph.alg1 = x0, res
        t1 = t_now + max(res.t_e - tau, 0.0)
        # duration clamps (relative to the start of the swing)
        t1 = min(max(t1, ph.swing_t0 + (0.0 if first else c["min_step_duration_s"]), t_now),
                 ph.swing_t0 + c["max_step_duration_s"])
        ph.t1 = t1
        if not frozen:
            # sagittal dead-beat placement, in the support frame
            u_e, _, du_e, _ = ph.com_local(t1, k)
            u_e, du_e = float(u_e), float(du_e)
            tb_next = abs(res.t_b_next)
            te_next = math.acosh(max(D_after / (2 * x0_next), 1.0)) / k
            T_next = max(tb_next + te_next, c["min_step_duration_s"])
            v_cmd = self._step_speed(ph)
            v_star = steady_handover_speed(v_cmd * T_next, T_next, k)
            o_u = sagittal_origin(u_e, du_e, T_next, v_star, k)
            foot_u = o_u + (ph.origin - ph.foot[:2]) @ R[:, 0] - c["r_x_m"]
            foot_u = float(np.clip(foot_u, -c["max_step_back_m"], c["max_step_x_m"]))
            if first:
                foot_u = 0.0
            local = R.T @ (target[:2] - ph.foot[:2])
            local[0] = foot_u
            target[:2] = ph.foot[:2] + R @ local
            ph.swing_to = target

    # -- sampling ------------------------------------------------------------
    def _stops_at_handover(self, ph: Phase) -> bool:
        """Stop on a zero command: at a hand-over where the swing foot lands beside the support
        foot in the standing stance, the walk ends; the CoM settles from its pendulum state to
        rest above the feet's midpoint (gait_api.settle_plan over stop_settle_s)."""
        if np.any(self._cmd != 0) or getattr(ph, "start", False):
            return False
        if getattr(ph, "v_aim", 0.0) != 0.0:          # the speed ramp has not reached zero yet
            return False
        if not feet_side_by_side(ph.foot, ph.swing_to, self.cfg["foot_spacing_m"],
                                 tol_m=self.cfg["stop_stance_tolerance_m"], tol_rad=0.05):
            return False
        pos, vel = ph.com_world(ph.t1, self.k_c)
        l, r = (ph.foot, ph.swing_to) if ph.side > 0 else (ph.swing_to, ph.foot)
        l, r = np.array(l, float), np.array(r, float)
        mid = 0.5 * (l[:2] + r[:2]) + _rot(l[3]) @ np.array([self.cfg["r_x_m"], 0.0])
        self._stand = {"l": l, "r": r, "com": mid, "t": ph.t1}
        self._settle = {"t0": ph.t1, "pos": np.asarray(pos, float), "vel": np.asarray(vel, float),
                        "duration_s": self.cfg["stop_settle_s"]}
        self._phase = None
        return True

    def _standing_plan(self, t_s: float) -> Plan:
        st = self._stand
        if self._settle is not None:
            return settle_plan(t_s, self.cfg["horizon_s"], self.cfg["plan_dt_s"], self._settle, st["com"],
                               self.cfg["com_height_m"], st["l"], st["r"], self.k_c)
        return standing_plan(t_s, self.cfg["horizon_s"], self.cfg["plan_dt_s"], st["com"],
                             self.cfg["com_height_m"], st["l"], st["r"])

    def _sample(self, phases: List[Phase], t_s: float, t_end: float) -> Plan:
        dt = self.cfg["plan_dt_s"]
        n = max(int(round((t_end - t_s) / dt)), 2)
        t = t_s + np.arange(n) * dt
        com = np.zeros((n, 3))
        vel = np.zeros((n, 2))
        zmp = np.zeros((n, 2))
        ls = np.zeros((n, 4))
        rs = np.zeros((n, 4))
        sup = np.zeros(n)
        idx = np.searchsorted([p.t1 for p in phases], t, side="right")
        idx = np.minimum(idx, len(phases) - 1)
        for j, ph in enumerate(phases):
            m = idx == j
            if not np.any(m):
                continue
            p, v = ph.com_world(t[m], self.k_c)
            com[m, :2], vel[m] = p, v
            com[m, 2] = self.cfg["com_height_m"] + ph.foot[2]
            zmp[m] = ph.origin
            sw = ph.swing_pose(t[m])
            sp = np.tile(ph.foot, (int(m.sum()), 1))
            if ph.side > 0:
                ls[m], rs[m] = sp, sw
            else:
                ls[m], rs[m] = sw, sp
            sup[m] = ph.side
            # both feet on the ground around the hand-over: flag it as double support
            sw_z = sw[:, 2] - ph.foot[2]
            sup[m] = np.where(sw_z < self.cfg["double_support_height_m"], 0.0, ph.side)
        dcm = com[:, :2] + vel / self.k_c
        plan = Plan(t_s=t, com=com, zmp=zmp, dcm=dcm, l_sole=ls, r_sole=rs, support=sup,
                    com_vel=np.column_stack([vel, np.zeros(n)]))
        return plan
