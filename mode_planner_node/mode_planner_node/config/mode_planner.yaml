# Parallel walk / run / hop planner (seed 001, Honda push recovery, Sections IV-V).
# Every number is the paper's where it gives one; the paper gives few, so most are ASSUMPTIONS,
# marked as such with the reason. Units: m, s, N, kg, rad.

g_mps2: 9.81
mass_kg: null                # m: null = total mass of the MuJoCo model (5.36 kg)
planner_dt_s: 0.02           # the paper's planner period (Section II: 20 ms)
sample_dt_s: 0.01            # ASSUMPTION: discretisation of the LTVIP (eq. 5); 1/2 of the planner period,
                             # fine enough for 0.3 s steps (30 samples/step), cheap enough for 20 ms cycles
plan_horizon_s: 0.2          # length of the Plan handed to the state manager (as the other gaits)
cycle_cache: true            # share among a cycle's candidates what they have in common (eq. 5's A, B, the cyclic
                             # factors, per-timing terms), evaluate footstep candidates stacked and run the per-sample
                             # loops as Numba kernels (planner_jit.py); identical results bit for bit; false = each
                             # candidate evaluated on its own by the NumPy code (the tests' reference, slower)
pendulum_cache_entries: 256  # ASSUMPTION: constant-height pendulums (eq. 5's A, B and cyclic factors per sample count)
                             # and the approximate model's height profiles the fast cycle keeps across cycles (a full
                             # cache starts afresh; results do not depend on it). MEASURED: 93 entries, 0.5 MB after
                             # 200 varied pushed cycles of the bench's inputs, so 256 bounds the memory, dropping none
# ASSUMPTION: the CoM height each cycle starts from is kept in z0 + [lo, hi] and its rate within
# +-this (the NAO's legs: standing CoM 0.262 m with bent knees; a 0.04 s flight needs v_z = g T_f / 2 = 0.2 m/s)
start_height_band_m: [-0.04, 0.03]
start_height_rate_max_mps: 0.5
max_height_accel_mps2: 5.0   # ASSUMPTION: |z_dd| of a support part (0.5 g; a steady 0.04 s-flight run needs
                             # g T_f / (T - T_f) = 2.5 m/s^2 at T = 0.2 s); null = unbounded (before issue 9)
z0_m: 0.26                   # nominal CoM height above the ground (NAO standing keyframe CoM ~0.262 m)

# --- the command (Fig. 5): footsteps = v_des + v_offset,i ; three steps (target gait 2 + first cyclic) ---
step_duration_s: 0.3         # T (nao_gait_nodes footsteps.yaml: 0.3 s walks on this model)
double_support_ratio: 0.2    # walking: T_ds / T (footsteps.yaml)
foot_spacing_y_m: 0.10       # |v_offset,L - v_offset,R| = distance between the hip joints (2 * HipOffsetY)
first_step_duration_s: 0.6   # ASSUMPTION: the first step shifts the weight onto the right foot in a long
first_step_double_support_ratio: 0.5   # double support (the paper starts from walking; we start standing)
start_delay_s: 0.3           # standing before the first step (footsteps.yaml)
max_vx_mps: 0.25             # ASSUMPTION: command clamp (footsteps.yaml max_step_x 0.08 m / 0.3 s)
max_vy_mps: 0.12
measured_footholds: true    # true: the support foot is placed where it landed (leg FK of the measured joints +
                             # IMU roll/pitch, during double support) instead of where it was planned
command_accel_mps2: 0.3      # ASSUMPTION: per step the planned command approaches the user's by at most
                             # this * T (a start from rest; the first weight-shift step plans v = 0).
                             # MEASURED: without it 0.2 m/s from t = 0 fell at 1.4 s (first landing 0.12 m ahead)
zmp_offset_x_m: 0.02         # desired ZMP in the support sole (footsteps.yaml zmp_offset_x_m)
swing_height_m: 0.02         # walking swing apex (footsteps.yaml)
swing_profile: quintic       # x, y blend of the swing foot (nao_gait_nodes footsteps.swing_pose): quintic
                             # (peak speed 1.875x the mean) | smooth_trapezoid (1/(1 - ramp); issue 8 i8a)
swing_ramp_fraction: 0.25    # ASSUMPTION (footsteps.yaml's): smooth_trapezoid's (1 - cos) speed ramp share

# --- support polygon and friction (eq. 15) ---
polygon_margin_m: 0.01       # the sole outline (nao_v6_params.yaml `sole`) shrunk by this (stabilizer.yaml)
friction_mu: 1.0             # ASSUMPTION: the planner's friction cone; the sim has mu = 1000 (thesis), but
                             # a real floor gives ~1; |x_dd| <= mu (g + z_dd)

# --- flywheel (eqs. 16-18): the upper body rotating about the hip pitch axis (sagittal torque) and about
# the support hip roll axis (lateral torque; seed 001: "we approximate the angle of the hip joints to the
# flywheel", ASIMO uses both axes). The planned angles travel as Plan.torso_pitch / Plan.torso_roll; the
# stabilizer realises them as the torso orientation of its IK (hip pitch / hip roll joints).
flywheel_inertia_kgm2: null  # I_wheel about the hip pitch axis: null = upper body (torso, head, arms) of the MJCF
flywheel_max_torque_Nm: 1.5  # ASSUMPTION: what the hip pitch servos can spare (URDF HipPitch effort ~1.33-3.0 N m)
flywheel_max_angle_rad: 0.25 # ASSUMPTION: torso pitch excursion kept clear of the IK limits
flywheel_roll_inertia_kgm2: null   # I_wheel about x through the support hip: null = the upper body of the MJCF
flywheel_roll_max_torque_Nm: 1.5   # ASSUMPTION: what the stance hip roll can spare: HipRoll continuous 3.58 N m
                                   # (NAO_FACTS motor table) less the ~1.5 N m the upper body's weight puts on it
                                   # 0.05 m from the stance hip in single support
flywheel_roll_max_angle_rad: 0.12  # ASSUMPTION: torso roll kept well inside the hip roll ranges (LHipRoll
                                   # -0.379 .. 0.790, RHipRoll -0.790 .. 0.379 rad; the stance hip reached -0.379 in
                                   # the lateral fall of issue 9 part E): ~7 deg, a third of the 0.379 limit
# [pitch, roll]: which wheels are used. Roll off: MEASURED (issue 9 part G, README) with it (b)/(c) survive
# 0.25-0.5 N s more sideways, (a) 0.25 less, forward unchanged, but walking 0.2 m/s for 8 s falls (4.7-8 s)
flywheel_axes: [true, false]
# Return to upright (not in the paper; Flywheel.distribute_with_return): a critically damped return at this
# natural frequency [Hz], its reaction handed to the ground only within the polygon; null = none (eqs. 16-18
# alone: the wheel stays where the residual left it). MEASURED: the roll wheel without a return parked at its
# angle limit after the first (nominally saturated) weight shift and the unpushed walk fell at 1.79 s.
flywheel_return_hz: null           # pitch: none (as before issue 9 part G)
flywheel_roll_return_hz: 1.0       # ASSUMPTION: ~ a step's rhythm (0.3 s steps); the return settles in ~0.5 s

# --- cyclic gait criterion and template torque (eqs. 8-14) ---
# tau_template = -m (g + z_dd) * w: w = 1 m in double support, this in single support, 0 in flight.
# ASSUMPTION (the paper leaves the shape to the designer): the NAO sole's inner edge is only 2.9 cm
# from the ankle, so a uniform shift saturates the single-support polygon already in nominal walking
template_single_support_weight: 0.25

# --- footstep and timing modification (eqs. 19-21), approximated gradient descent ---
modification:
  iterations: 6              # ASSUMPTION: gradient steps per variable set per cycle (timing, then footsteps)
  df_m: 0.005                # df of eq. (20) [m] (paper: "heuristically determined small values")
  dT_s: 0.01                 # dT of eq. (21) [s]
  step_f_m: 0.02             # ASSUMPTION: first trial length of a (normalised) gradient step on f, halved
  step_T_s: 0.02             #   until the exact cost decreases (backtracking, at most `backtracks` times)
  backtracks: 3
  approx_model: lti          # tau_err~ of eqs. (20-21): constant-height LIP ("LTI pendulum of [8]")

# --- step periods (Section V-C): a step is divided into n periods; limits per period ---
step_periods: 4              # ASSUMPTION: the paper's figures show 4 step periods per step
modify_footstep_until_period: 3   # the current swing target may change in periods < 3 (late phase frozen, Fig. 11)
modify_timing_until_period: 3
jump_until_period: 2         # switching the current step to run/hop allowed in periods < 2; later: from the next step

# --- ranking (eqs. 22-23) ---
w1: 1.0
w2: 0.01                     # ASSUMPTION: weight of e_energy = sum |z_dd[k]| (samples of sample_dt_s)
switch_margin: 0.2           # damping of the Hop/Run oscillation (Fig. 11c): keep the current mode unless the
                             # best other is lower by this fraction of its cost (0 = the paper's plain argmin)
# Jump gate (not in the paper): run/hop may be selected only while the walking plan's e_stability
# exceeds this [N^2 m^2 s]; null = the paper's plain ranking. MEASURED (variant b, walking only):
# every survived push kept e_walk <= 0.243 (forward 2.0, lateral early 2.5, lateral late 3.0 N s);
# every failed one passed 0.3 0.2-0.6 s before its fall (forward 2.25 / 2.5, lateral 2.75 / 3.25 N s).
# Without the gate, (c) chose run/hop where walking survives and fell (forward 2.0, lateral early 2.5).
jump_min_walk_cost: 0.3
stability_eps: 1.0e-4          # ASSUMPTION: e_stability below this counts as 0 (stable; no modification, ties broken
                             # by energy): ~1 mm of ZMP outside the polygon for 70 ms [N^2 m^2 s]

# --- the modes (Section V-A): CoM height acceleration, foot trajectory and limits per mode ---
modes: [walk, run, hop]
mode:
  walk:
    flight_s: 0.0
    double_support_ratio: 0.2
    step_T_min_s: 0.22       # ASSUMPTION: 0.25 s fell on this model (footsteps.yaml), a bit of margin
    step_T_max_s: 0.45
    # footstep limits relative to v_offset of the swing foot, in the support frame (Fig. 5)
    step_x_min_m: -0.06
    step_x_max_m: 0.08       # footsteps.yaml max_step_x_m
    step_y_out_m: 0.06       # outward of the nominal swing place
    step_y_in_m: 0.02        # inward (towards / under the support foot); foot widths keep the legs apart
  run:
    flight_s: 0.04           # ASSUMPTION: a short flight (apex v_z^2/2g = 2 mm) within the NAO's knee torque
    double_support_ratio: 0.0
    step_T_min_s: 0.20
    step_T_max_s: 0.40
    step_x_min_m: -0.08
    step_x_max_m: 0.12       # "the limit for running is wider than walking"
    step_y_out_m: 0.08
    step_y_in_m: 0.02
  hop:
    flight_s: 0.04
    double_support_ratio: 0.0
    step_T_min_s: 0.16       # "the single support when hopping should be shorter than when walking"
    step_T_max_s: 0.30
    step_x_min_m: -0.06
    step_x_max_m: 0.08
    step_y_out_m: 0.06
    step_y_in_m: 0.10        # "only the limit for hopping allows to step on the supporting foot"
flight_foot_lift_m: 0.01     # run/hop: both soles this far up at the flight apex (foot trajectory)

# which parts are on (the Section VI variants): a = footsteps only, b = + timing, c = + mode switching
modify_footsteps: true
modify_timing: true
mode_switching: true
fixed_mode: walk             # the mode used when mode_switching is false

use_virtual_torque: true     # apply the stabilizer's mean virtual torque tau_virt = m z virt_acc over the
                             # first planner period of the target gait (eq. 12); ASSUMPTION: held one period
                             # With the stabilizer's virtual_model local (its own δc) this counts tau_virt twice
                             # above the deadband; measured the best setting anyway (issue 9 part C: off costs
                             # 0.5 N s forward; the hand-off falls walking 0.2 m/s; README "Virtual torque
                             # counted twice?", benchmarks/bench_mode_planner_virtual.py)
# where each cycle starts: predicted = the state manager's prediction (Honda §II: desired model plus the
# stabilizer's correction); plan = the own last plan at t, the push reaching the planner as the
# stabilizer's virtual torque (eq. 12). `predicted` double-counts the stabilizer's correction here
# (it keeps δc after the plan absorbed it) and diverged within 0.6 s stepping on the spot (measured).
start_from: plan
# Only the part of |tau_virt| above this deadband [x, y] enters eq. (12). MEASURED on the MuJoCo NAO
# stepping on the spot (no push): the lateral stabilizer saturates every step (|tau_virt,y| median
# 1.3 N m, max 3.7 N m; sagittal 0); fed in whole, that nominal saturation alone made the planner
# modify every step and fall within 1.2 s. The deadband is an ASSUMPTION set just above those maxima.
virtual_torque_deadband_Nm: [0.2, 4.0]
# The measured state error (IMU: Δx = z0 Δθ, Δẋ = z0 ω of eq. 1) as a DCM error ξ = Δx + Δẋ/ω; the part
# beyond this deadband [x, y] enters the cycle's start state once. MEASURED stepping on the spot: |ξ| up to
# 0.033 m sagittal and 0.064 m lateral without a push (every step tilts the NAO); a 2 N s forward push
# gave 0.085 m. The deadband (ASSUMPTION) sits just above the unpushed maxima.
imu_feedback: true
imu_dcm_deadband_m: [0.04, 0.07]
# dcm_feedback: imu = the IMU estimate above; kinematic = the CoM relative to the support sole from the
# encoders + IMU attitude + gyro through the model (state_estimation.py), compared with the plan's DCM
# relative to its support foot; the part beyond the deadband [x, y] enters every cycle's start DCM.
dcm_feedback: kinematic
# The running swing is re-targeted mid-swing from where the last plan had it (no jump of the foot
# reference when its landing is modified) and its landing may only move as far as the foot can
# still travel: |f_1 - p_swing(t_now)| <= swing_reach_speed_mps * (time to its touch-down), per axis.
# ASSUMPTION 0.35 m/s: the nominal 0.08 m step swings in 0.24 s (0.33 m/s mean); MEASURED on a 2.5 N s
# forward push the modified swing reference ran 0.074 m in 0.06 s while the sole followed 0.027 m
# and touched down 5 cm short. null = no reach limit.
retarget_swing: false          # MEASURED worse (see the README): forward (b) 2.0 -> fell at 2.0 N s
swing_reach_speed_mps: null    # 0.35 MEASURED worse: forward (b) fell at 2.0 N s, lateral early (b) 2.5 -> 2.0
# MEASURED (no push, 3.5 s stepping on the spot / walking 5 cm/s, deadband off): |xi_m - xi_p| sagittal
# p95 0.006-0.008 m, max 0.006-0.011 m; lateral p95 0.040 m, max 0.050-0.051 m (the lateral sway of every
# step differs from the LIP plan). A 2.5 N s push moves the DCM by dv/omega = 0.076 m. ASSUMPTION: the
# deadband [x, y] sits just above the sagittal maxima and inside the lateral p95 (0.035 m lateral gave the
# best survived impulses of 0.035 and 0.05; 0.03/0.03 fell without a push in variant (a))
kinematic_dcm_deadband_m: [0.015, 0.035]
parallel: true               # evaluate the modes in persistent worker processes (parallel.py)
# processes planning the modes (the node's process plus parallel_processes - 1 workers); null: one per
# mode. MEASURED (benchmarks/bench_mode_planner.py --cycles 120 --processes 2,3 --cost-memory 1,4, 2 CPUs
# shared with other work at load 0.5-1.1, issue 9 part P pass 2, 4 runs): 2 processes 1.15-1.24x serial
# (median), p99 3.8-5.0 ms against serial's 4.9-5.8 ms; 3 processes 1.10-1.16x, p99 4.4-5.2 ms (a third
# process on 2 cores waits for one). Whole modes cap any split at ~1.6x with no overhead at all. So 2, one per core of
# this 2-core machine; set parallel: false where the second core is taken (there the workers buy nothing).
parallel_processes: 2
# the deal: longest first by each mode's longest time of the last N cycles (ASSUMPTION: 4 = 80 ms, so a
# push that starts the descents keeps the dear modes apart for a few cycles; MEASURED in the bench, whose
# inputs alternate pushed and quiet, 2 processes: 1 cycle 0.98-1.04x serial, 4 cycles 1.20-1.24x (median))
parallel_cost_memory_cycles: 4
# how long the node polls a worker's answer before blocking on it [s]; MEASURED (bench, 2 processes): 1 ms
# cut the dispatch by ~0.05-0.1 ms but the cycle's median got 0.03-0.05x of serial worse (the spinning
# process takes a core the worker or the other load needs), p99 no clearly better: so 0 (block at once)
parallel_spin_s: 0.0
