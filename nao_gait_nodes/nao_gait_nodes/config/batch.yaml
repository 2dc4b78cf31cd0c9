# Batch walking pipeline (batch.py): planner 20 ms, state manager 5 ms, stabilizer + physics 0.5 ms.
planner_dt_s: 0.02
state_manager_dt_s: 0.005
keyframe: standing
gait: zmp_preview
gait_config: {}
stabilizer: {}               # overrides for config/stabilizer.yaml (on top of its per_gait settings)
state_manager: {}
heading_hold: {}             # overrides for config/heading_hold.yaml (heading and line hold of the 20 ms tier)
sim: {}
log_every_n: 10              # log one sample every n physics steps (10 = 5 ms)
stop_on_fall: true
# scenario defaults (a scenario dict overrides these)
scenario:
  command: [0.0, 0.0, 0.0]   # vx [m/s], vy [m/s], wz [rad/s]
  command_at_s: 0.0          # time at which the command is given (standing before)
  duration_s: 5.0
  push: null                 # {t_s, body, force_N: [fx, fy, fz], duration_s}
  command_changes: null      # live command changes, rows [t_s, vx, vy, wz] (as /cmd_vel), after `command`
