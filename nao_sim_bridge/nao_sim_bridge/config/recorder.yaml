# Recorder (ros2 bag record) settings. Loaded by nao_sim_bridge.recorder_node.
recorder:
  # A chunk is closed (compressed, handed to the OS) at whichever comes first;
  # after a SIGKILL everything up to the last closed chunk is readable.
  chunk_size_bytes: 1048576      # 1 MiB
  chunk_max_s: 0.5               # s
  compression: zstd              # rosbag2's MCAP default preset compresses chunks with zstd
  # How often the graph is asked for new topics (rosbag2's default polling interval).
  discovery_period_s: 0.1        # s
  # Reader-side history depth: a recorder that falls behind queues this many
  # messages per topic instead of dropping (bursts of 2000 msg/s streams).
  queue_depth: 20000
  # "events" (rclpy.experimental.EventsExecutor) or "single" (SingleThreadedExecutor).
  # Measured (benchmarks/bench_recorder.py, 2 shared cores): events costs about half
  # the CPU per message (40-50 us vs 85-90 us) and dropped fewer samples under load;
  # its log time is the callback's wall clock, single's the DDS receive time.
  # Both run in the recorder's own spin_once loop (this rclpy build's EventsExecutor
  # fires no timers, its spin() ignores SIGINT, and two-argument callbacks crash it).
  executor: events
  # Output folder name when -o is not given: <prefix>_YYYY_MM_DD-HH_MM_SS (as rosbag2).
  output_prefix: rosbag2
  include_hidden_topics: false
  # Write /tf (tf2_msgs/TFMessage) from /joint_states_20ms + /ground_truth/odom by URDF forward
  # kinematics when both are recorded and nobody publishes /tf (no tf2_msgs in the venv).
  derive_tf: true
  # Niceness increment of the thread that compresses and writes chunks: under
  # CPU contention the middleware's receive threads win over compression.
  writer_thread_nice: 10
  # Most messages waiting for the writer thread; more are dropped and counted (reported at the end
  # and in the log). 200000 = 100 s of the 2 kHz streams; at ~1 kB each about 200 MB (assumption:
  # a bound well above any backlog seen in the bench, far below the machine's memory).
  writer_queue_max: 200000
  # How long the writer thread sleeps when its queue is empty.
  writer_idle_wait_s: 0.01       # s
  # Longest wait of one executor spin_once (discovery and --max-duration are
  # checked between the calls).
  spin_poll_s: 0.05              # s
