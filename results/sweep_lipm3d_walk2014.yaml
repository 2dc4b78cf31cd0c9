# --config for the 3D-LIPM / Walk2014 sweep of issue 8 part B (results/sweep_lipm3d_walk2014.md): the forward ladder past 0.30 m/s
sweep:
  forward_mps: [0.20, 0.25, 0.30, 0.325, 0.35]
