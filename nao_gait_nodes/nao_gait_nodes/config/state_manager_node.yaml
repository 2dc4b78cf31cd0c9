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
