#pragma once
// Every parameter of the rover, with SI units in the names. The defaults here
// equal config/rover.yaml; a test keeps the two in step (every schema key is
// in the file). Module algorithms get their own config structs from these.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "mission/config/config_schema.hpp"

namespace forager::mission {

struct MountConfig {
    // Sensor pose in the base frame (ROS: x forward, y left, z up).
    double x_m = 0.0, y_m = 0.0, z_m = 0.0;
    double roll_rad = 0.0, pitch_rad = 0.0, yaw_rad = 0.0;
};

struct HalSection {
    std::string backend = "sim";          // sim | linux
    bool realtime_priorities = true;      // linux: SCHED_FIFO per rate group
    bool lock_memory = true;              // linux: mlockall
};

struct LoggingSection {
    std::string level = "info";
};

struct LidarSection {
    std::string expected_model = "HDL-32E";
    int data_port = 2368;
    int position_port = 8308;
    std::string bind_address = "0.0.0.0";
    std::string sensor_address;           // empty: accept any sender
    int receive_buffer_bytes = 4 << 20;
    double rotation_rate_hz = 10.0;
    double scan_cut_azimuth_deg = 0.0;
    double timeout_s = 0.5;               // no packet this long -> lidar fault
    MountConfig mount{0.0, 0.0, 1.0, 0.0, 0.0, 0.0};
};

struct ImuSection {
    std::string device = "/dev/ttyUSB0";
    int baud_rate = 115200;
    std::string protocol = "auto";        // auto | gx3-25 | gx1
    double rate_hz = 100.0;
    double timeout_s = 0.1;
    MountConfig mount{0.0, 0.0, 0.5, 0.0, 0.0, 0.0};
};

struct MotorSection {
    std::string can_interface = "can0";
    std::string protocol = "odrive";      // odrive (CiA 402 to come)
    std::string odrive_firmware = "auto"; // auto | 0.5 | 0.6
    std::vector<int> node_ids{0, 1, 2, 3};// front-left, rear-left, front-right, rear-right
    double gear_ratio = 20.0;             // motor turns per wheel turn
    double wheel_radius_m = 0.2;
    double track_width_m = 0.8;
    double command_timeout_s = 0.1;       // our watchdog: no command -> zero velocity
    double heartbeat_timeout_s = 0.2;
};

struct CameraSection {
    std::string name;
    std::string device;
    int width_px = 640;
    int height_px = 480;
    std::string pixel_format = "BayerRG8";
    double frame_rate_hz = 15.0;
    double exposure_s = 0.004;
    double gain_db = 0.0;
    double focal_length_px = 600.0;
    double principal_x_px = 320.0;
    double principal_y_px = 240.0;
    MountConfig mount{};
};

struct MissionSection {
    double time_budget_s = 7200.0;        // the challenge: 2 hours
    double sim_duration_s = 7200.0;       // how long a sim run lasts when the mission does not end first
    double max_speed_mps = 2.0;
    double cruise_speed_mps = 1.0;
    // Bends are driven no faster than sqrt(a / |curvature|) (PathTrackerParams).
    double max_lateral_accel_m_s2 = 0.6;
    // Raise the cruise speed (up to max_speed_mps) when the rest of the
    // coverage path would not fit the time budget at cruise_speed_mps.
    bool adaptive_cruise = true;
    int expected_samples = 10;            // go home when this many are collected
    int confirm_sightings = 3;            // sightings of one place before it is approached
    double confirm_radius_m = 1.0;        // sightings this close are one place
    double confirm_window_s = 3.0;        // ... and this recent
    std::string run_dir = "runs/latest";
};

// SPC-SLAM (the paper's section 2; defaults are its section 2.8 values).
struct SlamSection {
    double cell_size_m = 0.5;   // global and local map cells
    double epsilon_n = 0.3;     // map uncertainty threshold, eq. 6
    double epsilon_o = 0.6;     // eq. 7 threshold (the paper: 0.1; see estimation/slam/scores.hpp)
    double delta_min_m = 10.0;  // no keyframe within this of another
    double delta_max_m = 20.0;  // a keyframe is forced after this much travel
    int k_nearest = 3;          // edges to the K nearest keyframes
    double vehicle_height_m = 1.0;  // obstacles higher above the ground are overhangs
    // Keyframe scans re-integrated per lidar revolution after an optimisation (0: all at once).
    int map_rebuild_keyframes_per_revolution = 20;
    // A correction larger than odometry error explains is taken only when this many more
    // registrations imply it (0: at once); see SpcSlamParams::confirm_revolutions.
    int confirm_revolutions = 0;  // off: see config/rover.yaml
    double confirm_tolerance_m = 0.15;  // ... agreeing this closely at the rover
    // A registration on fewer correspondences keeps the prior; below CC-ICP's own minimum
    // of 20 it changes nothing (SpcSlamParams::min_registration_correspondences).
    int min_registration_correspondences = 20;
    // Loop edges by a search this far round the tracked pose (0: the K-nearest edges alone);
    // see KeyframeParams::loop_search_radius_m.
    double loop_search_radius_m = 0.0;
    int loop_search_min_correspondences = 50;  // ... on at least this many correspondences
    // The wheels' translation scale learnt from registrations (SpcSlamParams::odometry_scale).
    bool learn_odometry_scale = true;
    // The wheel-slip check by scan-to-scan lidar odometry (SpcSlamParams::scan_odometry):
    // judged once either motion since the reference scan reaches min_judged_motion_m, the
    // reference moving on after reference_spacing_m of lidar motion.
    bool wheel_slip_check = true;
    double slip_min_judged_motion_m = 0.2;
    double slip_reference_spacing_m = 0.6;
};

// The detection cascade (the paper's section 3) and the camera footprint.
struct PerceptionSection {
    bool enabled = true;
    std::string models_dir = "config/models";  // presence + classifier models
    // The paper's presence detection (3.2.1) before localization. Off by
    // default: it saves about 1 ms of a frame's 4-5 ms, but it judges a whole
    // frame by its saliency histogram and rejected a brown wood cube 1-4 m
    // ahead on brown grass, beside a green patch's edge, in every one of 70
    // frames (nsrrc, seed 1). The data set's recall is 0.916 without it and
    // 0.851 with it at the same precision (bench-perception.json, cascade.*).
    bool presence_detection = false;
    double min_probability = 0.9;  // a sighting starts an approach at this probability
    double max_range_m = 4.5;      // detections farther than this are not trusted
    double footprint_overlap = 0.8;  // sweep pitch = this x the cameras' ground band width
};

// Coverage planning (the paper's section 4).
struct PlanningSection {
    double sweep_pitch_m = 0.0;    // 0: from the cameras' footprint (perception)
    double robot_radius_m = 0.6;   // obstacles grow by this much
    double replan_period_s = 10.0; // at most one re-plan per this period
    // Obstacles at most this times the pitch across are swept over and driven round, not
    // decomposed around (planning/coverage/small_obstacles.hpp); 0: all decomposed. Off on the
    // rover (config/rover.yaml says why); the offline planner's default is 1.
    double absorb_obstacle_diameter_per_pitch = 0.0;
};

// The raw recording of `forager run` (<run folder>/recording/, replayed by
// `forager replay`); drivers/recording/recorder.hpp has the file layout.
struct RecordingSection {
    bool enabled = true;          // forager run --no-record turns it off
    bool lidar = true;
    bool imu = true;
    bool can = true;
    bool cameras = true;
    // Record one frame in n of each camera: 15 (1 Hz at 15 fps) keeps the PNG
    // encoding (about 10 ms a frame) out of the camera group's budget and the
    // recording near 3 MB/s with the lidar; 1 records every frame (12 MB/s).
    int camera_decimation = 15;
    int png_compression = 1;      // 0 (fastest) .. 9 (smallest), lossless either way
    double flush_period_s = 1.0;  // a crash loses at most this much of the recording
    std::int64_t max_bytes = 0;   // byte budget of the whole recording; 0: none
};

struct SimSection {
    std::string world = "demo";
    std::int64_t seed = 1;
};

struct RoverConfig {
    HalSection hal;
    LoggingSection logging;
    LidarSection lidar;
    ImuSection imu;
    MotorSection motors;
    std::array<CameraSection, 3> cameras;
    MissionSection mission;
    SlamSection slam;
    PerceptionSection perception;
    PlanningSection planning;
    RecordingSection recording;
    SimSection sim;

    RoverConfig();
};

// Declares every key of RoverConfig in `schema`, bound to `config`'s fields.
void BindRoverConfig(RoverConfig* config, ConfigSchema* schema);

// Checks relations between fields that no single range expresses; returns
// the problems (empty when consistent).
std::vector<std::string> CheckRoverConfig(const RoverConfig& config);

// The rover.yaml a command reads without --config: the working directory's
// config/rover.yaml, then the source tree's (a checkout), then the installed
// /etc/forager/rover.yaml; "" when none exists.
std::string FindRoverConfigFile();
// FindRoverConfigFile(), or config/rover.yaml when none exists (so that the
// error names the file looked for).
std::string DefaultConfigPath();

}  // namespace forager::mission
