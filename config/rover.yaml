# Forager rover configuration. Every parameter, SI units in the names.
# Loading rejects unknown keys, wrong types and out-of-range values with the
# file, line and key; `forager run --set key=value` overrides one value.

hal:
  backend: sim                 # sim (virtual world, desk) | linux (rover, bench)
  realtime_priorities: true    # linux: SCHED_FIFO per rate group where permitted
  lock_memory: true            # linux: mlockall where permitted

logging:
  level: info                  # debug | info | warning | error | off

lidar:                         # Velodyne HDL-32E
  expected_model: HDL-32E
  data_port: 2368
  position_port: 8308
  bind_address: 0.0.0.0
  sensor_address: ""           # empty: accept packets from any sender
  receive_buffer_bytes: 4194304
  rotation_rate_hz: 10.0
  scan_cut_azimuth_deg: 0.0
  timeout_s: 0.5
  mount: {x_m: 0.0, y_m: 0.0, z_m: 1.0, roll_rad: 0.0, pitch_rad: 0.0, yaw_rad: 0.0}

imu:                           # Microstrain 3DM-GX3-25 (or 3DM-GX1)
  device: /dev/ttyUSB0
  baud_rate: 115200
  protocol: auto               # auto (probe) | gx3-25 | gx1
  rate_hz: 100.0
  timeout_s: 0.1
  mount: {x_m: 0.0, y_m: 0.0, z_m: 0.5, roll_rad: 0.0, pitch_rad: 0.0, yaw_rad: 0.0}

motors:                        # wheel motor controllers on CAN
  can_interface: can0
  protocol: odrive
  odrive_firmware: auto        # auto | 0.5 | 0.6
  node_ids: [0, 1, 2, 3]       # left wheels first, then right
  gear_ratio: 20.0
  wheel_radius_m: 0.2
  track_width_m: 0.8
  command_timeout_s: 0.1
  heartbeat_timeout_s: 0.2

cameras:                       # three sample-detection cameras
  camera_0:
    name: front
    device: "sim:front"
    width_px: 640
    height_px: 480
    pixel_format: BayerRG8
    frame_rate_hz: 15.0
    exposure_s: 0.004
    gain_db: 0.0
    focal_length_px: 600.0
    principal_x_px: 320.0
    principal_y_px: 240.0
    mount: {x_m: 0.3, y_m: 0.0, z_m: 0.9, roll_rad: 0.0, pitch_rad: 0.6, yaw_rad: 0.0}
  camera_1:
    name: left
    device: "sim:left"
    width_px: 640
    height_px: 480
    pixel_format: BayerRG8
    frame_rate_hz: 15.0
    exposure_s: 0.004
    gain_db: 0.0
    focal_length_px: 600.0
    principal_x_px: 320.0
    principal_y_px: 240.0
    mount: {x_m: 0.3, y_m: 0.0, z_m: 0.9, roll_rad: 0.0, pitch_rad: 0.6, yaw_rad: 0.785398163397}
  camera_2:
    name: right
    device: "sim:right"
    width_px: 640
    height_px: 480
    pixel_format: BayerRG8
    frame_rate_hz: 15.0
    exposure_s: 0.004
    gain_db: 0.0
    focal_length_px: 600.0
    principal_x_px: 320.0
    principal_y_px: 240.0
    mount: {x_m: 0.3, y_m: 0.0, z_m: 0.9, roll_rad: 0.0, pitch_rad: 0.6, yaw_rad: -0.785398163397}

mission:
  time_budget_s: 7200.0        # the challenge: 2 hours
  sim_duration_s: 7200.0       # a sim run ends after this much simulated time at the latest
  max_speed_mps: 2.0           # the challenge's limit
  cruise_speed_mps: 1.0        # the paper's driving speed
  # Bends are driven no faster than sqrt(this / curvature). 1.2 on the whole nsrrc mission
  # (no cameras, seed 1): 3.4 % more path, 1.4 points less coverage (README, Status).
  max_lateral_accel_m_s2: 0.6
  adaptive_cruise: true        # faster (up to max_speed_mps) when the coverage path would not fit the budget
  expected_samples: 10         # go home once this many are collected
  confirm_sightings: 3         # sightings of one place (any camera, any frame) before an approach
  confirm_radius_m: 1.0        # sightings this close to each other are one place
  confirm_window_s: 3.0        # a place is forgotten when not seen again for this long
  run_dir: runs/latest

slam:                          # SPC-SLAM, the paper's section 2.8 values
  cell_size_m: 0.5
  epsilon_n: 0.3               # map uncertainty threshold, eq. 6
  epsilon_o: 0.6               # eq. 7 threshold; the paper says 0.1, which rejects every correct
                               # registration of ours (they score 0.28-0.55; see estimation/slam/scores.hpp)
  delta_min_m: 10.0            # no keyframe within this of another
  delta_max_m: 20.0            # keyframe forced after this much travel
  k_nearest: 3                 # edges to the K nearest keyframes
  vehicle_height_m: 1.0        # obstacles higher above the ground are overhangs
  map_rebuild_keyframes_per_revolution: 20  # after an optimisation (0: all at once)
  # A large correction waits for this many agreeing registrations. Off: at a stall the
  # spinning wheels move the prior on every revolution, so no two registrations imply the same
  # correction and none is taken (nsrrc, 3667-3730 s: the pose ran 57 m from the held rover).
  confirm_revolutions: 0
  confirm_tolerance_m: 0.15    # ... agreeing this closely at the rover
  # A registration on fewer correspondences keeps the odometry's pose. CC-ICP's own 20: on
  # nsrrc's open ground 35 and 50 left the odometry alone too long (ATE mean 3.3 and 11.6 m
  # against 2.2 m; SpcSlamParams::min_registration_correspondences).
  min_registration_correspondences: 20
  # Loop edges searched from a grid of starts this far round the tracked pose, so that a pose
  # metres off still closes its loop (0: the paper's K-nearest edges alone; see
  # KeyframeParams::loop_search_radius_m), on at least this many correspondences. Off: on the
  # whole nsrrc mission 6 m ended 30.4 m from home against 0.51 m without (README, Status).
  loop_search_radius_m: 0.0
  loop_search_min_correspondences: 50
  learn_odometry_scale: true   # the wheels' slip learnt from registrations, taken out
  # The wheels' motion checked by scan-to-scan lidar odometry, judged once either motion
  # reaches slip_min_judged_motion_m, against a reference scan renewed after
  # slip_reference_spacing_m of lidar motion. The whole nsrrc mission (no cameras, seed 1):
  # without the check home 38.2 m off, with 1.0 / 1.5 m 12.0 m, with these 0.51 m (one start;
  # 5.25 m with ScanOdometryParams::max_start_disagreement_m, ATE mean 1.14 against 1.51 m).
  wheel_slip_check: true
  slip_min_judged_motion_m: 0.2
  slip_reference_spacing_m: 0.6

perception:                    # detection cascade, the paper's section 3
  enabled: true
  models_dir: config/models
  # Presence detection (the paper's 3.2.1) off: it rejected whole frames with a sample in
  # plain view (nsrrc, seed 1: a wood cube 1-4 m ahead, 70 frames, none passed). Without it
  # every frame is localized and classified, about 1 ms more (README, Status).
  presence_detection: false
  # Three sightings this probable start an approach. 0.9, not 0.7: yellow flowers are called
  # "stone" at 0.5-0.9 and the true samples at 0.8-1.0 (README, Status).
  min_probability: 0.9
  max_range_m: 4.5             # farther detections are not trusted (section 5.2: README)
  footprint_overlap: 0.8       # sweep pitch = this x the cameras' ground band width

planning:                      # coverage planning, the paper's section 4
  sweep_pitch_m: 0.0           # 0: from the cameras' footprint (section 5.2)
  robot_radius_m: 0.6          # obstacles grow by this much
  replan_period_s: 10.0        # at most one re-plan per this period
  # Obstacles up to this many pitches across driven round, not decomposed around. Off on
  # the rover: on nsrrc its plans drove round rocks and stall marks so closely that the rover
  # stalled at one place for the rest of the hour (seed 2: 119 stalls, coverage 48 -> 28 %).
  absorb_obstacle_diameter_per_pitch: 0.0

recording:                     # raw streams of forager run, replayed by forager replay
  enabled: true                # forager run --no-record turns it off
  lidar: true                  # Velodyne UDP payloads (velodyne.pcap)
  imu: true                    # IMU serial bytes read and written (imu.bin)
  can: true                    # motor CAN frames received and sent (can.log, candump)
  cameras: true                # camera frames, lossless PNG (camera/)
  camera_decimation: 15        # one frame in n of each camera (1: every frame, 12 MB/s)
  png_compression: 1           # 0 (fastest) .. 9 (smallest)
  flush_period_s: 1.0          # a crash loses at most this much of the recording
  max_bytes: 0                 # byte budget of the whole recording; 0: none

sim:
  world: demo
  seed: 1
