# The thesis's two 5 x 5 friction tables (seed 000, "Simulation data of friction coefficient"):
# walking distance in 10 s and elapse time of "a simple gait" for mu_s, mu_k in {1, 10, 100, 1000, 10000}.
mu_values: [1.0, 10.0, 100.0, 1000.0, 10000.0]
duration_s: 10.0            # thesis: "walking distance in 10 s"
# ASSUMPTION: the thesis does not say which gait its "simple gait" is. Its distance at mu = 1000 is
# 1.331 m in 10 s (13.3 cm/s); 3D-LIPM is our cheapest gait that walks 10 s from t = 0 at 0.15 m/s.
gait: lipm3d
command: [0.15, 0.0, 0.0]   # vx [m/s], vy [m/s], wz [rad/s], given at t = 0
# thesis values, rows mu_s, columns mu_k (same order as mu_values)
thesis_distance_m:
  - [0.250, 0.465, 0.522, 0.530, 0.530]
  - [0.448, 0.975, 1.088, 1.090, 1.090]
  - [0.468, 1.297, 1.299, 1.299, 1.299]
  - [0.473, 1.326, 1.330, 1.331, 1.331]
  - [0.394, 1.330, 1.330, 1.331, 1.331]
thesis_elapse_s:
  - [23.39, 24.80, 26.59, 35.36, 51.10]
  - [24.20, 23.31, 26.19, 27.73, 30.67]
  - [24.76, 25.59, 25.03, 26.14, 27.55]
  - [26.60, 27.01, 26.28, 26.98, 28.15]
  - [29.93, 29.09, 27.77, 28.94, 29.27]
