"""Walking learned from 3D points (thesis seed 000, second half; DESIGN.md §10). ROS-free.

The pipeline, one module per step (parameters: ``config/learning.yaml``):

* :mod:`.skeleton` — demonstrations: a human-proportioned skeleton driven by known joint-angle
  curves (straight walking, sideward walking, a kick), Kinect-like noise / jitter / dropped
  frames at 30 Hz, written to and read from CSV; a BVH of the same motion.
* :mod:`.bvh` — BVH motion capture read (and written) with the maintained ``bvhio`` library.
* :mod:`.mapping` — 3D points -> NAO leg joint angles by dot products of direction vectors
  (thesis slide "Mapping from 3D points to joint angles"), filtered, resampled, clipped to limits.
* :mod:`.dmp` — Dynamic Movement Primitives as the thesis writes them (canonical system,
  transformation system, LWR weights, Algorithm 2 regeneration, temporal scaling bounds,
  Algorithm 3 concatenation).
* :mod:`.gait` — the ``dmp`` gait: the primitives played on the robot through the common plan,
  balanced by the stabilizer and Walk2014's gyro feedback ("Model: Walk2014").
* :mod:`.power` — PoWER (Kober & Peters 2009) with the thesis's reward functions; ``learn`` CLI.
"""
