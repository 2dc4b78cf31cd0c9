# Footstep planner (footsteps.py), shared by the three gaits.
# Step timing: one step = double support (ZMP moves to the new support foot) then single support
# (the other foot swings). step_duration_s is the full step T; T_ds = double_support_ratio * T.
step_duration_s: 0.3           # T [s]. Tuned on the MuJoCo NAO (position servos, URDF torque limits):
                               # 0.25 s falls within 2-5 s forward, 0.3 s walks 20 s at 0.1 m/s.
                               # The thesis measures the CoM swing at 0.2 s (DESIGN §7): pass it explicitly.
double_support_ratio: 0.2      # T_ds / T [-]
start_delay_s: 0.3             # standing time after reset before the first step [s]
foot_spacing_y_m: 0.10         # lateral distance between the sole centres when standing [m] (= 2 * HipOffsetY)
swing_height_m: 0.02           # swing-foot apex above the ground [m] (NAO walks lift 1-2 cm; 1.5 cm scuffs
                               # the toe when the torso pitches, 2.5 cm fell at 19.8 s in the 20 s forward run)
# Horizontal swing-foot blend (x, y, yaw over single support): quintic (minimum jerk, peak speed
# 1.875 x the mean) or smooth_trapezoid (peak 1/(1 - swing_ramp_fraction) x the mean, the speed
# rising and falling as (1 - cos); footsteps.smooth_trapezoid01). Measured (issue 8, i8a; batch,
# 20 s, command 0.2573 m/s at t = 0, DS6 servos): quintic falls at 4.01 s -- the swing hip pitch and
# knee reach the no-load speed w_0, where the DC motor line leaves them no torque, the swing foot
# lags and lands short and tilted -- smooth_trapezoid walks 20 s at 25.27 cm/s.
swing_profile: smooth_trapezoid
# ASSUMPTION (no source gives one): 0.25 = a quarter of single support to speed up, a quarter to
# slow down (peak 1.33 x the mean). Measured at 0.2573 m/s: 0.2 walks 24.19, 0.25 25.27, 0.3 25.26 cm/s.
swing_ramp_fraction: 0.25
# Command limits (clamped, per second) and per-step limits.
max_vx_mps: 0.30               # Walk2014 max 0.3 m/s (DESIGN §8)
max_vy_mps: 0.15
max_wz_radps: 1.0
max_step_x_m: 0.08             # |swing-foot advance of the walking frame per step| [m]
max_step_y_m: 0.05             # lateral opening per step [m]
max_step_yaw_rad: 0.35
# Acceleration limits: the change of the per-step frame displacement between two steps.
max_step_change_x_m: 0.02
max_step_change_y_m: 0.02
max_step_change_yaw_rad: 0.1
# ZMP reference inside the support foot: offset from the sole origin (under the ankle),
# x forward, y towards the robot's centre line (positive = inwards) [m].
zmp_offset_x_m: 0.02           # ~ the sole centre (toe 0.100, heel -0.055) and the standing CoM (x 0.023)
zmp_offset_in_m: 0.0
