# The reduced grid of `slung study plants` (the one docs/study-plants holds): the scenario's own
# plant (cable 1 m, payload/drone 0.175/1.1 = 0.159, damping as given) and one axis at a time
# moved to an end of the full grid's range.
plants:
  - {cable_length: 1.0, mass_ratio: 0.159, damping_scale: 1.0}
  - {cable_length: 0.5, mass_ratio: 0.159, damping_scale: 1.0}
  - {cable_length: 2.0, mass_ratio: 0.159, damping_scale: 1.0}
  - {cable_length: 1.0, mass_ratio: 0.4, damping_scale: 1.0}
  - {cable_length: 1.0, mass_ratio: 0.159, damping_scale: 4.0}
