# The full grid of `slung study plants`, for a cluster (--scheduler): every combination of the
# axes, 3 x 3 x 3 = 27 plants; each flown nominally, with a 10 ms feedback delay and in gusts.
axes:
  cable_length: [0.5, 1.0, 2.0]     # L [m]
  mass_ratio: [0.1, 0.25, 0.5]      # payload mass / drone mass
  damping_scale: [0.25, 1.0, 4.0]   # cable damping b, times the scenario's
