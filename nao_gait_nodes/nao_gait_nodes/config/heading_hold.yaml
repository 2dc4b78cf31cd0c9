# Heading hold of the 20 ms tier (tiers.PlannerTier, heading_hold.py): the walk keeps the heading
# the command implies. psi_ref integrates the commanded turn rate from the start heading; the gait
# gets wz + k_psi * wrap(psi_ref - psi_imu), psi_imu = torso yaw from the IMU (RobotState.torso_rpy).
# Not in the thesis (its gaits walk open loop in heading); NAO walks (B-Human, rUNSWift) close it on
# odometry the same way. Assumed gain: corrects a heading error with a time constant of 1 / k_psi.
enabled: true
k_psi_per_s: 1.0             # ASSUMPTION: 1 s time constant, slower than a step pair (0.4-0.6 s) so the
                             # per-step yaw wobble of the torso (about ±1 deg) is not chased
max_correction_radps: 0.3    # bound of the correction turn rate (a third of max_wz 1.0 rad/s)
filter_tau_s: 0.3            # ASSUMPTION: low-pass of the IMU yaw (about one step) before the error is taken
# Line hold (heading_hold.LineHold, same 20 ms tier): the walk keeps the straight line the command
# implies. The robot's own position estimate is leg odometry (heading_hold.LegOdometry): the support
# sole (the foot with more FSR load) is taken as fixed on the ground, the torso is placed from it by
# leg FK (kinematics.LegKinematics) rotated by the IMU roll/pitch/yaw; at a support switch the new
# support sole is anchored where FK puts it. The tracked point is the midpoint of the two soles
# (it does not sway with the CoM). Its offset e_perp from the line (start point, commanded direction)
# is fed back as a velocity -k_line * e_perp perpendicular to the line, added to the command.
# Not in the thesis (its gaits walk open loop); ASSUMED gains, see each line.
line_hold:
  enabled: true
  k_line_per_s: 0.5            # ASSUMPTION: 2 s time constant (several step pairs), so step-to-step
                               # foot placement noise is not chased
  max_correction_mps: 0.03     # ASSUMPTION: bound of the added perpendicular velocity (about 1/3 of
                               # the thesis's slowest sideward speed, 7.3 cm/s)
  filter_tau_s: 0.2            # ASSUMPTION: low-pass of the odometry midpoint (one step, T = 0.2 s)
  per_gait: {}                 # overrides per gait (tiers.PlannerTier passes the gait's name), e.g.
                               # walk2014: {enabled: false}. None now. Walk2014 (issue 8d, after its
                               # rewrite, base_foot_lift_m 0.015; batch, 20 s sideward): hold on 0.12 cm/m
                               # at 5 cm/s, 0.51 at 10.43 (off: 1.75 / 0.20); the 8 s start/turn/stop
                               # schedule of tests/test_start_stop_steer.py passes only with it on (first
                               # 4 s forward 1.35 cm/m; off 5.76, limit 3.5). zmp_preview needs k 0.5
                               # (3.17 cm/m sideward at 0.25).
  min_support_force_n: 5.0     # ASSUMPTION: below this total FSR load neither foot is support
                               # (flight / lifted): the odometry keeps its anchor
