# Forager rover configuration for the real devices: the Debian package
# installs this file as /etc/forager/rover.yaml, which forager.service runs
# with `forager run --hal linux`. The keys are config/rover.yaml's (the desk
# and sim configuration); only the backend and the device names differ.
# Every parameter, SI units in the names. Loading rejects unknown keys, wrong
# types and out-of-range values with the file, line and key;
# `forager run --set key=value` overrides one value. `forager check-hardware`
# lists the devices this machine has and which of these it finds.

hal:
  backend: linux               # sim (virtual world, desk) | linux (rover, bench)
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
  # device: /dev/videoN (V4L2, a UVC camera: each registers a capture node and a
  # metadata node, hence the even numbers) or an Aravis id ("PointGrey-12345678",
  # as `forager check-hardware` lists them); every camera needs its own device.
  camera_0:
    name: front
    device: /dev/video0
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
    device: /dev/video2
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
    device: /dev/video4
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
  max_lateral_accel_m_s2: 0.6  # bends are driven no faster than sqrt(this / curvature)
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
  min_registration_correspondences: 20  # fewer: the odometry's pose stands (see rover.yaml)
  loop_search_radius_m: 0.0    # loop edges searched this far round the pose (see rover.yaml)
  loop_search_min_correspondences: 50
  learn_odometry_scale: true   # the wheels' slip learnt from registrations, taken out
  wheel_slip_check: true       # the wheels' motion checked by scan-to-scan lidar odometry
  slip_min_judged_motion_m: 0.2  # ... judged once either motion reaches this
  slip_reference_spacing_m: 0.6  # ... against a reference scan renewed after this lidar motion

perception:                    # detection cascade, the paper's section 3
  enabled: true
  models_dir: /usr/share/forager/models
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
