#include "mission/config/rover_config.hpp"

#include <cmath>
#include <filesystem>
#include <set>

#include "hal/camera.hpp"
#include "hal/log.hpp"
#include "hal/udp.hpp"

namespace forager::mission {

RoverConfig::RoverConfig() {
    // Three cameras as on the paper's rover: one ahead, one to each side,
    // pitched down to look at the ground in front of the wheels.
    const char* names[3] = {"front", "left", "right"};
    const double yaws[3] = {0.0, M_PI / 4, -M_PI / 4};
    for (int i = 0; i < 3; ++i) {
        cameras[static_cast<std::size_t>(i)].name = names[i];
        cameras[static_cast<std::size_t>(i)].device = std::string("sim:") + names[i];
        cameras[static_cast<std::size_t>(i)].mount = {0.3, 0.0, 0.9, 0.0, 0.6, yaws[i]};
    }
}

namespace {
void BindMount(const std::string& prefix, MountConfig* m, ConfigSchema* s) {
    s->AddDouble(prefix + ".x_m", &m->x_m, -5, 5, "mount position, forward (m)");
    s->AddDouble(prefix + ".y_m", &m->y_m, -5, 5, "mount position, left (m)");
    s->AddDouble(prefix + ".z_m", &m->z_m, -5, 5, "mount position, up (m)");
    s->AddDouble(prefix + ".roll_rad", &m->roll_rad, -M_PI, M_PI, "mount roll (rad)");
    s->AddDouble(prefix + ".pitch_rad", &m->pitch_rad, -M_PI, M_PI, "mount pitch (rad)");
    s->AddDouble(prefix + ".yaw_rad", &m->yaw_rad, -M_PI, M_PI, "mount yaw (rad)");
}
}  // namespace

void BindRoverConfig(RoverConfig* c, ConfigSchema* s) {
    s->AddString("hal.backend", &c->hal.backend, {"sim", "linux"}, "device backend");
    s->AddBool("hal.realtime_priorities", &c->hal.realtime_priorities,
               "linux: SCHED_FIFO priority per rate group");
    s->AddBool("hal.lock_memory", &c->hal.lock_memory, "linux: lock memory (mlockall)");
    s->AddString("logging.level", &c->logging.level, {"debug", "info", "warning", "error", "off"},
                 "lowest level printed");

    s->AddString("lidar.expected_model", &c->lidar.expected_model, {"HDL-32E"},
                 "sensor model the stream must come from");
    s->AddInt("lidar.data_port", &c->lidar.data_port, 1, 65535, "UDP port of data packets");
    s->AddInt("lidar.position_port", &c->lidar.position_port, 1, 65535,
              "UDP port of position packets");
    s->AddString("lidar.bind_address", &c->lidar.bind_address, {}, "local IPv4 address to bind");
    s->AddString("lidar.sensor_address", &c->lidar.sensor_address, {},
                 "only accept packets from this IPv4 (empty: any)");
    s->AddInt("lidar.receive_buffer_bytes", &c->lidar.receive_buffer_bytes, 65536, 64 << 20,
              "socket receive buffer (bytes)");
    s->AddDouble("lidar.rotation_rate_hz", &c->lidar.rotation_rate_hz, 5, 20,
                 "spin rate set on the sensor (Hz)");
    s->AddDouble("lidar.scan_cut_azimuth_deg", &c->lidar.scan_cut_azimuth_deg, 0, 360,
                 "azimuth where a revolution ends (deg)");
    s->AddDouble("lidar.timeout_s", &c->lidar.timeout_s, 0.05, 10, "no data this long: fault (s)");
    BindMount("lidar.mount", &c->lidar.mount, s);

    s->AddString("imu.device", &c->imu.device, {}, "serial device path");
    s->AddInt("imu.baud_rate", &c->imu.baud_rate, 9600, 921600, "serial baud rate");
    s->AddString("imu.protocol", &c->imu.protocol, {"auto", "gx3-25", "gx1"},
                 "Microstrain protocol (auto: probe)");
    s->AddDouble("imu.rate_hz", &c->imu.rate_hz, 1, 1000, "sample rate requested (Hz)");
    s->AddDouble("imu.timeout_s", &c->imu.timeout_s, 0.01, 10, "no sample this long: fault (s)");
    BindMount("imu.mount", &c->imu.mount, s);

    s->AddString("motors.can_interface", &c->motors.can_interface, {}, "SocketCAN interface");
    s->AddString("motors.protocol", &c->motors.protocol, {"odrive"}, "motor controller protocol");
    s->AddString("motors.odrive_firmware", &c->motors.odrive_firmware, {"auto", "0.5", "0.6"},
                 "ODrive firmware generation");
    s->AddIntList("motors.node_ids", &c->motors.node_ids, 2, 6, 0, 63,
                  "CAN node id per wheel: left wheels first, then right");
    s->AddDouble("motors.gear_ratio", &c->motors.gear_ratio, 0.1, 1000, "motor turns per wheel turn");
    s->AddDouble("motors.wheel_radius_m", &c->motors.wheel_radius_m, 0.01, 2, "wheel radius (m)");
    s->AddDouble("motors.track_width_m", &c->motors.track_width_m, 0.1, 5,
                 "distance between left and right wheels (m)");
    s->AddDouble("motors.command_timeout_s", &c->motors.command_timeout_s, 0.02, 5,
                 "no wheel command this long: zero velocity (s)");
    s->AddDouble("motors.heartbeat_timeout_s", &c->motors.heartbeat_timeout_s, 0.02, 5,
                 "no controller heartbeat this long: motor fault (s)");

    for (std::size_t i = 0; i < c->cameras.size(); ++i) {
        CameraSection& cam = c->cameras[i];
        const std::string p = "cameras.camera_" + std::to_string(i);
        s->AddString(p + ".name", &cam.name, {}, "camera name in logs and outputs");
        s->AddString(p + ".device", &cam.device, {},
                     "Aravis camera id, /dev/videoN, or sim:<name>");
        s->AddInt(p + ".width_px", &cam.width_px, 16, 4096, "image width (px)");
        s->AddInt(p + ".height_px", &cam.height_px, 16, 4096, "image height (px)");
        s->AddString(p + ".pixel_format", &cam.pixel_format,
                     {"Mono8", "BayerRG8", "BayerGR8", "BayerGB8", "BayerBG8", "RGB8", "BGR8",
                      "YUV422_8"},
                     "pixel format on the wire");
        s->AddDouble(p + ".frame_rate_hz", &cam.frame_rate_hz, 1, 120, "frame rate (Hz)");
        s->AddDouble(p + ".exposure_s", &cam.exposure_s, 1e-5, 0.5, "initial exposure (s)");
        s->AddDouble(p + ".gain_db", &cam.gain_db, 0, 48, "initial gain (dB)");
        s->AddDouble(p + ".focal_length_px", &cam.focal_length_px, 10, 10000, "focal length (px)");
        s->AddDouble(p + ".principal_x_px", &cam.principal_x_px, 0, 4096, "principal point x (px)");
        s->AddDouble(p + ".principal_y_px", &cam.principal_y_px, 0, 4096, "principal point y (px)");
        BindMount(p + ".mount", &cam.mount, s);
    }

    s->AddDouble("mission.time_budget_s", &c->mission.time_budget_s, 1, 86400,
                 "mission time limit (s)");
    s->AddDouble("mission.sim_duration_s", &c->mission.sim_duration_s, 0.1, 86400,
                 "simulated time a sim run lasts at most (s)");
    s->AddDouble("mission.max_speed_mps", &c->mission.max_speed_mps, 0.1, 2.0,
                 "speed limit (m/s; the challenge allows 2)");
    s->AddDouble("mission.cruise_speed_mps", &c->mission.cruise_speed_mps, 0.1, 2.0,
                 "coverage driving speed (m/s)");
    s->AddDouble("mission.max_lateral_accel_m_s2", &c->mission.max_lateral_accel_m_s2, 0.1, 5.0,
                 "lateral acceleration a bend is driven at, at most (m/s^2)");
    s->AddBool("mission.adaptive_cruise", &c->mission.adaptive_cruise,
               "drive faster, up to mission.max_speed_mps, when the rest of the coverage path "
               "would not fit the time budget");
    s->AddInt("mission.expected_samples", &c->mission.expected_samples, 1, 100,
              "samples to collect before returning home");
    s->AddInt("mission.confirm_sightings", &c->mission.confirm_sightings, 1, 100,
              "sightings of one place (any camera, any frame) before it is approached");
    s->AddDouble("mission.confirm_radius_m", &c->mission.confirm_radius_m, 0.05, 10,
                 "sightings this close to each other are one place (m)");
    s->AddDouble("mission.confirm_window_s", &c->mission.confirm_window_s, 0.1, 60,
                 "a place is forgotten when not seen again for this long (s)");
    s->AddString("mission.run_dir", &c->mission.run_dir, {}, "run folder for outputs");

    s->AddDouble("slam.cell_size_m", &c->slam.cell_size_m, 0.05, 5, "map cell size (m)");
    s->AddDouble("slam.epsilon_n", &c->slam.epsilon_n, 0, 1, "map uncertainty threshold, eq. 6");
    s->AddDouble("slam.epsilon_o", &c->slam.epsilon_o, 0, 10,
                 "registration uncertainty threshold, eq. 7");
    s->AddDouble("slam.delta_min_m", &c->slam.delta_min_m, 0, 1000,
                 "no keyframe within this distance of another (m)");
    s->AddDouble("slam.delta_max_m", &c->slam.delta_max_m, 0.1, 1000,
                 "keyframe forced after this much travel (m)");
    s->AddInt("slam.k_nearest", &c->slam.k_nearest, 1, 20, "edges to the K nearest keyframes");
    s->AddDouble("slam.vehicle_height_m", &c->slam.vehicle_height_m, 0.1, 5,
                 "obstacles higher above the ground are overhangs (m)");
    s->AddInt("slam.map_rebuild_keyframes_per_revolution",
              &c->slam.map_rebuild_keyframes_per_revolution, 0, 100000,
              "keyframe scans re-integrated per revolution after an optimisation (0: all at once)");
    s->AddInt("slam.confirm_revolutions", &c->slam.confirm_revolutions, 0, 100,
              "registrations that must agree before a large correction is taken (0: at once)");
    s->AddDouble("slam.confirm_tolerance_m", &c->slam.confirm_tolerance_m, 0.01, 5,
                 "how closely they must agree at the rover (m)");
    s->AddInt("slam.min_registration_correspondences",
              &c->slam.min_registration_correspondences, 1, 100000,
              "a registration on fewer correspondences keeps the odometry's pose");
    s->AddDouble("slam.loop_search_radius_m", &c->slam.loop_search_radius_m, 0, 50,
                 "loop edges searched this far round the tracked pose (m; 0: K-nearest alone)");
    s->AddInt("slam.loop_search_min_correspondences", &c->slam.loop_search_min_correspondences,
              1, 100000, "a searched loop edge pairs at least this many points");
    s->AddBool("slam.learn_odometry_scale", &c->slam.learn_odometry_scale,
               "learn the wheels' slip from registrations and scale the odometry by it");
    s->AddBool("slam.wheel_slip_check", &c->slam.wheel_slip_check,
               "check the wheels' motion against scan-to-scan lidar odometry");
    s->AddDouble("slam.slip_min_judged_motion_m", &c->slam.slip_min_judged_motion_m, 0.01, 20,
                 "the slip check judges once either motion since its reference reaches this (m)");
    s->AddDouble("slam.slip_reference_spacing_m", &c->slam.slip_reference_spacing_m, 0.05, 20,
                 "the slip check's reference scan moves on after this much lidar motion (m)");

    s->AddBool("perception.enabled", &c->perception.enabled, "run the detection cascade");
    s->AddString("perception.models_dir", &c->perception.models_dir, {},
                 "folder of the detector model files");
    s->AddBool("perception.presence_detection", &c->perception.presence_detection,
               "reject frames by presence detection before localization (the paper's 3.2.1)");
    s->AddDouble("perception.min_probability", &c->perception.min_probability, 0, 1,
                 "classifier probability that starts an approach");
    s->AddDouble("perception.max_range_m", &c->perception.max_range_m, 0.5, 50,
                 "detections farther than this are not trusted (m)");
    s->AddDouble("perception.footprint_overlap", &c->perception.footprint_overlap, 0.1, 1,
                 "sweep pitch as a fraction of the cameras' ground band width");

    s->AddDouble("planning.sweep_pitch_m", &c->planning.sweep_pitch_m, 0, 100,
                 "sweep pitch (m); 0: from the cameras' footprint");
    s->AddDouble("planning.robot_radius_m", &c->planning.robot_radius_m, 0.05, 5,
                 "obstacles grow by this much (m)");
    s->AddDouble("planning.replan_period_s", &c->planning.replan_period_s, 0.5, 3600,
                 "at most one re-plan per this period (s)");
    s->AddDouble("planning.absorb_obstacle_diameter_per_pitch",
                 &c->planning.absorb_obstacle_diameter_per_pitch, 0, 10,
                 "obstacles up to this times the pitch across are driven round, not decomposed "
                 "around; 0: all decomposed");

    s->AddBool("recording.enabled", &c->recording.enabled,
               "forager run records every raw stream into <run folder>/recording");
    s->AddBool("recording.lidar", &c->recording.lidar, "record the Velodyne UDP payloads");
    s->AddBool("recording.imu", &c->recording.imu, "record the IMU serial bytes");
    s->AddBool("recording.can", &c->recording.can, "record the motor CAN frames");
    s->AddBool("recording.cameras", &c->recording.cameras, "record the camera frames (PNG)");
    s->AddInt("recording.camera_decimation", &c->recording.camera_decimation, 1, 1000,
              "record one camera frame in this many of each camera");
    s->AddInt("recording.png_compression", &c->recording.png_compression, 0, 9,
              "PNG compression level of recorded frames (lossless)");
    s->AddDouble("recording.flush_period_s", &c->recording.flush_period_s, 0, 60,
                 "recorded data reaches the files at least this often (s)");
    s->AddInt("recording.max_bytes", &c->recording.max_bytes, 0, std::int64_t{1} << 50,
              "byte budget of the whole recording (0: none)");

    s->AddString("sim.world", &c->sim.world, {}, "world name (config/worlds/<name>.yaml)");
    s->AddInt("sim.seed", &c->sim.seed, 0, std::int64_t{1} << 53, "world and noise seed");
}

std::vector<std::string> CheckRoverConfig(const RoverConfig& c) {
    std::vector<std::string> problems;
    std::uint32_t address = 0;
    if (!hal::ParseIpv4(c.lidar.bind_address, &address)) {
        problems.push_back("lidar.bind_address '" + c.lidar.bind_address + "' is not an IPv4 address");
    }
    if (!c.lidar.sensor_address.empty() && !hal::ParseIpv4(c.lidar.sensor_address, &address)) {
        problems.push_back("lidar.sensor_address '" + c.lidar.sensor_address +
                           "' is not an IPv4 address");
    }
    if (c.lidar.data_port == c.lidar.position_port) {
        problems.push_back("lidar.data_port and lidar.position_port are the same");
    }
    if (c.motors.node_ids.size() % 2 != 0) {
        problems.push_back("motors.node_ids must list as many left as right wheels (even count)");
    }
    if (std::set<int>(c.motors.node_ids.begin(), c.motors.node_ids.end()).size() !=
        c.motors.node_ids.size()) {
        problems.push_back("motors.node_ids has a node id twice");
    }
    if (c.mission.cruise_speed_mps > c.mission.max_speed_mps) {
        problems.push_back("mission.cruise_speed_mps exceeds mission.max_speed_mps");
    }
    std::set<std::string> devices;
    for (const auto& cam : c.cameras) {
        if (!devices.insert(cam.device).second) {
            problems.push_back("camera device '" + cam.device + "' is used twice");
        }
        if (cam.principal_x_px >= cam.width_px || cam.principal_y_px >= cam.height_px) {
            problems.push_back("camera '" + cam.name + "': principal point outside the image");
        }
    }
    return problems;
}

std::string FindRoverConfigFile() {
    for (const char* candidate : {"config/rover.yaml", FORAGER_SOURCE_DIR "/config/rover.yaml",
                                  "/etc/forager/rover.yaml"}) {
        if (std::filesystem::exists(candidate)) return candidate;
    }
    return "";
}

std::string DefaultConfigPath() {
    std::string found = FindRoverConfigFile();
    return found.empty() ? "config/rover.yaml" : found;
}

}  // namespace forager::mission
