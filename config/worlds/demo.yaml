# Demo world: a small (26 m x 26 m) green-grass field, so a whole mission (explore, find the
# three samples, return home) finishes in under three minutes of wall time.
# Generated from the seed (`forager run --seed N` overrides it); every seed
# gives a valid world. Frame: x east, y north, z up, origin at the south-west
# corner of the boundary. Keys and defaults: hal/sim/world/world_config.hpp.
name: demo
seed: 1
environment: green_grass        # green_grass | sand | patchy_brown_grass (paper Fig. 11)

boundary:                       # governing boundary polygon
  size_x_m: 26.0
  size_y_m: 26.0

terrain:
  cell_size_m: 0.5
  margin_m: 20.0                # terrain modelled this far outside the boundary
  hill_amplitude_m: 0.4
  hill_wavelength_m: 25.0
  roughness_amplitude_m: 0.02
  max_drivable_slope_deg: 12.0

ground:
  patch_size_m: 6.0
  secondary_fraction: 0.15      # brown-grass and sand patches

obstacles:
  trees:   {count: 2, placement: interior, min_gap_m: 3.0}
  shrubs:  {count: 5, placement: perimeter, band_m: [-3.0, 0.5], min_gap_m: 0.5}
  rocks:   {count: 2, placement: interior, min_gap_m: 3.0}
  buildings:
    count: 1
    placement: outside
    band_m: [-12.0, -6.0]
    length_m: [8.0, 12.0]
    width_m: [5.0, 8.0]
    height_m: [3.0, 5.0]

samples:
  count: 3
  classes: [hook, ball, tube]
  min_separation_m: 6.0
  obstacle_clearance_m: 1.5
  boundary_margin_m: 2.0
  start_clearance_m: 6.0

confusers: {flowers: 10, glare: 2, dry_grass: 2, sand: 1}   # the density of a 40 m field with 20 flowers

start: {clear_radius_m: 4.0}    # automatic: near the south-west corner, facing the middle
sun: {azimuth_deg: 150.0, elevation_deg: 50.0}
