"""Walk2014 (Hengst 2014, rUNSWift; thesis slides "Walk2014"), measurement-based. ROS-free.

Walk2014 is not model-based: it moves the feet relative to the torso on fixed
profiles and lets the *measured* foot pressure decide when the support foot
changes (thesis slide "Measurement-based control": logic control and pressure
filtering). This module keeps that structure and expresses it through the
common :class:`~nao_gait_nodes.gaits.gait_api.Plan`, so the same IK and stabilizer
execute it:

* per step, the support foot moves from where it is (relative to the body) to
  −d/2 behind it on a linear profile and the swing foot to +d/2 on a smooth one
  (Walk2014's ``forwardL/R``; d = body advance per step = v·T, with T the running
  mean of the FSR-measured step periods when ``stride_uses_measured_period``: the
  FSR, not the clock, ends a step, so the stride is calibrated to the period the
  robot really walks — Walk2014 calibrates forward/left by constant factors
  instead), sideward strides
  are shared between the feet (``leftL/R``), the swing foot is lifted by
  ``base + 0.01|forward| + 0.02|left|``. In world terms the support foot is fixed
  and the body (Plan.com) moves; Plan.l_sole / r_sole are the world feet.
* no imposed lateral sway: the body base stays between the feet (it moves only
  with the forward / sideward strides). As in rUNSWift, the sway arises from
  lifting the feet alternately ("T generates the forcing function by
  alternatively lifting each foot"): the lifted leg unloads one side, the body
  rocks over the other foot, and the FSR timing locks the steps to that rocking.
  The pendulum relation A(T) = D/2 (1 − 1/cosh(k_c T/2)) is kept only as a
  reference figure (:func:`sway_amplitude`); the plan does not use it.
* FSR logic control (:class:`FsrSwitchLogic`) on the 5 ms FSR stream
  (``RobotState.fsr_history``, the state manager's rate; the 20 ms sample when
  no history is given): each cell is filtered by G(s), the lateral centre of
  pressure ZMPL = Σ F_i y_i / Σ F_i uses the cells' lateral positions y_i (the
  model's FSR positions in nao_v6_params.yaml, plus ± half the foot spacing),
  a *weight-has-shifted* gate latches when ZMPL crosses from the support side
  to the swing side (beyond a dead-band), and the support switches at the 5 ms
  sample where the gate is set and t > ``switch_min_fraction``·T (rUNSWift:
  "driven by the ZMP switching sign, but must be > T/2"), or when t >
  ``switch_timeout_fraction``·T ("if > 3T we switch to try to revive").
* step period rules: nominal T = BASE_WALK_PERIOD + gain·|left|/max_left,
  clipped to [min_step_period_s, max_step_period_s]; the FSR ends each step
  inside [switch_min_fraction·T, switch_timeout_fraction·T]. So T shapes the
  profiles but does not set the step period: the weight shift does (on the
  simulated NAO the steps last ~0.24 s for T = 0.15, 0.2 and 0.23 s; the 0.2 s
  step of the thesis's sway run cannot be imposed by this rule).
* late switch (``late_switch_overrun_fraction``, not in rUNSWift): rUNSWift's
  profiles end at T (linearStep clips at 1), so when the FSR switch comes later
  the body stops over the support foot and restarts at full speed after the
  switch. Here the forward profile may run on at its speed for up to that
  fraction of T (both feet down, the landed swing sole fixed). The speed step
  tipped the new support foot onto its heel, where on one corner contact it
  pivoted in yaw (the 0.3277 m/s fall, issue 8 part B).
* forward swing profile (``swing_forward_profile``): the swing sole's forward travel relative
  to the body follows the minimum-jerk quintic (peak speed 1.875 x the mean; rUNSWift's own
  parabolicStep peaks at 2 x) or, on request, footsteps.py's smooth trapezoid
  (:func:`~nao_gait_nodes.gaits.footsteps.smooth_trapezoid01`, peak 1/(1 - ramp) x the mean), which
  asks the swing hip pitch / knee for less speed where the DC servo has no torque left (issue 8
  part D). The sideward travel, yaw and lift keep their profiles.
* stride over the measured period (options, issue 8 part W; body_spans_measured_period on by default since part V): rUNSWift strides v·T and ends
  its profiles at T, which walks the command only if the FSR ends the step at about T. Here the
  raw ZMPL crosses at about T but the pressure filter's lag makes the steps ~35 ms longer.
  ``lateral_stride_period: measured`` strides sideward over the running mean of the measured
  periods; ``body_spans_measured_period`` also runs the body's forward profile linearly over it
  (W14Phase.T_body), with the swing sole still landing at T, d/2 ahead of where the body will be
  at T_body (the default since issue 8 part V: with the sign fix and the swing-tilt blend it walks
  the whole ladder; config/walk2014.yaml has the figures).
* COM_OFFSET grows with the forward step speed (``com_offset_forward_gain_s``,
  not in rUNSWift; it changes over each step on the smooth profile).
* pressure filter G(s) = ω_c / (s + ω_c) on each FSR cell
  (:class:`FirstOrderFilter`, exact zero-order-hold discretisation by default,
  Tustin on request).
* gyro feedback on the support ankle: pitch/roll offsets = k · filtered gyro
  (:meth:`Walk2014Gait.ankle_feedback`). k_ankle_pitch > 0 is toe down while the torso pitches
  forward, rUNSWift's and B-Human's sign; the default's −0.02 lifts the toes then, which anti-damps
  the sagittal sway (issue 8 part K: the 0.3277 m/s fall at 17.5 s; +0.02 walks it, but its push
  figure is worse, so the default is kept; config/walk2014.yaml).
  The Plan carries them in ``plan.ankle_offset`` (pitch, roll per sample, for the current
  step; the side is ``plan.support``); the stabilizer adds them to the support ankle joints.
* Honda's virtual-torque hand-off (``use_virtual_torque``; Honda §II and §III-B, eqs. 1-3; the
  stabilizer's ``virtual_model: local_handoff``, Walk2014's default, or ``handoff``): the torque the
  stabilizer could not realise at the ground reaches the planner as the state manager's prediction
  ``virt_acc`` (eq. 2, the mean over the last ``virt_dt_s``; with local_handoff the part of
  τ_virt/(m z_0) the stabilizer's local model has returned to the plan). Walk2014 has no dynamic model to fold it into (ZMP preview
  does: :meth:`ZmpPreviewGait._fold_virtual`), so it keeps the displaced model's state per axis
  itself, δċ += a_v·dt, δc += a_v·dt²/2 + δċ·dt, carried over the current step
  (:meth:`Walk2014Gait._fold_virtual`), and answers it the way Honda's planner answers a displaced
  model, with its footsteps: at the support switch (where rUNSWift re-plans the step from the new
  support foot) the next foothold moves by the displaced model's DCM ξ_v = δc + δċ/ω
  (ω = sqrt(g/h), the LIP of eq. 2), clipped to ±``virtual_foothold_limit_m`` sagittally and to its
  outward part laterally (``virtual_foothold_inward_limit_m`` 0: Walk2014's plan has no sway, so the
  rock over the support foot reaches the planner as an inward displacement at every switch; the
  ``virtual_foothold_step: current`` option moves the step in progress instead); the body,
  planned relative to the support foot, follows it one step later, so the displacement is then part
  of the plan and ξ_v starts again from 0 (:meth:`Walk2014Gait.foothold_shift`).
* ``plan.support`` is 0 (double support) while the swing sole is planned lower
  than ``double_support_height_m``; the step timing is the FSR's, so the
  fixed-timing FootstepPlanner is not used.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import List, Optional

import numpy as np

from nao_sim_bridge.config_util import read_yaml

from nao_sim_bridge.contract import FSR_CELLS, FSR_CELLS_LEFT
from nao_sim_bridge.model import PARAMS_YAML

from nao_gait_nodes.gaits.footsteps import SWING_PROFILES, smooth_trapezoid01
from nao_gait_nodes.gaits.gait_api import Plan, RobotState, standing_plan
from nao_gait_nodes.gaits.gait_api import feet_side_by_side, settle_plan
from nao_gait_nodes.gaits.lipm3d import _positive, _rot, _wrap, clamp_command, com_swing_offset, lift_profile, load_config, pendulum_constant, smooth_step

N_LEFT_CELLS = len(FSR_CELLS_LEFT)


def fsr_cell_lateral_m(foot_spacing_m: float) -> np.ndarray:
    """Lateral position y_i [m] of the 8 FSR cells (FSR_CELLS order) from the midline between the
    feet: the model's cell positions in the ankle frame (nao_v6_params.yaml ``fsr``, NAO_FACTS §4)
    plus ± half the foot spacing (left +, right −), the feet side by side."""
    cells = read_yaml(PARAMS_YAML)["fsr"]
    half = 0.5 * float(foot_spacing_m)
    return np.array([float(cells[c][1]) + (half if i < N_LEFT_CELLS else -half)
                     for i, c in enumerate(FSR_CELLS)])


# ---------------------------------------------------------------------------
# filters and logic
# ---------------------------------------------------------------------------
class FirstOrderFilter:
    """Discretised G(s) = ω_c / (s + ω_c) (the Walk2014 pressure filter, thesis slide).

    ``method="exact"``: zero-order-hold equivalent, y[k+1] = a y[k] + (1 − a) u[k],
    a = e^{−ω_c Δt}: for a step input the samples equal 1 − e^{−ω_c t} exactly.
    ``method="tustin"``: bilinear transform,
    y[k] = ((2 − ω_c Δt) y[k−1] + ω_c Δt (u[k] + u[k−1])) / (2 + ω_c Δt).
    Both have DC gain 1. ``dt`` may be given per update (variable sampling).
    """

    def __init__(self, omega_c: float, dt: float, method: str = "exact", y0: float = 0.0):
        if not (math.isfinite(omega_c) and omega_c > 0):
            raise ValueError(f"omega_c must be positive, got {omega_c}")
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be positive, got {dt}")
        if method not in ("exact", "tustin"):
            raise ValueError(f"method must be 'exact' or 'tustin', got {method!r}")
        self.omega_c, self.dt, self.method = float(omega_c), float(dt), method
        self.reset(y0)

    def reset(self, y0=0.0) -> None:
        self.y = np.array(y0, dtype=float)
        self._u_prev = np.array(y0, dtype=float)

    def update(self, u, dt: Optional[float] = None):
        u = np.asarray(u, dtype=float)
        dt = self.dt if dt is None else float(dt)
        if not dt > 0:
            raise ValueError(f"dt must be positive, got {dt}")
        wt = self.omega_c * dt
        if self.method == "exact":
            a = math.exp(-wt)
            self.y = a * self.y + (1.0 - a) * u
        else:
            self.y = ((2.0 - wt) * self.y + wt * (u + self._u_prev)) / (2.0 + wt)
        self._u_prev = u
        return self.y.copy() if self.y.ndim else float(self.y)


class FsrSwitchLogic:
    """Walk2014's logic control for the support-foot switch (thesis slide "Logic control").

    ``update(t_phase, T, fsr, swing_side, dt)`` takes one FSR sample (8 cells, FSR_CELLS order),
    filters each cell with G(s) and returns True when the support must change:

    * the lateral centre of pressure ZMPL = Σ F_i y_i / Σ F_i (y_i: :func:`fsr_cell_lateral_m`,
      + = left) of the filtered cells, when Σ F_i > min_total_force_n (else ZMPL = 0: in the air);
    * the weight-has-shifted gate latches once ZMPL, having been on the support side (or at the
      midline) at an earlier sample of this step, lies on the swing side beyond cop_deadband_m
      (the sign change of ZMPL, with a dead-band so that noise about zero does not set it);
    * switch when the gate is set and t_phase > switch_min_fraction · T, or when
      t_phase > switch_timeout_fraction · T ("stuck" situations).

    :meth:`new_step` clears the gate at each support change.
    """

    def __init__(self, cfg: dict):
        self.cfg = cfg
        self.cell_y = fsr_cell_lateral_m(cfg["foot_spacing_m"])
        self.filter = FirstOrderFilter(cfg["pressure_omega_c_radps"], cfg["fsr_dt_s"],
                                       cfg["pressure_discretisation"], y0=np.zeros(len(FSR_CELLS)))
        self.zmpl = 0.0
        self.totals = np.zeros(2)
        self.new_step()

    def reset(self, cells=None) -> None:
        self.filter.reset(np.zeros(len(FSR_CELLS)) if cells is None else np.asarray(cells, dtype=float))
        self.new_step()

    def new_step(self) -> None:
        """A new support phase: the gate waits for the weight to cross again."""
        self.weight_has_shifted = False
        self._was_on_support_side = False

    def cop_lateral(self, cells) -> float:
        """ZMPL [m] of the 8 cell forces, 0 below min_total_force_n."""
        cells = np.asarray(cells, dtype=float)
        total = float(cells.sum())
        return float(cells @ self.cell_y) / total if total > self.cfg["min_total_force_n"] else 0.0

    def update(self, t_phase: float, T: float, fsr, swing_side: int, dt: Optional[float] = None) -> bool:
        fsr = np.asarray(fsr, dtype=float).reshape(-1)
        if fsr.shape != (len(FSR_CELLS),):
            raise ValueError(f"fsr must hold {len(FSR_CELLS)} cells in FSR_CELLS order, got shape {fsr.shape}")
        if swing_side not in (1, -1):
            raise ValueError(f"swing_side must be +1 (left) or -1 (right), got {swing_side}")
        cells = np.asarray(self.filter.update(fsr, dt))
        self.totals = np.array([cells[:N_LEFT_CELLS].sum(), cells[N_LEFT_CELLS:].sum()])
        c = self.cfg
        airborne = float(cells.sum()) <= c["min_total_force_n"]
        self.zmpl = self.cop_lateral(cells)
        if not airborne:
            if swing_side * self.zmpl <= c["cop_deadband_m"]:
                self._was_on_support_side = True
            elif self._was_on_support_side:
                self.weight_has_shifted = True
        if t_phase > c["switch_timeout_fraction"] * T:
            return True
        return self.weight_has_shifted and t_phase > c["switch_min_fraction"] * T and not airborne


def sway_amplitude(step_duration_s, cfg: Optional[dict] = None):
    """Reference figure only (the plan imposes no sway): the lateral CoM swing [m] a periodic
    inverted pendulum has for a step period T [s], A(T) = D/2 (1 − 1/cosh(k_c T/2)),
    k_c = sqrt(g/h) (see :func:`nao_gait_nodes.gaits.lipm3d.com_swing_offset`).
    Increases monotonically with T. In Walk2014 the sway arises from lifting the feet.
    """
    return _sway(step_duration_s, load_config("walk2014", cfg))


def _sway(step_duration_s, c: dict):
    k = pendulum_constant(c["g_mps2"], c["com_height_m"])
    return com_swing_offset(step_duration_s, c["sway_origin_distance_m"], k)


# ---------------------------------------------------------------------------
# the phase (one step) and the gait
# ---------------------------------------------------------------------------
@dataclass
class W14Phase:
    side: int              # +1 left support, -1 right support
    t0: float
    T: float
    support: np.ndarray    # support sole pose, world (fixed)
    swing0: np.ndarray     # swing sole pose at t0, world
    rel_s0: np.ndarray     # support sole - body base at t0 (support frame, x y)
    rel_w0: np.ndarray     # swing sole - body base at t0 (support frame)
    rel_s1: np.ndarray     # targets at the end of the step
    rel_w1: np.ndarray
    yaw1: float            # swing sole yaw at the end
    lift_m: float
    z_ground: float
    com_offset_x: float = 0.0   # COM_OFFSET: CoM ahead of the body base at the end of the step [m]
    com_offset_x0: Optional[float] = None   # ... at its start (None: the same); moved over on the smooth profile
    overrun: float = 0.0        # late switch: the body keeps its forward speed for up to this fraction of T
    swing_profile: str = "quintic"   # forward swing blend: quintic (smooth_step) or smooth_trapezoid
    swing_ramp: float = 0.25         # ramp fraction of the smooth trapezoid
    T_body: Optional[float] = None   # period of the body's forward profile (None: T); > T when it spans the
                                     # step period the FSR really ends (``body_spans_measured_period``)
    rel_w1_plan: Optional[np.ndarray] = None   # rel_w1 before the hand-off's foothold shift (None: rel_w1)

    def __post_init__(self):
        if self.rel_w1_plan is None:
            self.rel_w1_plan = np.array(self.rel_w1, dtype=float)

    @property
    def T_end(self) -> float:
        """Predicted end of the step: T, or T_body when the body's profile spans the measured period."""
        return self.T if self.T_body is None else self.T_body

    def swing_forward_blend(self, phi):
        """0 -> 1 blend of the swing sole's forward travel relative to the body at phase phi."""
        if self.swing_profile == "smooth_trapezoid":
            return smooth_trapezoid01(phi, self.swing_ramp)
        return smooth_step(phi)

    def base(self, t):
        """Body base (x, y) world, without the sway. The forward profile is linear over T_body (T
        unless ``body_spans_measured_period``); past its end (the FSR switch is late) it goes on at
        its speed for up to ``overrun`` · T (both feet down), then holds. The lateral one: smooth over T."""
        t = np.asarray(t, dtype=float)
        phi = np.clip((t - self.t0) / self.T, 0.0, 1.0)
        T_b = self.T if self.T_body is None else self.T_body
        lin = np.clip((t - self.t0) / T_b, 0.0, 1.0 + self.overrun * self.T / T_b)
        smo = smooth_step(phi)
        rel = np.stack([self.rel_s0[0] + (self.rel_s1[0] - self.rel_s0[0]) * lin,
                        self.rel_s0[1] + (self.rel_s1[1] - self.rel_s0[1]) * smo], axis=-1)
        return self.support[:2] - rel @ _rot(self.support[3]).T

    def com_xy(self, t):
        """Body (CoM) = base + the forward CoM offset (support frame axes); no imposed lateral sway."""
        off = self.com_offset_x
        if self.com_offset_x0 is not None and self.com_offset_x0 != off:
            phi = np.clip((np.asarray(t, dtype=float) - self.t0) / self.T, 0.0, 1.0)
            off = self.com_offset_x0 + (off - self.com_offset_x0) * smooth_step(phi)
        off = np.asarray(off, dtype=float)
        ax = _rot(self.support[3])[:, 0]
        return self.base(t) + (off[..., None] * ax if off.ndim else off * ax)

    def swing(self, t):
        t = np.asarray(t, dtype=float)
        phi = np.clip((t - self.t0) / self.T, 0.0, 1.0)
        smo = smooth_step(phi)[..., None]
        blend = np.concatenate([np.asarray(self.swing_forward_blend(phi), float)[..., None], smo], axis=-1)
        rel = self.rel_w0 + (self.rel_w1 - self.rel_w0) * blend
        # landed (phi = 1): the swing sole stays where it touched down while the body moves on
        xy = self.base(np.minimum(t, self.t0 + self.T)) + rel @ _rot(self.support[3]).T
        yaw = self.swing0[3] + _wrap(self.yaw1 - self.swing0[3]) * smo[..., 0]
        z = self.z_ground + (self.swing0[2] - self.z_ground) * (1 - smo[..., 0]) + self.lift_m * lift_profile(phi)
        return np.column_stack([xy, z, yaw]) if xy.ndim > 1 else np.array([xy[0], xy[1], z, yaw])


class Walk2014Gait:
    """Walk2014 behind the :class:`GaitGenerator` interface (FSR-timed steps on the 5 ms stream, gyro feedback)."""

    name = "walk2014"
    #: decides the support switch on RobotState.fsr_history (the 5 ms FSR stream)
    uses_fsr_history = True

    def __init__(self, config: Optional[dict] = None):
        self.cfg = load_config("walk2014", config)
        c = self.cfg
        _positive(c, "g_mps2", "com_height_m", "step_duration_s", "foot_spacing_m", "pressure_omega_c_radps",
                  "fsr_dt_s", "gyro_dt_s", "gyro_omega_c_radps", "horizon_s", "plan_dt_s", "sway_origin_distance_m",
                  "switch_timeout_fraction", "min_step_period_s", "max_step_period_s", "period_left_max_mps")
        if c["min_step_period_s"] > c["max_step_period_s"]:
            raise ValueError("need min_step_period_s <= max_step_period_s")
        if not (math.isfinite(c["late_switch_overrun_fraction"]) and c["late_switch_overrun_fraction"] >= 0):
            raise ValueError(f"late_switch_overrun_fraction must be >= 0, got {c['late_switch_overrun_fraction']!r}")
        if c["swing_forward_profile"] not in SWING_PROFILES:
            raise ValueError(f"swing_forward_profile must be one of {SWING_PROFILES}, got {c['swing_forward_profile']!r}")
        if not 0.0 < c["swing_forward_ramp_fraction"] <= 0.5:
            raise ValueError(f"swing_forward_ramp_fraction must be in (0, 0.5], got {c['swing_forward_ramp_fraction']!r}")
        if not 0 <= c["switch_min_fraction"] < c["switch_timeout_fraction"]:
            raise ValueError("need 0 <= switch_min_fraction < switch_timeout_fraction")
        if c["lateral_stride_period"] not in ("nominal", "measured"):
            raise ValueError(f"lateral_stride_period must be 'nominal' or 'measured', got {c['lateral_stride_period']!r}")
        for key in ("k_ankle_pitch", "k_ankle_roll", "k_ankle_pitch_backward"):
            v = c[key]
            if not (v is None and key == "k_ankle_pitch_backward") and not (
                    isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)):
                raise ValueError(f"{key} must be a finite number{' or null' if key.endswith('backward') else ''}, got {v!r}")
        #: the running mean of the FSR-measured step periods is kept (and used by a stride or the body profile)
        self._uses_measured_period = bool(c["stride_uses_measured_period"] or c["body_spans_measured_period"]
                                          or c["lateral_stride_period"] == "measured")
        self.k_c = pendulum_constant(c["g_mps2"], c["com_height_m"])
        raw = c["virtual_foothold_limit_m"]
        lim = np.asarray(raw, dtype=float) if isinstance(raw, (list, tuple)) and not any(
            isinstance(v, bool) or not isinstance(v, (int, float)) for v in raw) else np.full(1, np.nan)
        if lim.shape != (2,) or not np.all(np.isfinite(lim)) or np.any(lim < 0):
            raise ValueError(f"virtual_foothold_limit_m must be two finite values >= 0 [m] (sagittal, lateral), "
                             f"got {c['virtual_foothold_limit_m']!r}")
        inward = c["virtual_foothold_inward_limit_m"]
        if not (isinstance(inward, (int, float)) and not isinstance(inward, bool) and math.isfinite(inward)
                and inward >= 0):
            raise ValueError(f"virtual_foothold_inward_limit_m must be a finite value >= 0 [m], got {inward!r}")
        if c["virtual_foothold_step"] not in ("current", "next"):
            raise ValueError(f"virtual_foothold_step must be 'current' or 'next', got {c['virtual_foothold_step']!r}")
        if not isinstance(c["use_virtual_torque"], bool):
            raise ValueError(f"use_virtual_torque must be true or false, got {c['use_virtual_torque']!r}")
        self._foothold_lim = lim
        #: the displaced model's state handed on by the stabilizer since the last switch: rows δc, δċ
        #: (world x, y) [m, m/s] (use_virtual_torque; Honda §III-B)
        self.virtual_displacement = np.zeros((2, 2))
        #: the last foothold shift ξ_v applied at a support switch (world x, y) [m]
        self.last_foothold_shift = np.zeros(2)
        self.logic = FsrSwitchLogic(c)
        self.gyro_filter = FirstOrderFilter(c["gyro_omega_c_radps"], c["gyro_dt_s"], "exact", y0=np.zeros(2))
        self._cmd = np.zeros(3)
        self._step = np.zeros(3)       # ratcheted forward / left speeds, turn rate used for the steps
        self._phase: Optional[W14Phase] = None
        self._stand = None
        self._t_last: Optional[float] = None
        self._t_fsr: Optional[float] = None
        self._T_meas: Optional[float] = None
        self.switch_times: List[float] = []

    # -- interface -----------------------------------------------------------
    def reset(self, state: RobotState, l_sole: np.ndarray, r_sole: np.ndarray) -> None:
        l_sole = np.asarray(l_sole, dtype=float).reshape(-1)
        r_sole = np.asarray(r_sole, dtype=float).reshape(-1)
        if l_sole.shape != (4,) or r_sole.shape != (4,):
            raise ValueError("reset: l_sole and r_sole must be (x, y, z, yaw)")
        self._stand = {"l": l_sole.copy(), "r": r_sole.copy(), "com": 0.5 * (l_sole[:2] + r_sole[:2])}
        self._yaw0 = math.atan2(math.sin(l_sole[3]) + math.sin(r_sole[3]), math.cos(l_sole[3]) + math.cos(r_sole[3]))
        self._phase = None
        self._settle = None
        self._cmd = np.zeros(3)
        self._step = np.zeros(3)
        self._t_last = None
        self._t_fsr = None
        self._T_meas = None
        self.switch_times = []
        self.virtual_displacement = np.zeros((2, 2))
        self.last_foothold_shift = np.zeros(2)
        self.logic.reset()
        self.gyro_filter.reset(np.zeros(2))

    def set_command(self, vx: float, vy: float, wz: float) -> None:
        self._cmd = clamp_command(self.cfg, vx, vy, wz)

    @property
    def phase(self) -> Optional[W14Phase]:
        return self._phase

    def period(self, vy: float) -> float:
        """Nominal step period T = BASE_WALK_PERIOD + gain · |left| / MAX_LEFT (Walk2014: longer
        steps when side-stepping), clipped to [min_step_period_s, max_step_period_s]. The FSR ends
        the step between switch_min_fraction · T and switch_timeout_fraction · T."""
        c = self.cfg
        T = c["step_duration_s"] + c["period_left_gain_s"] * abs(vy) / c["period_left_max_mps"]
        return float(np.clip(T, c["min_step_period_s"], c["max_step_period_s"]))

    def plan(self, t_s: float, state: RobotState) -> Plan:
        if self._stand is None:
            raise ValueError("plan() called before reset()")
        t_s = float(t_s)
        dt = None if self._t_last is None or t_s <= self._t_last else t_s - self._t_last
        self._t_last = t_s
        gyro = np.zeros(2) if state is None else np.asarray(state.gyro, dtype=float).reshape(-1)[:2]
        g_f = np.asarray(self.gyro_filter.update(gyro, dt))
        samples = self._fsr_samples(t_s, state)
        pred = getattr(state, "predicted", None) if self.cfg["use_virtual_torque"] else None
        if pred is not None and pred.get("virt_acc") is not None and self._phase is not None:
            self._fold_virtual(np.asarray(pred["virt_acc"], dtype=float)[:2], float(pred.get("virt_dt_s", 0.0)))
        if self._phase is None:
            for t_k, fsr_k in samples:
                self.logic.update(0.0, 1.0, fsr_k, 1, self._fsr_dt(t_k))
            if not np.any(self._cmd != 0):
                return self._standing_plan(t_s)
            self._settle = None
            self._phase = self._start_phase(t_s)
            self.logic.new_step()
            samples = []
        if state is None:       # no measurement: only the timeout ends a step
            samples = [(t_s, None)]
        for t_k, fsr_k in samples:
            ph = self._phase
            if fsr_k is None:
                switch = t_k - ph.t0 > self.cfg["switch_timeout_fraction"] * ph.T
            else:
                switch = self.logic.update(t_k - ph.t0, ph.T, fsr_k, -ph.side, self._fsr_dt(t_k))
            if not switch:
                continue
            if self._stops_at_switch(ph, t_k):
                return self._standing_plan(t_s)
            dur = t_k - ph.t0
            if len(self.switch_times) >= 2 and self._uses_measured_period:
                a = self.cfg["period_average_weight"]
                self._T_meas = dur if self._T_meas is None else (1 - a) * self._T_meas + a * dur
            self._step = self._ratchet(self._step)
            shift = None
            if self.cfg["use_virtual_torque"] and self.cfg["virtual_foothold_step"] == "next":
                shift = self.last_foothold_shift = self.foothold_shift(ph.side, ph.swing(t_k)[3])
            # the step's displacement is answered (its foothold has landed by it): the fold restarts
            self.virtual_displacement = np.zeros((2, 2))
            self._phase = self._next_phase(ph, t_k, self._step, shift)
            self.logic.new_step()
            self.switch_times.append(t_k)
        ph = self._phase
        if self.cfg["use_virtual_torque"] and self.cfg["virtual_foothold_step"] == "current" and t_s < ph.t0 + ph.T:
            # Honda's planner re-plans every 20 ms: the landing of the step in progress answers the
            # displacement so far (until touch-down at t0 + T; the sole then stays where it landed)
            self.last_foothold_shift = self.foothold_shift(-ph.side, float(ph.support[3]))
            ph.rel_w1 = ph.rel_w1_plan + _rot(ph.support[3]).T @ self.last_foothold_shift
        # predicted rest of the plan: current step ends at T (or imminently when late)
        phases = [ph]
        t_end = t_s + self.cfg["horizon_s"]
        t_sw = max(ph.t0 + ph.T_end, t_s + self.cfg["plan_dt_s"])
        step = self._step
        while t_sw < t_end and len(phases) < 50:
            step = self._ratchet(step)
            phases.append(self._next_phase(phases[-1], t_sw, step))
            t_sw = phases[-1].t0 + phases[-1].T_end
        ends = [p.t0 for p in phases[1:]] + [math.inf]
        c = self.cfg
        return self._sample(phases, ends, t_s, t_end, self.ankle_feedback(g_f))

    def ankle_feedback(self, gyro_filtered) -> np.ndarray:
        """Walk2014's sagittal / coronal balance: support-ankle (pitch, roll) offsets [rad] from the
        filtered gyro (x, y) [rad/s], clipped to ± max_ankle_offset_rad.

        pitch = k · ω_y with k = k_ankle_pitch while the torso pitches forward (ω_y > 0, nose down)
        and k_ankle_pitch_backward (null: the same) while it pitches back, as B-Human's release of
        Walk2014Generator (gyroForward/BackwardBalanceFactor; rUNSWift: one factor). With k > 0 a
        forward pitch rate gives toe down (+AnklePitch), which moves the CoP forward under the
        falling body: the term damps the sagittal sway (k < 0 anti-damps it). roll = k_ankle_roll · ω_x."""
        c = self.cfg
        wy = float(gyro_filtered[1])
        k_back = c["k_ankle_pitch"] if c["k_ankle_pitch_backward"] is None else c["k_ankle_pitch_backward"]
        k_pitch = c["k_ankle_pitch"] if wy >= 0 else k_back
        return np.clip(np.array([k_pitch * wy, c["k_ankle_roll"] * float(gyro_filtered[0])]),
                       -c["max_ankle_offset_rad"], c["max_ankle_offset_rad"])

    def _fold_virtual(self, a_v: np.ndarray, dt: float) -> None:
        """Honda §III-B: the mean virtual CoM acceleration a_v = τ_virt/(m z_0) [m/s²] (eq. 2) of the
        last ``dt`` s displaces the desired model: δċ += a_v·dt, δc += a_v·dt²/2 + δċ_old·dt
        (per world axis; the stabilizer's τ axes are the world's, as ZMP preview folds them)."""
        if not (math.isfinite(dt) and dt >= 0) or not np.all(np.isfinite(a_v)):
            raise ValueError(f"virtual acceleration must be finite with dt >= 0, got {a_v!r}, {dt!r}")
        d = self.virtual_displacement
        d[0] += d[1] * dt + 0.5 * a_v * dt * dt
        d[1] += a_v * dt

    def foothold_shift(self, swing_side: int, yaw: float) -> np.ndarray:
        """The foothold shift [m] (world x, y) answering the displaced model: its DCM
        ξ_v = δc + δċ/ω (ω = sqrt(g/h), Honda eq. 2's LIP; §III-B: the planner answers the
        displaced model with its footsteps), in the support sole's frame
        (yaw [rad]) clipped sagittally to ±virtual_foothold_limit_m[0] and laterally to
        [−virtual_foothold_inward_limit_m, virtual_foothold_limit_m[1]] towards the swing side
        (swing_side +1: the left foot swings, outward = +y)."""
        d = self.virtual_displacement
        xi = _rot(yaw).T @ (d[0] + d[1] / self.k_c)
        lim_x, lim_out = self._foothold_lim
        out = float(np.clip(swing_side * xi[1], -self.cfg["virtual_foothold_inward_limit_m"], lim_out))
        return _rot(yaw) @ np.array([float(np.clip(xi[0], -lim_x, lim_x)), swing_side * out])

    def _fsr_samples(self, t_s: float, state: Optional[RobotState]):
        """The FSR samples to process at this plan: the 5 ms history when the state carries it,
        else the plan-rate sample; samples at or before the last one processed are skipped."""
        if state is None:
            return []
        hist = getattr(state, "fsr_history", None)
        if hist is None:
            rows = [(t_s, np.asarray(state.fsr, dtype=float))]
        else:
            hist = np.asarray(hist, dtype=float)
            if hist.ndim != 2 or hist.shape[1] != 1 + len(FSR_CELLS):
                raise ValueError(f"fsr_history must be (m, {1 + len(FSR_CELLS)}) rows [t, cells], got {hist.shape}")
            if hist.shape[0] and (np.any(np.diff(hist[:, 0]) <= 0) or hist[-1, 0] > t_s + 1e-9):
                raise ValueError("fsr_history times must increase and end at or before the plan time")
            rows = [(float(r[0]), r[1:]) for r in hist]
        last = self._t_fsr
        return [(t, f) for t, f in rows if last is None or t > last + 1e-12]

    def _fsr_dt(self, t_k: float) -> Optional[float]:
        """Time since the previous FSR sample (None for the first: the filter's fsr_dt_s)."""
        dt = None if self._t_fsr is None else t_k - self._t_fsr
        self._t_fsr = t_k
        return dt

    # -- phases --------------------------------------------------------------
    def _start_phase(self, t_s: float) -> W14Phase:
        """Walk2014 STARTING: the first step rocks in place (no stride, lift / 3.5)."""
        st = self._stand
        swing = 1 if self._cmd[1] >= 0 else -1     # first swing foot towards a sideward command
        support = st["r"] if swing > 0 else st["l"]
        swing_pose = st["l"] if swing > 0 else st["r"]
        T = self.period(0.0)
        R = _rot(support[3])
        base = st["com"]
        rel_s0 = R.T @ (support[:2] - base)
        rel_w0 = R.T @ (swing_pose[:2] - base)
        return W14Phase(side=-swing, t0=t_s, T=T, support=support.copy(), swing0=swing_pose.copy(),
                        rel_s0=rel_s0, rel_w0=rel_w0, rel_s1=rel_s0.copy(), rel_w1=rel_w0.copy(),
                        yaw1=float(swing_pose[3]), lift_m=self.cfg["base_foot_lift_m"] / 3.5,
                        z_ground=float(support[2]), com_offset_x=self.cfg["com_offset_x_m"])

    def _ratchet(self, step: np.ndarray) -> np.ndarray:
        """Step speeds moved towards the command by at most FORWARD_CHANGE / LEFT_CHANGE per step."""
        c = self.cfg
        d = self._cmd - step
        return step + np.array([np.clip(d[0], -c["forward_change_mps"], c["forward_change_mps"]),
                                np.clip(d[1], -c["left_change_mps"], c["left_change_mps"]), d[2]])

    def _next_phase(self, ph: W14Phase, t_sw: float, step: np.ndarray,
                    foothold_shift: Optional[np.ndarray] = None) -> W14Phase:
        """Support switch at t_sw: the swing foot (where it is) becomes the support.
        foothold_shift: world (x, y) [m] added to the new swing sole's target (the hand-off's ξ_v,
        :meth:`foothold_shift`); None for the predicted steps of the horizon."""
        c = self.cfg
        vx, vy, wz = step
        new_support = ph.swing(t_sw).copy()
        new_support[2] = ph.z_ground
        new_swing0 = ph.support.copy()
        side = -ph.side
        swing_side = -side
        T = self.period(vy)
        base = ph.base(t_sw)
        R = _rot(new_support[3])
        rel_s0 = R.T @ (new_support[:2] - base)
        rel_w0 = R.T @ (new_swing0[:2] - base)
        half_w = 0.5 * c["foot_spacing_m"]
        # stride per step from the speed: over the step period the FSR actually produces (T_m, the
        # running mean of the measured periods) where the config asks for it, else over T
        T_m = T if self._T_meas is None else float(np.clip(self._T_meas, T, c["switch_timeout_fraction"] * T))
        fwd_measured = c["stride_uses_measured_period"] or c["body_spans_measured_period"]
        T_fwd = T_m if fwd_measured else T
        T_lat = T_m if (fwd_measured or c["lateral_stride_period"] == "measured") else T
        T_body = T_fwd if c["body_spans_measured_period"] else None
        d_step = vx * T_fwd                               # body advance per step
        l_cycle = vy * 2.0 * T_lat                        # sideward displacement per cycle
        spread = l_cycle != 0 and np.sign(l_cycle) == swing_side
        l_s = -0.5 * l_cycle if spread else 0.0
        l_w = 0.5 * l_cycle if spread else 0.0
        rel_s1 = np.array([-0.5 * d_step, side * half_w + l_s])
        rel_w1 = np.array([0.5 * d_step, swing_side * half_w + l_w])
        if T_body is not None:
            # the swing sole lands at T, still ahead of the body's (linear) forward profile, which
            # ends at T_body: land it where the body will have it at +d/2 at T_body
            rel_w1[0] += (rel_s0[0] - rel_s1[0]) * (T_body - T) / T_body
        if foothold_shift is not None:
            rel_w1 = rel_w1 + R.T @ np.asarray(foothold_shift, dtype=float)
        turn = wz * 2.0 * T if (wz != 0 and np.sign(wz) == swing_side) else 0.0
        lift = c["base_foot_lift_m"] + c["lift_forward_gain"] * abs(vx * 2 * T) + c["lift_left_gain"] * abs(l_cycle)
        return W14Phase(side=side, t0=t_sw, T=T, support=new_support, swing0=new_swing0,
                        rel_s0=rel_s0, rel_w0=rel_w0, rel_s1=rel_s1, rel_w1=rel_w1,
                        yaw1=_wrap(new_support[3] + turn), lift_m=lift,
                        z_ground=float(new_support[2]), com_offset_x=self._com_offset(vx),
                        com_offset_x0=ph.com_offset_x, overrun=float(c["late_switch_overrun_fraction"]),
                        swing_profile=c["swing_forward_profile"], swing_ramp=float(c["swing_forward_ramp_fraction"]),
                        T_body=T_body)

    def _com_offset(self, vx: float) -> float:
        """COM_OFFSET [m] for a step of forward speed vx: com_offset_x_m + com_offset_forward_gain_s · max(vx, 0)."""
        c = self.cfg
        return float(c["com_offset_x_m"] + c["com_offset_forward_gain_s"] * max(float(vx), 0.0))

    def _stops_at_switch(self, ph: W14Phase, t_s: float) -> bool:
        """Stop on a zero command (Walk2014 STOPPING -> STANDING): at a support switch where the
        ratcheted step speeds are zero and the swing foot stands beside the support foot, the
        walk ends; the CoM settles to rest above the feet (gait_api.settle_plan)."""
        if np.any(self._cmd != 0) or np.any(self._step != 0):
            return False
        sw = np.array(ph.swing(t_s), float)
        sw[2] = ph.z_ground
        if not feet_side_by_side(ph.support, sw, self.cfg["foot_spacing_m"],
                                 tol_m=self.cfg["stop_stance_tolerance_m"], tol_rad=0.05):
            return False
        h = self.cfg["plan_dt_s"]
        pos = np.asarray(ph.com_xy(np.array([t_s]))[0], float)
        vel = (pos - np.asarray(ph.com_xy(np.array([t_s - h]))[0], float)) / h
        l, r = (np.array(ph.support, float), sw) if ph.side > 0 else (sw, np.array(ph.support, float))
        self._stand = {"l": l, "r": r, "com": 0.5 * (l[:2] + r[:2])}
        self._yaw0 = math.atan2(math.sin(l[3]) + math.sin(r[3]), math.cos(l[3]) + math.cos(r[3]))
        self._settle = {"t0": t_s, "pos": pos, "vel": vel, "duration_s": self.cfg["stop_settle_s"]}
        self._phase = None
        self.logic.reset()
        return True

    # -- sampling ------------------------------------------------------------
    def _standing_plan(self, t_s: float) -> Plan:
        st = self._stand
        c_xy = st["com"] + _rot(self._yaw0) @ np.array([self.cfg["com_offset_x_m"], 0.0])
        if self._settle is not None:
            return settle_plan(t_s, self.cfg["horizon_s"], self.cfg["plan_dt_s"], self._settle, c_xy,
                               self.cfg["com_height_m"], st["l"], st["r"], self.k_c)
        return standing_plan(t_s, self.cfg["horizon_s"], self.cfg["plan_dt_s"], c_xy,
                             self.cfg["com_height_m"], st["l"], st["r"])

    def _sample(self, phases, ends, t_s, t_end, ankle_offset) -> Plan:
        dt = self.cfg["plan_dt_s"]
        n = max(int(round((t_end - t_s) / dt)), 3)
        t = t_s + np.arange(n) * dt
        com = np.zeros((n, 3))
        ls = np.zeros((n, 4))
        rs = np.zeros((n, 4))
        sup = np.zeros(n)
        idx = np.minimum(np.searchsorted(np.array(ends[:-1]), t, side="right"), len(phases) - 1)
        for j, ph in enumerate(phases):
            m = idx == j
            if not np.any(m):
                continue
            com[m, :2] = ph.com_xy(t[m])
            com[m, 2] = self.cfg["com_height_m"] + ph.z_ground
            sw = ph.swing(t[m])
            sp = np.tile(ph.support, (int(m.sum()), 1))
            if ph.side > 0:
                ls[m], rs[m] = sp, sw
            else:
                ls[m], rs[m] = sw, sp
            # both feet on the ground around the switch: flag it as double support
            sup[m] = np.where(sw[:, 2] - ph.z_ground < self.cfg["double_support_height_m"], 0.0, ph.side)
        vel = np.gradient(com[:, :2], t, axis=0)
        acc = np.gradient(vel, t, axis=0)
        zmp = com[:, :2] - acc / self.k_c ** 2         # cart-table / LIPM relation p = c − c̈ / k_c²
        dcm = com[:, :2] + vel / self.k_c
        first = idx == 0                               # samples of the current step
        plan = Plan(t_s=t, com=com, zmp=zmp, dcm=dcm, l_sole=ls, r_sole=rs, support=sup,
                    com_vel=np.column_stack([vel, np.zeros(n)]),
                    ankle_offset=np.column_stack([np.where(first, ankle_offset[0], 0.0),
                                                  np.where(first, ankle_offset[1], 0.0)]))
        return plan
