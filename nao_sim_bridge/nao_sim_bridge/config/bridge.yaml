# Defaults of the bridge node (every key is a ROS parameter of the same name).
# Periods follow the Honda paper (§II): stabilizer 0.5 ms, state manager 5 ms,
# planner 20 ms. Each must be a whole multiple of the physics step.
# A ROS 2 parameter file: `ros2 run nao_sim_bridge bridge --ros-args --params-file FILE` (a copy with
# changed values; installed as share/nao_sim_bridge/config/bridge.yaml). `/**` applies it to the node
# whatever its name or namespace. The node reads its defaults from this file, too.
/**:
  ros__parameters:
    physics_dt_s: 0.0005          # MuJoCo timestep [s] (overrides the sim config)
    period_fast_s: 0.0005         # sensor streams without suffix, /clock, controller targets
    period_mid_s: 0.005           # *_5ms copies, ground truth
    period_slow_s: 0.020          # *_20ms copies
    diagnostics_period_s: 1.0     # wall-clock period of /diagnostics
    mode: realtime                # realtime | lockstep
    real_time_factor: 1.0         # realtime mode: sim seconds per wall second; may change at runtime
    lockstep_wait_topic: ""       # lockstep: topic whose message stamped with the current 5 ms
                                  # cycle releases the next cycle ("" = free-running, no one waited for)
    lockstep_timeout_s: 10.0      # lockstep: wall seconds to wait for the tier before counting a miss
    lockstep_max_timeouts: 3      # lockstep: stop (exit 4) after this many cycles in a row without answer
    lockstep_resend_s: 0.5        # lockstep: send the waiting sample again after this many wall seconds
                                  # (a sample lost while late subscribers are discovered)
    tier_loss_timeout_s: 0.03     # realtime: no valid /gait/reference for this much sim time (6 cycles of
                                  # 5 ms; an assumption) -> the 0.5 ms tier brings the robot to a safe
                                  # stand and says so on /events (tier_lost); 0 = off. Lockstep: a dead
                                  # tier ends the run instead (exit 4, lockstep_max_timeouts)
    on_sim_unstable: stop         # MuJoCo reports instability (bad QACC, full contact buffer): stop
                                  # (exit 6) | reset (to `keyframe`; the tiers follow the reset event)
    validation_config: ""         # YAML overriding nao_sim_bridge/config/validation.yaml (input limits)
    controller: hold              # hold | MODULE:CLASS implementing nao_sim_bridge.controller.Controller
    controller_config: ""         # YAML file passed to the controller's constructor ("" = its defaults)
    controller_gait: ""           # if set, passed to the controller as config key `gait` (the stabilizer
                                  # then applies that gait's per_gait settings, as the batch runner does)
    keyframe: standing            # keyframe at start (and at /sim/reset unless reset_keyframe is set)
    reset_keyframe: ""            # keyframe of /sim/reset: standing | crouching ("" = keyframe); may change at runtime
    step_n: 1                     # physics steps of one /sim/step call (while paused); may change at runtime
    duration_s: 0.0               # stop after this much sim time (0 = run until shut down)
    push_duration_s: 0.1          # duration of a push from /push [s] (impulse = force x duration)
    push_at_s: -1.0               # scripted push at this sim time [s], applied at that exact physics
                                  # step so scenario runs are deterministic (-1 = none)
    push_body: torso              # body of the scripted push
    push_force_N: [0.0, 0.0, 0.0] # force of the scripted push [N], for push_duration_s
    push_point_m: ""              # where the scripted push acts: "x,y,z" in push_body's frame [m] ("" = its CoM)
    publish_tf: true              # publish /tf every 20 ms where tf2_msgs is installed (else the recorder derives it)
    publish_fast_streams: true    # publish the 0.5 ms copies (false: only 5 ms / 20 ms and /clock)
    fast_streams_reliable: true   # the 0.5 ms streams (unsuffixed sensor copies, /controller/joint_targets,
                                  # /clock) as the contract has them, reliable; false = best-effort (a
                                  # reliable reader then does not match; the recorder adapts to the offer).
                                  # Measured (README Speed, part Q): a third less bridge CPU, but the
                                  # recorder lost 0.04-9.7 % of those samples in the realtime graph
    clock_every_step: true        # /clock at every physics step (0.5 ms); false = only at the 5 ms cycles
                                  # (no node of the graph reads /clock; bags then hold 10x fewer /clock)
    clamp_out_of_range: true      # joint targets outside the range: clamp (true) or reject (false)
    start_when_subscribed: ""     # comma-separated topics that must have a subscriber before the first
                                  # sample is published (e.g. a recorder's), "" = start at once
    sim_config: ""                # YAML file overriding nao_sim_bridge/config/sim.yaml
