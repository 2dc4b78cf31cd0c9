# Defaults of the mode planner node (every key is a ROS parameter): the gait node's keys
# (nao_gait_nodes config/gait_node.yaml) with the gait fixed to this package's planner.
# A ROS 2 parameter file: `ros2 run mode_planner_node mode_planner --ros-args --params-file FILE`.
/**:
  ros__parameters:
    gait: mode_planner          # the GaitGenerator this node runs (the registry's mode_planner)
    gait_config: ""             # YAML file overriding config/mode_planner.yaml (e.g. parallel: false)
    physics_dt_s: 0.0005        # the bridge's physics step [s]
    keyframe: standing          # the bridge's start keyframe: its sole poses define the world frame
    command: [0.0, 0.0, 0.0]    # scripted walk command vx [m/s], vy [m/s], wz [rad/s] (wz not planned; 0 = stepping on the spot)
    command_at_s: 0.0           # sim time at which the scripted command is given
    publish_markers: true       # the plan on /gait/markers (MarkerArray) for RViz / Foxglove
    lockstep: true              # wait for the state manager's prediction for each planner start
    prediction_timeout_s: 5.0   # lockstep: wait at most this many wall seconds for the state manager's prediction,
                                # then plan without it (counted as predictions_lost; as nao_gait_nodes gait_node.yaml)
