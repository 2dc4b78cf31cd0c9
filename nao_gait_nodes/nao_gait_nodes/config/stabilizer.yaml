# Stabilizer (Honda §III), the 0.5 ms tier inside the bridge.
mass_kg: null                 # m: null = total mass of the MuJoCo model (5.36 kg)
g_mps2: 9.81
z0_m: 0.26                    # z_0: CoM height above the ankle for Δx ≈ z_0·Δθ (eq. 1) [m]
# Gains of eq. (1) from the DCM of the error LIP (eq. 2, ω = sqrt(g/z_0)): with the ZMP shift
# p_τ = −τ/(m g) (eq. 3) and ξ = Δx + Δẋ/ω, choosing p_τ = (1 + k_dcm/ω)·ξ gives ξ̇ = −k_dcm·ξ,
# i.e. k_x = m g (1 + k_dcm/ω), k_v = k_x/ω. k_dcm: convergence rate of the error DCM [1/s].
k_dcm_per_s: 4.0
# Scales of k_x and k_v of eq. (1) per axis (sagittal x, lateral y) [-]. Measured on the MuJoCo
# NAO: with error_estimate = imu (Δx = z_0·Δθ of the torso) the sagittal loop excites a pitch
# oscillation (the torso rotates against the torque-limited hip/HipYawPitch servos, so the torso
# tilt is not the whole-body inclination; walking in place: 10 deg at scale 1, 2.8 deg at 0), and
# only [0, 1] walked 20 s at 0.1 m/s (max tilt 13.6 deg; 0.08 and 0.12 m/s fell). With
# error_estimate = kinematic both axes at full gain walk 20 s at 0.08 and 0.1 m/s forward and
# 0.05 m/s sideward with max tilt 4-5 deg.
kx_scale: [1.0, 1.0]
kv_scale: [1.0, 1.0]
axis_gain_scale: [0.0, 1.0]   # common factor on both; [0, 1] = no sagittal loop (the setting
                              # walk2014 was tuned with); per_gait below switches the others
# Δx estimate: imu = z_0·Δθ from the IMU tilt (eq. 1, Fig. 3); kinematic = CoM relative to the
# support sole from IMU + measured joints (Stabilizer.kinematic_error), Δẋ by filtered difference.
error_estimate: imu
gyro_lowpass_hz: 30.0         # first-order filter of the gyro before Δẋ = z_0·ω_gyro
# Support polygon (sole outline in the sole frame from nao_v6_params.yaml `sole`), shrunk by:
polygon_margin_m: 0.01
# Realising the saturated torque τ_GR on a position-servoed ankle: an ankle-angle offset
# δq = τ_GR_share / K_ankle (K_ankle: the ankle servo stiffness kp of the model [N m/rad]).
ankle_stiffness_Nm_per_rad: null    # null = the MJCF's actuator kp of LAnklePitch (111.6 in nao_v6.xml, DS6 servo model; 60.46 with sim motor_model "urdf": set it then)
ankle_offset_limit_rad: 0.15
torque_ratio_single: 1.0      # share of τ_GR realised at the ankle in single support
torque_ratio_double: 1.0      # in double support (split evenly over the two feet)
# Model-ZMP control (§III-B): τ_virt = −(τ_stab − τ_GR) accelerates the desired CoM by
# τ_virt/(m z_0) (eq. 2). The planner would absorb it; here the desired-model correction δc also
# returns to the plan with a critically damped spring of this natural frequency (0 = never).
virtual_torque_gain: 1.0
virtual_return_hz: 1.5
virtual_offset_limit_m: 0.03
# Where the displaced desired model lives: local = δc above, integrated here and added to the
# reference; handoff = Honda §II/§III-B: only τ_virt/(m z_0) is handed on (state manager prediction
# "virt_acc"), the planner folds it into its model (zmp_preview use_virtual_torque), δc stays 0
# (with local AND a planner that absorbs it, the displacement is counted twice). In handoff the
# τ_virt handed on is the part of τ_stab not realisable about the plan's ZMP clamped into the
# polygon (Stabilizer._handoff_virtual_torque_t). local_handoff = both, the displacement counted
# once: δc is integrated here with its pull-back as in local, and what the pull-back returns to the
# plan, 2w δċ + w² δc (the spring's part of δc̈), is what is handed on as virt_acc, so the displaced
# model is δc here plus what the planner took over, never the same part in both (issue 8 part H2).
# Default local (dmp, mode_planner); per_gait lipm3d and zmp_preview: handoff (issue 8 item 2, p8x);
# walk2014: local_handoff (part H2); measured per gait in docs/walking_notes.md "Virtual-torque
# hand-off per gait".
virtual_model: local
# Torso orientation wanted: roll 0, pitch from the reference.
# Joint targets for the joints the gait does not drive: the reset keyframe's values.
# Swing-leg hip-roll compensation of the servo sag under load (position-controlled NAO) [rad].
support_hip_roll_rad: 0.0
# Support hip-roll servo-compliance compensation (issue 8 i8c; Stabilizer._hip_roll_compliance_t):
# the expected static sag tau_g / kp of the loaded support hip-roll servo added to its target,
# ramped with the leg's planned load (the reference ZMP between the soles), not switched at lift-off.
hip_roll_compliance:
  enabled: false              # off for every gait (see per_gait zmp_preview below for why)
  # ASSUMPTION (from a measurement, not a robot figure): tau_g = kp x the mean sag of the support
  # hip roll in single support without compensation (ZMP preview sway run, target - measured:
  # 0.0073 rad left, 0.0075 right) = 171.7 x 0.0073 = 1.25 N m; statically ~ (m - m_leg) g x half the
  # hip width 0.05 m = 2.2 N m, less what the swing leg and the dynamics take. Measured (20 s):
  # 1.0 and 1.25 both swing 7.18 mm at T = 0.2 s (7.59 without); 1.25 rejects the 0.8 N s push in
  # 0.00 s but turns the 25.73 cm/s walk by -3.77 deg; 1.0: 4.06 s and -2.09 deg. 1.7 and 2.2 N m
  # over-compensate (a 0.83 Hz lateral wobble appears). (issue 8 i8c, README)
  torque_Nm: 1.25
  kp_Nm_per_rad: null         # null = the MJCF's LHipRoll actuator kp (171.67 N m/rad, DS6)
# Servo-sag feed-forward (issue 8 p8s; servo_sag.py): the planned joint torques (MuJoCo inverse
# dynamics of the IK pose under the plan's cart-table CoM acceleration; the ground reaction as point
# forces on the soles, split by the reference ZMP's load share) through each servo's stiffness:
# target += tau / kp. Model-based: no torque is assumed or fitted (hip_roll_compliance above assumes
# one). Checked: standing, every leg joint's servo torque within 0.1 N m; support hip roll in the ZMP
# preview sway run 1.51 / 1.51 N m (model) against 1.38 / 1.51 measured. Off by default (opt-in;
# per_gait zmp_preview below says why); on for lipm3d (per_gait lipm3d, issue 8 part U).
servo_sag_feedforward:
  enabled: false
  # ASSUMPTION (a choice): the joints it acts on, the hip rolls (the NAO walk engines' "hip roll
  # compensation"). Measured, ZMP preview sway at T = 0.2 s: none 7.59, hip rolls 6.95, + ankle rolls
  # 6.94, every leg joint 6.88 mm (the plan itself 6.61); all three walk 0.2573 m/s for 20 s.
  joints: [LHipRoll, RHipRoll]
# Swing foot placed relative to the measured support sole and kept level in the world
# (measured torso tilt) in single support; see Stabilizer.plain_ik.
swing_tilt_compensation: true
swing_relative_to: measured  # measured: FK of the measured support leg; desired: the planned support sole
# Blend of that placement with the plan's by the planned swing height dz above the support sole:
# w = smoothstep(dz / h), 0 at lift-off and touch-down. null = w 1 throughout single support, so the
# targets jump where double support takes both soles from the plan (ZMP preview at touch-down: knee
# -8 deg in 5 ms; the robot is thrown up 9.5 mm and turns and slides on the nearly unloaded new
# support sole; issue 8 p8y). per_gait zmp_preview: 0.02 (issue 8 p8x).
swing_tilt_blend_height_m: null
# Safe stand when the tiers above stop answering (nao_gait_nodes/control/safe_stand.py; the bridge's
# tier_loss_timeout_s starts it, realtime mode): land the swing foot over safe_stand_land_s, then
# shift the CoM to the middle of the feet over safe_stand_shift_s. Assumptions: 0.1 s is about
# half a swing phase of the gaits (steps of 0.2-0.4 s); 0.5 s moves the CoM ~5 cm at < 0.2 m/s.
safe_stand_land_s: 0.1
safe_stand_shift_s: 0.5
# Flight (Reference.flight, the mode planner's run/hop): no ground torque while both FSR sums are
# below this fraction of m g (DESIGN §7: flight = both feet below 5 % of m g).
flight_fsr_fraction: 0.05
ik_every_n: 1                 # recompute the leg IK every n steps (feedback terms every step)

# The gait this stabilizer serves ("" = none): its per_gait settings apply under any explicit
# overrides. The batch runner sets it from its gait; the bridge from parameter controller_gait.
gait: ""
per_gait:
  # zmp_preview: the kinematic CoM-error estimate with both axes on walks 20 s at 0.08-0.12 m/s
  # forward and 0.05-0.08 m/s sideward (max tilt 4-5 deg); with the shared defaults (imu, no
  # sagittal loop) only 0.1 m/s walked 20 s (max tilt 13.6 deg).
  # hip_roll_compliance (issue 8 i8c) is left off here: it lowers the sway (7.59 -> 7.18 mm at T = 0.2 s)
  # but a push can leave a lasting 0.83 Hz lateral wobble (pushed at 10.15 s: never rejected, 0.00 s
  # without it) and the 25.73 cm/s walk turned -3.77 deg; turn it on with
  # {hip_roll_compliance: {enabled: true}} (docs/walking_notes.md "ZMP preview: CoM swing, push rejection, thermal report").
  # servo_sag_feedforward (issue 8 p8s) is left off here too (opt-in): on, the sway falls 7.59 -> 6.95 mm
  # at T = 0.2 s and the 0.8 N s push at 10.00 s is rejected in 0.00 s (1.51 without), but the start
  # from t = 0 at 0.15 m/s turns +3.11 deg in 4 s (tests/test_start_stop_steer.py bounds 3 deg; it turns
  # left at 0.13-0.16 m/s, cause not found). Turn it on with {servo_sag_feedforward: {enabled: true}}
  # (docs/walking_notes.md "The 0.2 s step and the CoM swinging offset").
  # virtual_model handoff with swing_tilt_blend_height_m 0.02 (issue 8 p8x; with zmp_preview.yaml
  # use_virtual_torque true): Honda's hand-off of τ_virt to the preview model, and the swing placement
  # blended into the plan's by the planned swing height (w = smoothstep(dz / 0.02 m), 0.02 m = the swing
  # apex), which removes the touch-down vault (the landing leg's targets jumped 8 deg in 5 ms where
  # double support takes the soles from the plan; the robot was thrown up 9.5 mm, turned and slid on
  # the unloaded new sole; p8y). Either alone had no margin: the hand-off without the blend drifted
  # 1.98 cm/m sideward (bound 2) and passed the start test at +2.91 deg (bound 3); local with the blend
  # passes everything too but keeps the pull-back spring the paper does not have. Measured, both
  # together against the old default (local, no blend; 20 s batch, benchmarks/bench_handoff.py, README
  # "Virtual-torque hand-off per gait"): thesis forward 26.71 vs 25.27 cm/s (thesis 25.73), push 0.8 N s
  # rejected 0.00 vs 1.51 s (thesis 1.01), sideward 7.89 cm/s 0.24 vs 8.51 cm/s 0.81 cm/m, 0.15 m/s
  # 17.73 cm/s vs fell 17.08 s, start test 2.83 cm/m +0.07 deg vs 1.63 cm/m -0.20 deg, heading RMS
  # 0.17-0.22 vs 1.8-1.9 deg, 0.3 rad/s turn walks 20 s vs fell 9.96 s. Worse: the T = 0.2 s CoM
  # swing 7.99 vs 7.59 mm median (thesis 5.8, unmet either way). 0.02 = footsteps.swing_height_m (the
  # apex: w reaches 1 at mid-swing). Measured around it with the hand-off: the swing falls with h
  # (0.0175 8.99, 0.025 7.53, 0.0275 7.60 mm) while the forward speed rises past the command (0.025:
  # 27.40 cm/s; the start drift 2.97 cm/m), and 0.015 stops realising the 0.2 s step (cycle 0.79 s).
  # 0.01 failed the start test's drift (3.56 cm/m, bound 3.5; with local). Walk2014 jumps at its switches as well (hip/knee 7.9 deg in
  # 5 ms; 1.3 with 0.02) and takes 0.02 as its default too (per_gait walk2014 below, issue 8 p8j).
  zmp_preview: {error_estimate: kinematic, axis_gain_scale: [1.0, 1.0], virtual_model: handoff,
                swing_tilt_blend_height_m: 0.02}
  # lipm3d: no double support and re-planning from the observed CoM: falls within 2 s with the
  # shared defaults (stepping in place too); walks 20 s with the sagittal loop on and the swing
  # sole from the plan (the imu estimate: the kinematic one makes the T = 0.2 s sway run fall at 3.2 s).
  # virtual_model handoff (issue 8 item 2, Honda's hand-off at gain 1.0): 3D-LIPM re-plans from the
  # observed CoM (closed loop), which already holds what the unrealised torque did, so it takes the
  # hand-off by that closed loop: no local δc, virt_acc not folded (that would count it twice).
  # Measured against local (benchmarks/bench_handoff.py, 20 s batch): 0.325 m/s 36.26 vs 34.41 cm/s,
  # 0.15 m/s 17.64 vs 17.27 cm/s, the 0.8 N s push rejected in 0.00 s both, nothing fell.
  # servo_sag_feedforward on (issue 8 part U): the loaded support hip roll sags (p8s: ~0.008 rad) and
  # the feet land 2.3 mm narrower than planned (97.7 against 100 mm in single support; 99.6 with it).
  # Relative to each support foot the CoM is then ~1.5 mm closer than planned, and 3D-LIPM's closed
  # loop takes that for a pendulum state: Algorithm 1 stretches every step. Measured (batch 20 s,
  # with lipm3d.yaml innovation_velocity_filtered; off -> on): T = 0.2 s sway cycle 0.440 -> 0.402 s
  # (realised, DESIGN §7), swing 7.74 -> 6.54 mm (thesis 6.6); 0.325 m/s 35.75 -> 36.07 cm/s,
  # 0.0992 sideward 10.57 -> 10.44 cm/s, 0.05 sideward drift 1.07 -> 0.89 cm/m, 0.8 N s push 0.00 s
  # both. docs/walking_notes.md "3D-LIPM and Walk2014 at the 0.2 s step".
  lipm3d: {axis_gain_scale: [1.0, 1.0], swing_tilt_compensation: false, virtual_model: handoff,
           servo_sag_feedforward: {enabled: true}}
  # walk2014: the shared defaults (forward faster with the lipm3d setting, 12.6 against 8.5 cm/s
  # at 15 cm/s commanded, but sideward it then drifts backwards). virtual_model local_handoff (issue 8
  # item 2, part H2; with walk2014.yaml use_virtual_torque true): Walk2014 folds the hand-off into its
  # next foothold (walk2014.py Walk2014Gait.foothold_shift) and the local pull-back stays on top,
  # because it measurably helps: Walk2014's plan has no sway, so the local δc follows the rock over
  # the support foot that the plain hand-off passes on as a displacement. Measured (batch 20 s from
  # t = 0, benchmarks/bench_handoff.py --gaits walk2014 --tests fast push side slow, walk2014_margin.py):
  # local_handoff / local / handoff (+ the fold): 0.3277 m/s 34.65 / 34.67 / 33.79 cm/s (thesis 32.77),
  # 0.8 N s push at 10 s rejected 0.00 / 0.00 / 0.65 s (thesis 0.93; pushed at 11 times 9.6-10.6 s:
  # mean 0.22 / 0.19 s, at most 0.66 / 0.66 s), 0.1043 sideward 11.76 / 10.89 / 11.19 cm/s at 1.06 /
  # 1.04 / 1.51 cm/m (thesis 10.43; bound 2), 0.15 m/s 15.88 / 15.86 / 15.31 cm/s; nothing fell. handoff
  # without the fold (nobody uses virt_acc): 33.76 cm/s, push 0.65 s, 11.15 cm/s at 1.45 cm/m. The
  # pull-back is what the push figure and the forward speed need; the fold adds the sideward gain.
  # swing_tilt_blend_height_m 0.02 (issue 8 p8j; Walk2014's swing apex is 0.015 m + 0.01 |vx 2T| +
  # 0.02 |vy 2T| = 15-16.5 mm, so the measured placement weighs at most 0.89 at the apex): it takes out
  # the touch-down vault (hip/knee targets jumped 7.9 deg in 5 ms) and is measured better than off
  # (benchmarks/walk2014_margin.py --stabilizer, batch 20 s from t = 0): the 0.8 N s push at 10 s is
  # rejected in 0.00 s (1.04 off; thesis 0.93), at 9.75/10/10.15/10.3/10.5 s 0.54/0.00/0.54/0.23/0.00
  # (off 0.00/1.04/1.44/1.82/1.25, mean 0.26 against 1.11 s); 0.3277 m/s walks 30.46 cm/s (28.70), every
  # one of 16 forward commands 0.29-0.35 m/s and 6 sideward 0.05-0.125 m/s walks 20 s, each faster than
  # off (0.1043: 10.32 against 9.11 cm/s); headings within 0.7 deg. Costs (scenario runner): forward
  # 0.15 m/s 15.23 -> 14.23 cm/s, sideward 0.1043 drift 0.19 -> 1.03 cm/m, the T = 0.2 s sway cycle
  # 0.460 -> 0.478 s. 0.01 / 0.015 also walk the ladder and take the 10 s push to 0.00 s (mean 0.36 /
  # 0.32 s) but drift sideward at 5 cm/s 4.78 / 2.25 cm/m (off 1.88, 0.02: 1.58). docs/walking_notes.md part K.
  walk2014: {swing_tilt_blend_height_m: 0.02, virtual_model: local_handoff}
  # mode_planner (mode_planner_node): as lipm3d (imu estimate, sagittal loop on, swing sole from the
  # plan): stepping on the spot walked 4 s; zmp_preview's setting (kinematic) fell at 0.96 s (measured,
  # an earlier state of the planner). virtual_model stays local (issue 9 part C, measured with the
  # planner's eq. 12 tau_virt on): handoff fell walking 0.2 m/s at 3.16 s and lost 0.5-1.5 N s of push.
  mode_planner: {axis_gain_scale: [1.0, 1.0], swing_tilt_compensation: false}
  # dmp: the learned primitives balanced as the thesis does ("Model: Walk2014"): Walk2014's settings,
  # but not its hand-off (issue 8 part H2): the primitives replay a fixed layout (learning/gait.py
  # DmpGait), with no footstep planned online to move, so nothing would fold virt_acc (local_handoff
  # without a fold is local; handoff without one loses the correction).
  dmp: {}
