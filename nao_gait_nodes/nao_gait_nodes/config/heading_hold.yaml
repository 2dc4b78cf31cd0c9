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
