# Defaults of the gait node, the 20 ms planner tier (every key is a ROS parameter).
# A ROS 2 parameter file: `ros2 run nao_gait_nodes gait_node --ros-args --params-file FILE` (a copy with
# changed values; installed as share/nao_gait_nodes/config/gait_node.yaml). `/**` applies it to the node
# whatever its name or namespace. The node reads its defaults from this file, too.
/**:
  ros__parameters:
    gait: zmp_preview           # one of nao_gait_nodes.gaits.GAITS: zmp_preview | lipm3d | walk2014 | dmp
    gait_config: ""             # YAML file overriding the gait's config/<gait>.yaml
    physics_dt_s: 0.0005        # the bridge's physics step [s]
    keyframe: standing          # the bridge's start keyframe: its sole poses define the world frame
    command: [0.0, 0.0, 0.0]    # scripted walk command vx [m/s], vy [m/s], wz [rad/s]
    command_at_s: 0.0           # sim time at which the scripted command is given
    publish_markers: true       # the plan on /gait/markers (MarkerArray: footsteps, ZMP, CoM, DCM) for RViz / Foxglove
    lockstep: true              # wait for the state manager's prediction for each planner start
    # Lockstep: a planner start waits at most this many wall seconds for the state manager's
    # prediction, then plans without it (counted as predictions_lost; an assumption: half the
    # bridge's lockstep_timeout_s).
    prediction_timeout_s: 5.0
