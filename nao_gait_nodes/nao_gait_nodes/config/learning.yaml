# Learned walking from 3D points (thesis seed 000, second half; DESIGN.md §10).
# Package nao_gait_nodes.learning: skeleton (demonstrations), bvh, mapping, dmp, gait, power.
# Units: m, s, rad. (thesis) = value on the slides; ASSUMPTION = not given there, chosen and why.

# ---------------------------------------------------------------- demonstrations (skeleton.py)
skeleton:
  rate_hz: 30.0                 # Kinect frame rate (thesis: Kinect; 30 Hz is the sensor's rate)
  # ASSUMPTION: a 1.75 m adult with Winter's segment proportions (Winter, Biomechanics and Motor
  # Control of Human Movement, 2009, Fig. 4.1): thigh 0.245 H, shank 0.246 H, ankle height 0.039 H,
  # hip half-width 0.191 H / 2, foot (ankle -> toe) 0.116 H ~ 0.152 H x 0.8.
  height_m: 1.75
  hip_offset_y_m: 0.0875        # pelvis centre -> hip joint, lateral
  hip_offset_z_m: 0.08          # pelvis centre -> hip joint, down
  thigh_m: 0.429
  shank_m: 0.430
  ankle_height_m: 0.068         # ankle joint above the sole
  foot_length_m: 0.16           # ankle -> toe point ("FootLeft" of a Kinect skeleton), forward
  spine_m: 0.50                 # pelvis centre -> spine_shoulder
  shoulder_half_width_m: 0.18
  upper_arm_m: 0.30
  forearm_m: 0.26
  # Kinect-like measurement errors. ASSUMPTION: Kinect v2 joint positions jitter by a few mm
  # (Otte et al. 2016 report 2-10 mm for lower-body joints at 2 m); white noise plus a slow
  # random-walk jitter, and frames dropped at random (tracking lost).
  noise_sigma_m: 0.004
  jitter_sigma_m: 0.002         # random-walk step per frame, pulled back with time constant below
  jitter_tau_s: 0.5
  drop_probability: 0.03        # a frame is missing (row of NaN in the CSV)
  seed: 10
  # The known joint-angle curves. No recorded human data set is reachable here, so the curves are
  # ASSUMED: the NAO-feasible pattern of the ZMP preview gait (straight, sideward) and a
  # quasi-static kick, turned into leg joint angles by the NAO leg IK; the human skeleton is driven
  # by those angles (angles transfer between bodies; step lengths scale with the legs).
  straight: {vx_mps: 0.1, vy_mps: 0.0, steps: 10}      # 10 straight steps (thesis scenario)
  sideward: {vx_mps: 0.0, vy_mps: 0.05, steps: 20}     # 20 sideward steps (thesis scenario)
  settle_s: 0.8                 # after the last step: the CoM moves over the feet's midpoint and rests
  # footsteps.yaml overrides for that ZMP preview pattern: the demonstrations are this package's
  # data set (the learned primitives, PoWER's weights and results/learning were made from them), so
  # they keep the quintic swing-foot profile they were generated with when ZMP preview's own default
  # became the smooth trapezoid (issue 8, i8a).
  pattern_footsteps: {swing_profile: quintic}
  kick:                         # ASSUMPTION: a short right-foot kick standing on the left foot
    # (single support kept to 0.65 s: quasi-static 1.55 s on one leg saturated the support hip roll
    # at its 3.35 N m and the robot rolled over, measured)
    shift_s: 0.8                # CoM over the left sole
    shift_y_m: 0.045            # lateral CoM shift (left sole centre is 0.05 m left)
    lift_s: 0.15
    lift_m: 0.025
    back_s: 0.15
    back_x_m: -0.03
    kick_s: 0.15
    kick_x_m: 0.06
    return_s: 0.2
    unshift_s: 0.8
# ---------------------------------------------------------------- mapping (mapping.py)
mapping:
  lowpass_hz: 5.0               # ASSUMPTION: zero-phase Butterworth cut-off; gait content < 3 Hz at 0.3 s steps
  lowpass_order: 2
  resample_dt_s: 0.005          # the state manager's period (5 ms); the planner samples it every 20 ms
  max_gap_frames: 5             # dropped frames bridged by interpolation; longer gaps are an error
  clip_to_limits: true          # angles clipped to the NAO's joint ranges (nao_v6_params.yaml)
# ---------------------------------------------------------------- DMPs (dmp.py)
dmp:
  alpha_y: 25.0                 # ASSUMPTION: the thesis gives none; Ijspeert et al. 2013's 25
  # beta_y = alpha_y / 4 (thesis: critically damped)
  alpha_x: 4.6                  # ASSUMPTION: x(T) = e^-4.6 = 0.01 at the end of the demonstration
  basis_per_s: 25.0             # N_bf per second of demonstration (ASSUMPTION: 1 deg RMS needs ~20/s for 0.3 s steps)
  basis_width_overlap: 0.5      # h_i from the spacing of the centres (Psi_i = Psi_{i+1} = 0.5 at the midpoint)
  tau_min: 0.5                  # physical execution bound 0.5 <= tau (thesis, by trial and error)
  # numerical bound alpha_y * dt / 4 < tau (thesis) is checked from the step size
# ---------------------------------------------------------------- the dmp gait (gait.py)
gait:
  primitives: [straight, sideward, kick]   # played in this order, concatenated by Algorithm 3
  # temporal scaling per primitive (0.5 <= tau, thesis). Measured (batch, the whole scenario): the
  # kick at tau 1.0 and 1.3 fell during its single support (the support hip roll saturates), at 0.8
  # the scenario ends standing.
  tau: {straight: 1.0, sideward: 1.0, kick: 0.8}
  start_delay_s: 0.3            # standing before the first primitive
  dt_s: 0.005                   # regeneration step (Algorithm 2) = the resampled demonstration step
  plan_dt_s: 0.01
  horizon_s: 1.0
  com_height_m: 0.26            # for the plan's ZMP / DCM (LIPM relation p = c - c''/k_c^2), as walk2014
  g_mps2: 9.81
  # the CoM: fk = the primitive's own (torso by forward kinematics); zmp_preview = re-planned by
  # the preview controller so the ZMP follows the played support feet (see gait.balanced_com)
  balance: zmp_preview
  # a foot higher than the other by more than this is the swing foot (plan.support and the hand-over
  # of the world anchor). ASSUMPTION: above the height difference the Kinect noise leaves in most
  # mapped standing samples, well below the demonstrations' 20 mm lift.
  # HipYawPitch played: demonstrated (the mapped, shared value) or zero. ASSUMPTION: zero, because
  # none of the demonstrations turns (their known HipYawPitch is 0) and the mapped value is Kinect
  # noise (1.6-2.2 deg RMS) that turns every planned sole (measured: 12 deg of heading drift and a
  # fall at 9.8 s of the scenario with it)
  hip_yaw_pitch: zero
  single_support_height_m: 0.002
  swing_detect_height_m: 0.008  # a swing is a run above the value before that rises above this somewhere
  # The primitives' weights: null = as learned from the generated demonstrations (the thesis's "before":
  # with the V6 DS6 motors the scenario falls at 6.19 s, 1.5 s into the sideward segment); else an .npz
  # from `learn` (a relative path: from the working directory, else from this config directory).
  # Default: dmp_power_weights.npz here, PoWER's mean w_20 of the sideward primitive from the README's
  # `learn` run (a copy of results/learning/power_weights.npz, 2026-12-15; R = 326.1, the scenario walks
  # without a fall), so that `run.sh --gait dmp` plays the walking the thesis ends with: learned, then
  # improved by PoWER. The straight primitive and the kick keep their demonstrated weights.
  weights_file: dmp_power_weights.npz
  walk2014_feedback: true       # Walk2014's filtered-gyro feedback on the support ankle (its config's gains, but the pitch gain:)
  walk2014_k_ankle_pitch: -0.02 # the pitch gain the dmp gait was measured with (walk2014.yaml's k_ankle_pitch); its own key so
                                # that a change of Walk2014's gain (issue 8 part K: its sign anti-damps the sagittal sway, +0.02
                                # is measured for Walk2014) leaves the dmp gait, its figures and bags/walk_dmp unchanged
# ---------------------------------------------------------------- PoWER (power.py)
power:
  primitive: sideward           # the primitive whose weights are explored (thesis: sideward speed)
  iterations: 30                # budget (the measured run: see README); stops earlier on convergence
  # ASSUMPTION: exploration std of phi [rad/s^2 of the forcing term], divided per joint by |y_g - y_0|
  # (power.py). Measured: at 5.0, 6 of 7 explorations fell or left the joint ranges
  sigma: 2.0
  mu: 0.0                       # phi ~ N(mu, sigma^2) (thesis)
  rollouts_per_iteration: 1     # thesis: one; more are an extension, evaluated concurrently by the executor
  importance_samples: 5         # M best rollouts kept (thesis: importance sampler of capacity M)
  sigma_decay: 0.95             # ASSUMPTION: exploration shrinks per iteration (Kober & Peters anneal it)
  # ... counted only after a rollout that entered the sampler with at least this share of sum R~
  # (ASSUMPTION: 1 %: a fall kept at weight e^-beta cannot move w, so its tiny |dw| says nothing)
  converged_min_weight: 0.01
  converged_tol: 1.0e-4         # stop when |w_{k+1} - w_k| / |w_k| is below this (measured: 1e-3 is met by one sigma-2 update, after 7 rollouts)
  # R~ >= 0 in the update (PoWER needs positive returns), see power.py:
  # exp_normalised: R~_i = exp(beta (R_i - R_max) / (R_max - R_min)) over the importance sampler
  # (Kober & Peters 2011's exponential transformation; normalised form and beta = h = 10 as PI²,
  # Theodorou et al. 2010 / Stulp & Sigaud 2012). offset: R~ = max(0, R + reward_offset), issue 10's
  # form (measured: weighed all walking rollouts alike; the primitive got worse, 332.9 -> 256.9)
  return_transform: exp_normalised
  beta: 10.0
  reward_offset: 10000.0        # only for return_transform: offset (one fall's penalty)
  # ASSUMPTION: the unexplored primitive's rollout (phi = 0, the "before" evaluation) enters the
  # sampler first, so the update leaves the demonstration only for explorations that did better
  sampler_start_rollout: true
  # played before the explored primitive in every rollout, as in the thesis's scenario (its rewards
  # count from the explored primitive's start). ASSUMPTION: with the DS6 motors the sideward
  # primitive walks alone but falls after the straight one (measured), so it is learned in context
  context_primitives: [straight]
  k_sideward: 1000.0            # R_sideward = k * d_sideward [1/m] (ASSUMPTION: thesis gives no k)
  k_x_offset: 1000.0            # R_x_offset = -k |x_f - x_0| beyond 0.01 m
  k_y_offset: 0.0               # sideward walking: y is the goal direction, its offset is the distance (see power.py)
  dead_band_m: 0.01             # (thesis)
  # R_joint: beyond the NAO's ranges by more than this. ASSUMPTION: the unexplored sideward primitive
  # regenerates 0.33 deg past RAnkleRoll's limit, where its mapped demonstration was clipped (measured)
  joint_limit_tolerance_rad: 0.01
  duration_s: null              # rollout length: null = the played primitives + 1 s
  seed: 10
  workers: serial               # executor spec: serial | local:N | ray
