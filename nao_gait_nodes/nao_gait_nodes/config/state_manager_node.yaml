# Defaults of the state manager node (every key is a ROS parameter of the same name).
# A ROS 2 parameter file: `ros2 run nao_gait_nodes state_manager --ros-args --params-file FILE` (a copy with
# changed values; installed as share/nao_gait_nodes/config/state_manager_node.yaml). `/**` applies it to the node
# whatever its name or namespace. The node reads its defaults from this file, too.
/**:
  ros__parameters:
    physics_dt_s: 0.0005        # the bridge's physics step [s]: stamps are converted to steps of it
    dt_s: 0.005                 # this tier's period (Honda paper: 5 ms)
    planner_dt_s: 0.020         # the planner's period (Honda paper: 20 ms)
    state_manager_config: ""    # YAML file overriding nao_gait_nodes/config/state_manager.yaml
    tick_topic: /stabilizer/state   # the 0.5 ms tier's 5 ms report that starts each cycle
    lockstep: true              # at a planner boundary, wait for the plan answering that sample
    # Lost or rejected plans (issue 12). Lockstep: a planner-boundary tick waits at most
    # plan_timeout_s wall seconds for its plan (assumption: half the bridge's lockstep_timeout_s, far
    # above a plan's compute time), then goes on interpolating the last good plan (counted as
    # plans_lost); after plans_lost_max such ticks in a row the planner counts as dead and the state
    # manager stops answering, so the bridge ends the run with its documented exit code (4).
    # Realtime: no new plan for planner_lost_s of sim time (the shortest plan horizon, zmp_preview's
    # plan_horizon_s = 0.2 s, less a margin: until then the last plan still covers the time; 0.06 s
    # toggled on a loaded machine while the planner was alive) ->
    # the state manager stops answering (event planner_lost) and the bridge's 0.5 ms tier brings the
    # robot to a safe stand; a new plan resumes the references.
    plan_timeout_s: 5.0
    plans_lost_max: 3
    planner_lost_s: 0.15
