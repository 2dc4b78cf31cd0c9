# Walk2014 (Hengst 2014, rUNSWift Walk2014 report; thesis slides "Walk2014").
# Units: m, s, rad, N. (paper) = value from the report / the rUNSWift code it
# describes; the others are chosen for this simulated NAO and say why.

g_mps2: 9.81
com_height_m: 0.26            # CoM above the sole in the walking stance (NAO_FACTS §3, CALC)
step_duration_s: 0.23         # T: BASE_WALK_PERIOD (paper: 0.23-0.25 s; rUNSWift code 0.23)
period_left_gain_s: 0.1       # T = T_base + 0.1 |left| / MAX_LEFT: longer steps when side-stepping (paper)
period_left_max_mps: 0.2      # MAX_LEFT of that rule (rUNSWift Walk2014Generator: 0.2; it used max_speed_y_mps 0.15
                              # here, so T was 0.300 s at 10.43 cm/s instead of 0.282 s; that run then fell at 9.72 s,
                              # with 0.2 it walks 20 s at 8.94 cm/s, batch; the command clamp stays max_speed_y_mps)
min_step_period_s: 0.2        # ASSUMPTION: nominal T clipped to [0.2, 0.5] s (0.2 = the thesis's fastest step; 0.5 = twice the base)
max_step_period_s: 0.5
com_offset_x_m: 0.01          # COM_OFFSET: CoM kept 1 cm ahead of the body base / ankles (paper; B-Human torsoOffset 12 mm)
com_offset_forward_gain_s: 0.06  # ASSUMPTION (measured; rUNSWift: 0): COM_OFFSET grows by this times the forward
                              # step speed [m per m/s]: 0.030 m at 0.3277 m/s, over the sole centre (2.3 cm ahead of the
                              # ankle), against the backward pitch of fast steps. Batch 20 s at 0.3277 m/s with the
                              # overrun below: gain 0 fell at 7.0 s, 0.03 at 11.7 s, 0.05 and 0.06 walk 20 s, 0.07 fell
                              # at 15.9 s, 0.08 at 15.4 s (a narrow window); a constant COM_OFFSET of 0.025 walks it but
                              # makes 10.43 cm/s sideward fall at 3.8 s; 0.05 fails the 0.15 m/s start (heading 16.7 deg)
foot_spacing_m: 0.10          # lateral distance of the sole centres (NAO hip spacing 100 mm)
max_speed_x_mps: 0.35         # max forward speed (paper: 0.3 m/s; raised so the thesis's 32.77 cm/s is not clamped)
max_speed_back_mps: 0.15
max_speed_y_mps: 0.15         # max sideward speed
max_turn_radps: 1.0
forward_change_mps: 0.05      # FORWARD_CHANGE: largest change of the forward speed per step (Walk2014 ratchet; value chosen for this sim)
left_change_mps: 0.05         # LEFT_CHANGE: the same for sideward (value chosen)
base_foot_lift_m: 0.015       # BASE_LEG_LIFT: swing apex (paper 0.012 m). 0.015 here (chosen, measured): a 12 mm lift
                              # scuffs and slips (servo lag); 0.02 saturates the hip pitch servos at T = 0.2 s (sway
                              # scenario, 7.5 cm/s: hip pitch at the torque ceiling 6.4 % of samples, fell at 12.33 s;
                              # 0.015: 2.2 %, walks 20 s at 7, 7.5 and 8 cm/s, where 0.02 falls at 7.5 and 8)
lift_forward_gain: 0.01       # maxFootHeight = base + 0.01 |forward| + 0.02 |left| (forward/left per cycle, paper)
lift_left_gain: 0.02
stride_uses_measured_period: false # true: stride = speed x (running mean of the FSR step periods), see walk2014.py; false: speed x T (Walk2014)
period_average_weight: 0.3    # weight of the newest period in that running mean
lateral_stride_period: nominal  # nominal: the sideward stride per cycle is vy x 2T (rUNSWift); measured: vy x 2 x that
                              # running mean (as lipm3d.yaml's key). OPTION, off (measured, batch 20 s from t = 0, issue 8
                              # part W): it walks 0.05-0.10 m/s sideward but falls at 0.1043, 0.11, 0.12 and 0.125 m/s, which
                              # the default walks (8.94 cm/s at 0.1043). Part V, with k_ankle_pitch +0.02 and the blend:
                              # no fall 0.05-0.125 m/s, 11.00 cm/s at 0.1043, push mean 0.27 s. Only read when
                              # body_spans_measured_period is false (that key strides sideward over the mean too)
body_spans_measured_period: true  # true: the body's forward profile runs over that running mean (clipped to [T, 3T]) and the
                              # stride (forward and sideward) is speed x it; the swing sole still lands at T (see
                              # walk2014.py). DEFAULT since issue 8 part V, measured (batch 20 s from t = 0, DS6 servos,
                              # k_ankle_pitch +0.02, swing-tilt blend 0.02; benchmarks/walk2014_margin.py): 0.3277 m/s
                              # walks 34.66 cm/s (thesis 32.77; false: 30.46), 0.1043 sideward 10.90 cm/s (thesis 10.43;
                              # false: 10.32), no fall over 0.29-0.35 m/s forward (10 commands) and 0.05-0.125 sideward
                              # (5), drift <= 1.49 cm/m, heading within 0.6 deg; push 0.8 N s at 9.75/10/10.15/10.3/10.5 s
                              # rejected in 0.655/0.00/0.00/0.665/0.00 s (mean 0.264; false: 0.54/0.00/0.535/0.235/0.00,
                              # mean 0.262; thesis 0.93). It overshoots the command by 4-10 % (the steps land longer than
                              # planned, as with false). This is rUNSWift's stride over OUR step time, not rUNSWift: on
                              # the real robot its raw-ZMPL switch comes at about T, so it strides v x T over a step
                              # that lasts T; here the pressure filter's lag makes the steps last ~0.263 s for T 0.23 s.
                              # Before the sign fix and the blend (part W) it fell at every command 0.30-0.34 m/s
late_switch_overrun_fraction: 0.5  # ASSUMPTION (measured; rUNSWift: 0, its linearStep ends at T): when the FSR switch
                              # comes after T (here most steps: median 0.26-0.31 s against T = 0.23 s), the body keeps
                              # its forward speed past T for up to this fraction of T, both feet down, instead of
                              # stopping over the support foot and restarting at full speed after the switch (that
                              # speed step tips the new support foot onto its heel, where it pivots in yaw; 0.3277 m/s
                              # fell at 4.6 s). 0.3 fell at 11.5 s, 1.0 walks 20 s (batch, with COM_OFFSET 0.02)
swing_forward_profile: quintic  # forward travel of the swing sole relative to the body over T: quintic = minimum-jerk
                              # 10p^3-15p^4+6p^5 (this code's profile; peak speed 1.875 x the mean). rUNSWift's own is
                              # parabolicStep (constant acceleration then deceleration, peak 2 x the mean; the support
                              # foot linearStep). smooth_trapezoid = footsteps.py's (1-cos) ramp / cruise / ramp, peak
                              # 1/(1-ramp) x the mean: ASSUMPTION (not in rUNSWift), offered because the swing hip pitch
                              # and knee run into the DS6 no-load speed at 0.3277 m/s (issue 8 part D). Not the default:
                              # it lowers the sole's peak speed (0.78 -> 0.55 m/s rel. body) but not the commanded joint
                              # speeds, which peak at lift-off, where the early forward speed adds to the lift's (knee
                              # p95 1.23 -> 1.66 w_0); batch 20 s at 0.3277 m/s: ramp 0.25 fell at 10.8 s (quintic 17.5 s),
                              # only ramp 0.35 walks (0.33 and 0.37 fall, and 0.35 falls at 0.32 m/s): a knife edge
swing_forward_ramp_fraction: 0.25  # ASSUMPTION: ramp share of T at each end of the smooth trapezoid (footsteps.yaml's value)
# FSR logic control (support switch), decided on the 5 ms FSR stream (RobotState.fsr_history)
switch_min_fraction: 0.5      # no switch before T/2 (rUNSWift: "driven by the ZMP switching sign, but must be > T/2")
switch_timeout_fraction: 3.0  # forced switch after 3 T (rUNSWift: "if > 3*T we switch to try to revive")
cop_deadband_m: 0.005         # ASSUMPTION: the weight-has-shifted gate needs the lateral CoP this far on the swing side (noise rejection)
min_total_force_n: 5.0        # below this total the robot is in the air: no switch
# pressure filter G(s) = omega_c / (s + omega_c) on each foot's FSR total
pressure_omega_c_radps: 25.0  # cut-off (chosen: ~4 Hz keeps the 2-4 Hz gait and rejects impact spikes). ASSUMPTION: the
                              # thesis gives G(s) without w_c; rUNSWift's ZMPL uses the raw cells. Its lag (tau = 40 ms) is
                              # why the steps last ~T + 35 ms: the raw ZMPL crosses at ~T (issue 8 part W,
                              # benchmarks/walk2014_margin.py --lag). 100 or 1000 rad/s switch at T but fall at 0.3277 m/s
                              # (4.7 / 3.2 s: bounce at T/2; 2.5 / 2.3 s with a 0.75 T gate: the lifted foot re-lands)
pressure_discretisation: exact  # exact (zero-order hold) or tustin
fsr_dt_s: 0.005               # sample period of the filter: the state manager's 5 ms FSR stream (variable dt is passed per sample)
# gyro feedback on the support ankle: offset = k * filtered gyro
gyro_dt_s: 0.02               # the gyro filter runs once per plan (the planner period; its first sample's dt)
gyro_omega_c_radps: 22.3      # first-order gyro filter; 0.8 old / 0.2 new per 10 ms (paper) = -ln(0.8)/0.01
# History: first measured with the URDF-effort servos (batch, 20 s, 0.15 m/s forward and 0.05 m/s
# sideward): pitch +0.07 / -0.07, +0.02 and +0.01-with-roll fell or slowed down forward walking; roll
# +0.02 alone walked; pitch -0.02 with roll +0.02 walked both ways. With the DS6 servos at the thesis's
# speeds the pitch sign matters (below; issue 8 part K).
k_ankle_pitch: 0.02           # ankle pitch offset per gyro y [rad per rad/s]; rUNSWift's sign (gyroY/25) and B-Human's
                              # (gyroForwardBalanceFactor 0.05 on the V6). SIGN (issue 8 part K, measured): gyro y > 0 is the
                              # torso pitching forward (nose down, torso frame) and +AnklePitch is toe down, so the positive
                              # gain presses the toes while the body falls forward and damps the sagittal sway. The earlier
                              # -0.02 (chosen at 0.15 m/s on the URDF servo caps) anti-damped it: the pitch swing grew
                              # +16 / -19 / +28 deg over 4-5 steps into the 0.3277 m/s fall at 17.50 s.
                              # +0.02 (batch 20 s from t = 0, benchmarks/walk2014_margin.py): 0 falls over 16 forward commands
                              # 0.29-0.35 m/s (-0.02: 8 of the 10 in 0.30-0.35), 0.3277 walks 28.70 cm/s, 0.1043 sideward 9.11
                              # cm/s. The 0.8 N s push's rejection depends on the push time: at 9.75 / 10.00 (the scenario
                              # runner's) / 10.15 / 10.30 / 10.50 s it is 0.00 / 1.04 / 1.44 / 1.82 / 1.25 s (mean 1.11 s;
                              # -0.02: 0.67 / 0.00 / 1.19 / 0.59 / 7.33 s, mean 1.96 s); see docs/walking_notes.md "Walk2014: the gyro
                              # feedback's sign (issue 8, part K)"
k_ankle_pitch_backward: null  # the gain while the torso pitches back (gyro y < 0); null = k_ankle_pitch (rUNSWift). B-Human's
                              # release uses a larger backward factor (0.1 against 0.05 forward on the V6)
k_ankle_roll: 0.02            # ankle roll offset per gyro x [rad per rad/s]
max_ankle_offset_rad: 0.15    # clamp of the feedback offsets
# No imposed sway (the sway arises from lifting the feet). Kept for the reference figure
# walk2014.sway_amplitude only: D of the pendulum relation (as lipm3d)
sway_origin_distance_m: 0.0808
# Plan.support is 0 (double support) while the swing foot is planned lower than this: the
# feet share the ground around the hand-over (the pendulum itself switches instantly)
double_support_height_m: 0.002
horizon_s: 1.0
plan_dt_s: 0.01
stop_settle_s: 0.6           # ASSUMPTION: on a zero command, time to bring the CoM to rest above the feet (about two steps)
stop_stance_tolerance_m: 0.015  # ASSUMPTION: the walk stops once the swing foot stands this close to the standing stance
# Honda's virtual-torque hand-off (Honda §II, §III-B, eqs. 1-3; issue 8 item 2): with the stabilizer's
# virtual_model handoff (or local_handoff), the torque it cannot realise reaches the planner as the state manager's
# prediction virt_acc = tau_virt / (m z_0). true: Walk2014 integrates it into the displaced model
# (delta c, delta c-dot per axis, over the current step) and moves the next foothold by its DCM
# xi_v = delta c + delta c-dot / omega at the support switch (walk2014.py Walk2014Gait.foothold_shift).
# The stabilizer's virtual_model must go with it (stabilizer.yaml per_gait walk2014: local_handoff, which
# hands on what its local pull-back returns to the plan). DEFAULT true since issue 8 item 2 (part H2),
# measured (batch 20 s from t = 0, benchmarks/bench_handoff.py and walk2014_margin.py; against local,
# the fold off): 0.3277 m/s 34.65 vs 34.67 cm/s, 0.1043 sideward 11.76 cm/s at 1.06 cm/m vs 10.89 at
# 1.04 (thesis 10.43), 0.125 sideward 13.95 vs 13.22 cm/s, 0.15 m/s 15.88 vs 15.86 cm/s, the 0.8 N s
# push at 10 s rejected in 0.00 s both; at 11 push times 9.6-10.6 s mean 0.22 vs 0.19 s, at most 0.66 s
# both (thesis 0.93). The fold acts where the walk goes sideward (outward shifts of the leading foot);
# walking forward xi_v points inward at nearly every switch (the shifts stay below 0.01 mm) and the
# pushed run moved one foothold. With virtual_model handoff (no local model) the fold gains nothing over
# handing on to nobody (33.79 cm/s, push 0.65 s, sideward 11.19 cm/s at 1.51 cm/m; the current step
# variant below 33.60, 0.42 s, 10.56 at 1.51) and both lose to local. docs/walking_notes.md
# "Virtual-torque hand-off per gait".
use_virtual_torque: true
# Bound of that foothold shift per axis (sagittal, lateral outward) [m]. ASSUMPTION: sagittal 0.03 = the
# stabilizer's virtual_offset_limit_m (the local model may not be displaced further either; Walk2014's
# stabilizer has no sagittal loop, axis_gain_scale [0, 1], so nothing is handed on in x today); lateral
# 0.005 (measured, with local_handoff, batch 20 s, the 0.8 N s push at 11 times 9.6-10.6 s): 0.0025 /
# 0.005 / 0.01 reject them in 0.22 / 0.22 / 0.22 s mean (0.66 s at most; local 0.19 s, 0.66), 0.015 in
# 0.43 s mean with 3 of the 11 over the thesis's 0.93 s (1.33 / 1.40 / 1.36 s), 0.03 fell pushed at
# 10.3 s; sideward at 0.1043 m/s 0.005: 11.76 cm/s at 1.06 cm/m, 0.01: 11.59 at 1.06, 0.015: 11.84 at
# 0.95. The smallest bound that keeps the sideward gain; 15 mm would also be the most the inner sole
# edges allow inward (100 - 2 x 38.77 = 22.5 mm apart at foot_spacing_m, NAO_FACTS sole, less 7.5 mm).
virtual_foothold_limit_m: [0.03, 0.005]
# Bound of the inward lateral part (towards the support foot) of that shift [m]. ASSUMPTION (measured):
# Walk2014's plan has no sway, so in every single support the stabilizer's lateral error is the rock
# over the support foot, and the hand-off's xi_v points towards the support side by 4-8 cm per step
# (virtual_model handoff; a foothold moved by it crosses the feet: clipped to 15 mm each way, 0.3277 m/s
# fell at 3.53 s). 0 = only the outward part is answered (a capture step away from the support foot; an
# inward displacement is answered by the other foot a step later, where it points outward). With
# local_handoff (outward bound 0.015) an inward bound of 0.005 rejects the push at 10/10.15/10.5 s in
# 1.57/1.27/1.53 s (0.00 with 0).
virtual_foothold_inward_limit_m: 0.0
# Which foothold answers xi_v: next = the following step's, once, at the support switch (rUNSWift
# re-plans each step from the new support foot there); current = the landing of the step in progress,
# re-planned at every plan (Honda's 20 ms planner cycle) until touch-down. next (measured, with
# local_handoff and an outward bound of 0.015): current walks 0.3277 m/s at 33.16 cm/s but sideward only
# 8.97 cm/s at 0.1043 (thesis 10.43); with virtual_model handoff, next fell at 3.59 s at 0.3277 m/s
# (with a 15 mm inward bound: the hand-off of the bare rock moved every foothold by the bound).
virtual_foothold_step: next
