# The tiny field with flat rocks the rover cannot climb: 0.20-0.22 m tall,
# at the ground segmentation's 0.2 m threshold, so the lidar map calls most of
# each one ground and the coverage path runs into them. The rover has to find
# out by driving: stall, back off, mark the place, replan round it.
name: low_rocks
seed: 7
environment: green_grass

boundary:
  size_x_m: 16.0
  size_y_m: 16.0

terrain:
  cell_size_m: 0.5
  margin_m: 20.0
  hill_amplitude_m: 0.2
  hill_wavelength_m: 25.0
  roughness_amplitude_m: 0.02
  max_drivable_slope_deg: 12.0

ground:
  patch_size_m: 6.0
  secondary_fraction: 0.15

obstacles:
  rocks:
    - {count: 5, placement: interior, min_gap_m: 2.5, radius_m: [0.5, 0.6], height_m: [0.2, 0.21]}
  shrubs:  {count: 3, placement: perimeter, band_m: [-3.0, 0.5], min_gap_m: 0.5}

samples:
  count: 1
  classes: [ball]
  min_separation_m: 6.0
  obstacle_clearance_m: 1.5
  boundary_margin_m: 2.0
  start_clearance_m: 4.0

confusers: {flowers: 0, glare: 0, dry_grass: 0, sand: 0}

start: {clear_radius_m: 4.0}
sun: {azimuth_deg: 150.0, elevation_deg: 50.0}
