# Limits of what every subscriber of the graph accepts (nao_sim_bridge/validation.py).
# A message outside them is rejected: counted on /diagnostics, reported as a rejected_command
# event, and not used. Every value is an assumption of this project unless a source is named.
#
# Stamps: in lockstep every answer carries exactly the stamp of the cycle it answers; in realtime
# a tier answers a cycle that is a few cycles old. 0.25 s = 50 cycles of 5 ms (assumption: longer
# than any lag seen in a realtime run on 2 shared cores, far shorter than a "far future" stamp).
stamp_window_s: 0.25
# Realtime tiers only: this many consecutive stamps beyond the window, each within the window after
# the one before, mean the robot's time moved on while the tier stalled: it takes them as the
# current time (else a stall longer than the window would make the tier reject everything for
# ever). Lockstep tiers never resync. Assumption: 3 = 15 ms of the 5 ms ticks.
realtime_resync_after: 3
# A plan's samples must lie within this much of its stamp (the gaits' horizons are 0.2-1 s:
# config/zmp_preview.yaml plan_horizon_s, lipm3d/walk2014 horizon_s; 5 s leaves room).
trajectory_horizon_max_s: 5.0
# Points of one trajectory message (a 1 s horizon at 5 ms is 200 points; assumption: 5x that).
trajectory_points_max: 1000
# Positions in the world frame (its origin is the start stance; assumption: no run of this
# project walks 100 m) and any linear/angular velocity value [m/s, rad/s] carried by a trajectory
# (the NAO walks below 0.3 m/s; the scalars the codec carries in velocity slots are sample
# times, below 1e6 s = 11 days of sim time).
position_abs_max_m: 100.0
velocity_abs_max: 1000000.0
# The stabilizer's virtual CoM acceleration [m/s^2] (it is tau_virt/(m z0); g-scale values are
# normal, 100 g is not).
acceleration_abs_max: 1000.0
# Sensor streams (the gait node's inputs): joint values [rad, rad/s, N m], IMU.
joint_value_abs_max: 1000.0
quaternion_norm_tol: 0.001
gyro_abs_max_radps: 100.0          # assumption: 16 turns/s; NAO's gyro range is far smaller
accel_abs_max_mps2: 1000.0         # assumption: 100 g
fsr_cell_max_N: 25.0               # NAO_FACTS §4: each cell saturates at 25 N (sim.py, fsr_max_N)
# /cmd_vel: the NAO walks below 0.3 m/s (NAO_FACTS); the gaits clamp further. 1 m/s and 3 rad/s
# are assumptions well above anything a gait executes.
cmd_vel_linear_abs_max_mps: 1.0
cmd_vel_angular_abs_max_radps: 3.0
# /push (and the scripted push): |F| and |F| * duration. The scenario pushes are 3-10 N for
# 0.1 s (0.3-1 N s); 100 N / 20 N s (which gives the 5.36 kg robot 3.7 m/s) is an assumption far
# above a recoverable push, kept finite because 1e7 N made MuJoCo report an unstable QACC.
push_force_max_N: 100.0
push_impulse_max_Ns: 20.0
# rejected_command events: the first per (topic, reason) at once, then at most one per this many
# seconds (sim time in the bridge, wall time in the tiers), with the count suppressed meanwhile;
# /diagnostics counts every message.
rejected_event_period_s: 1.0
