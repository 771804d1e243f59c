#include "mission/autonomy.hpp"

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>

#include <opencv2/imgproc.hpp>

#include "drivers/camera/frame_conversion.hpp"
#include "estimation/slam/pose_graph_io.hpp"
#include "mission/detector_models.hpp"
#include "planning/coverage/coverage_planner.hpp"
#include "planning/local/grid_astar.hpp"
#include "planning/local/path_repair.hpp"

namespace forager::mission {

namespace {

constexpr double kControlPeriod_s = 0.02;
constexpr double kTracePeriod_s = 0.5;
constexpr double kHomeTolerance_m = 1.0;
// Stall detection: driven at least this fast for kStallTime_s while the map
// pose stayed within kStallDistance_m means the rover is held by something.
constexpr double kStallSpeed_m_s = 0.2;
constexpr double kStallTime_s = 4.0;
constexpr double kStallDistance_m = 0.3;
constexpr double kStallProgressFraction = 0.25;  // of the commanded distance, per window
constexpr std::size_t kMaxBlockedPlaces = 256;
constexpr double kTrailStep_m = 0.5;         // driven-trail spacing
constexpr double kTrailMaxStep_m = 3.0;      // longer trail steps (a map jump) are not trusted
constexpr double kHomePlanTimeout_s = 5.0;   // no answer from the background: drive straight

Eigen::Isometry2d Iso(const estimation::Pose2& p) {
    Eigen::Isometry2d t = Eigen::Isometry2d::Identity();
    t.translate(Eigen::Vector2d(p.x_m, p.y_m));
    t.rotate(p.theta_rad);
    return t;
}

estimation::Pose2 PoseOf(const estimation::PoseSample& s) {
    return {s.x_m, s.y_m, std::remainder(s.yaw_rad, 2.0 * std::numbers::pi)};
}

std::optional<MonotonicTime> LastSeen(const StreamHealth& h) {
    if (!h.seen) return std::nullopt;
    return h.last_message;
}

estimation::slam::SpcSlamParams SlamParams(const RoverConfig& config) {
    estimation::slam::SpcSlamParams slam;
    slam.local_map.cell_size_m = config.slam.cell_size_m;
    slam.global_map.cell_size_m = config.slam.cell_size_m;
    slam.scores.epsilon_n = config.slam.epsilon_n;
    slam.scores.epsilon_o = config.slam.epsilon_o;
    slam.keyframes.delta_min_m = config.slam.delta_min_m;
    slam.keyframes.delta_max_m = config.slam.delta_max_m;
    slam.keyframes.k_nearest = config.slam.k_nearest;
    slam.map_rebuild_keyframes_per_call = config.slam.map_rebuild_keyframes_per_revolution;
    slam.confirm_revolutions = config.slam.confirm_revolutions;
    slam.confirm_tolerance_m = config.slam.confirm_tolerance_m;
    slam.min_registration_correspondences = config.slam.min_registration_correspondences;
    slam.keyframes.loop_search_radius_m = config.slam.loop_search_radius_m;
    slam.keyframes.loop_search_min_correspondences = config.slam.loop_search_min_correspondences;
    slam.odometry_scale.enabled = config.slam.learn_odometry_scale;
    slam.scan_odometry.enabled = config.slam.wheel_slip_check;
    slam.scan_odometry.min_judged_motion_m = config.slam.slip_min_judged_motion_m;
    slam.scan_odometry.reference_spacing_m = config.slam.slip_reference_spacing_m;
    return slam;
}

estimation::LocalMapperParams MapperParams(const RoverConfig& config) {
    estimation::LocalMapperParams mapper;
    mapper.ground.vehicle_height_m = config.slam.vehicle_height_m;
    return mapper;
}

}  // namespace

estimation::slam::SpcSlamParams SlamParamsFromConfig(const RoverConfig& config) {
    return SlamParams(config);
}

double SweepPitchFromCameras(const std::vector<drivers::camera::CameraModel>& cameras,
                             double max_detection_range_m, double overlap) {
    // Lateral extent (base y) of the ground the cameras see within the
    // detection range: a sweep covers the band the rover's cameras scan as it
    // drives, so the pitch is that band's width less an overlap margin.
    double y_min = 0.0, y_max = 0.0;
    bool any = false;
    for (const auto& camera : cameras) {
        const auto& in = camera.intrinsics();
        for (int v = 0; v < in.height_px; v += 8) {
            for (int u = 0; u < in.width_px; u += 8) {
                const auto hit = camera.GroundIntersection(
                    Eigen::Vector2d(u, v), 0.0, 3.0 * max_detection_range_m);
                if (!hit || hit->range_m > max_detection_range_m) continue;
                y_min = any ? std::min(y_min, hit->point_m.y()) : hit->point_m.y();
                y_max = any ? std::max(y_max, hit->point_m.y()) : hit->point_m.y();
                any = true;
            }
        }
    }
    if (!any) return 0.0;
    return overlap * (y_max - y_min);
}

Autonomy::Autonomy(const RoverConfig& config, const AutonomyOptions& options, Rover* rover,
                   hal::Logger* log)
    : config_(config),
      options_(options),
      rover_(rover),
      log_(log),
      local_mapper_(MapperParams(config)),
      slam_(options.slam ? *options.slam : SlamParams(config)) {
    estimation::EkfParams ekf;
    ekf.wheel_radius_m = config.motors.wheel_radius_m;
    ekf.track_width_m = config.motors.track_width_m;
    ekf_ = estimation::Ekf(ekf);

    const MountConfig& lm = config.lidar.mount;
    base_from_lidar_ = Eigen::Translation3d(lm.x_m, lm.y_m, lm.z_m) *
                       Eigen::AngleAxisd(lm.yaw_rad, Eigen::Vector3d::UnitZ()) *
                       Eigen::AngleAxisd(lm.pitch_rad, Eigen::Vector3d::UnitY()) *
                       Eigen::AngleAxisd(lm.roll_rad, Eigen::Vector3d::UnitX());

    for (std::size_t i = 0; i < rover_->CameraNames().size(); ++i) {
        camera_models_.push_back(CameraModelFromConfig(config.cameras[i]));
    }
    std::vector<drivers::camera::CameraModel> all_cameras;
    for (const auto& c : config.cameras) all_cameras.push_back(CameraModelFromConfig(c));
    sweep_pitch_m_ = options.sweep_pitch_m > 0.0
                         ? options.sweep_pitch_m
                         : SweepPitchFromCameras(all_cameras, config.perception.max_range_m,
                                                 config.perception.footprint_overlap);
    if (!(sweep_pitch_m_ > 0.5)) sweep_pitch_m_ = 0.5;

    planning::ReplannerConfig rp;
    rp.planner.pitch_m = sweep_pitch_m_;
    rp.planner.map.robot_radius_m = config.planning.robot_radius_m;
    rp.planner.absorb_obstacle_diameter_per_pitch =
        config.planning.absorb_obstacle_diameter_per_pitch;
    cspace_config_ = rp.planner.map;
    driven_trail_.reserve(32768);  // 16 km of trail before the background task reallocates
    stall_positions_.reserve(kMaxBlockedPlaces);  // the control task does not allocate
    stall_watch_ = control::ProgressWatch(control::ProgressWatchParams{
        kStallTime_s, 0.0, kStallDistance_m, kStallProgressFraction});
    if (config.planning.sweep_pitch_m > 0.0) sweep_pitch_m_ = config.planning.sweep_pitch_m;
    rp.planner.pitch_m = sweep_pitch_m_;
    replanner_ = planning::CoverageReplanner(rp);

    control::PathTrackerParams tp;
    tp.cruise_speed_m_s = config.mission.cruise_speed_mps;
    tp.max_speed_m_s = config.mission.max_speed_mps;
    tp.max_lateral_accel_m_s2 = config.mission.max_lateral_accel_m_s2;
    adaptive_cruise_ = config.mission.adaptive_cruise;
    cruise_policy_.base_speed_m_s = config.mission.cruise_speed_mps;
    cruise_policy_.max_speed_m_s = config.mission.max_speed_mps;
    time_budget_s_ = config.mission.time_budget_s;
    coverage_tracker_ = control::PathTracker(tp);
    control::DriveToPoseParams hp;
    hp.tracker = tp;
    hp.align_yaw = false;
    hp.tracker.goal_tolerance_m = 0.3;
    go_home_ = control::DriveToPose(hp);
    control::DriveKinematicsParams kp;
    kp.wheel_radius_m = config.motors.wheel_radius_m;
    kp.track_width_m = config.motors.track_width_m;
    kp.wheel_count = config.motors.node_ids.size();
    kp.max_speed_m_s = config.mission.max_speed_mps;
    kp.max_wheel_speed_rad_s = config.mission.max_speed_mps / config.motors.wheel_radius_m;
    commander_ = control::DriveCommander(kp);
    control::SafetyParams sp;
    sp.lidar_timeout_s = config.lidar.timeout_s;
    sp.imu_timeout_s = config.imu.timeout_s;
    sp.motor_feedback_timeout_s = config.motors.heartbeat_timeout_s;
    safety_ = control::SafetySupervisor(sp);

    MissionParams mp;
    mp.time_budget_s = config.mission.time_budget_s;
    mp.expected_samples = options.expected_samples;
    // A return forced by the clock is driven as fast as the sweeps were (at 1 m/s the
    // whole nsrrc mission left its sweeps 400 s before the end of the 2 hours).
    return_speed_m_s_ = adaptive_cruise_
                            ? std::max(config.mission.cruise_speed_mps,
                                       config.mission.max_speed_mps / cruise_policy_.slack)
                            : config.mission.cruise_speed_mps;
    mp.return_speed_mps = return_speed_m_s_;
    mp.min_probability = config.perception.min_probability;
    mp.confirm_sightings = config.mission.confirm_sightings;
    mp.confirm_radius_m = config.mission.confirm_radius_m;
    mp.confirm_window_s = config.mission.confirm_window_s;
    return_margin_s_ = mp.return_margin_s;
    state_machine_ = MissionStateMachine(mp);

    if (options_.boundary.size() >= 3) {
        boundary_ring_ = planning::Ring(options_.boundary.begin(), options_.boundary.end());
        boundary_box_ = planning::BoundingBox(*boundary_ring_);
        // The maps cover the field and the lidar's reach beyond it from the start: growing
        // them in a revolution copied every cell (up to 420 ms on nsrrc, 5 deadline misses).
        const Eigen::Vector2d& lo = boundary_box_.min;
        const Eigen::Vector2d& hi = boundary_box_.max;
        const double reach_m = slam_.params().local_map.max_range_m;
        if (!slam_.ReserveMapExtent(lo.x() - reach_m, lo.y() - reach_m, hi.x() + reach_m,
                                    hi.y() + reach_m)) {
            log_->Log(hal::LogLevel::kWarning, "slam",
                      "the field (%.0f m x %.0f m) and the lidar's reach are more than the map's "
                      "side cap: the maps grow as the rover drives",
                      hi.x() - lo.x(), hi.y() - lo.y());
        }
    }
    if (options_.truth) {
        constexpr double kCoverageCell_m = 0.25;
        coverage_ = CoverageScore(
            options_.truth->FreeSpace(kCoverageCell_m),
            // The configured cameras' footprint, also when a run leaves them off.
            CameraGroundFootprint(all_cameras, config.perception.max_range_m,
                                  0.5 * kCoverageCell_m),
            sweep_pitch_m_);
    }
}

Autonomy::~Autonomy() = default;

hal::Status Autonomy::Open() {
    if (!config_.perception.enabled || camera_models_.empty()) return hal::Status::Ok();
    std::string error;
    // The configured folder; a relative one not found from here is looked up
    // where the models are installed (or in the source tree).
    std::filesystem::path dir = config_.perception.models_dir;
    if (dir.is_relative() && !std::filesystem::exists(dir)) dir = DefaultModelsDir();
    const auto models = LoadDetectorModels(dir, &error);
    if (!models) return hal::Status::Error(error);
    const perception::CascadeParams params = CascadeParamsFromConfig(config_.perception);
    for (std::size_t i = 0; i < camera_models_.size(); ++i) {
        cascades_.push_back(std::make_unique<perception::DetectionCascade>(
            params, models->classifier, models->presence));
    }
    // A cascade's first frame allocates its buffers and starts OpenCV's
    // worker threads (about 150 ms): that happens here, before the schedule
    // starts, not in the camera group's first period (a deadline miss for
    // every task of the group).
    std::vector<perception::Detection> scratch;
    for (std::size_t i = 0; i < cascades_.size(); ++i) {
        const drivers::camera::CameraModel& camera = camera_models_[i];
        const int width = camera.intrinsics().width_px, height = camera.intrinsics().height_px;
        cv::Mat frame(height, width, CV_8UC3);
        cv::RNG rng(1);
        rng.fill(frame, cv::RNG::UNIFORM, 60, 140);
        cv::circle(frame, cv::Point(width / 2, height * 3 / 4), 12,
                   cv::Scalar(180, 105, 255), cv::FILLED);
        cascades_[i]->Detect(frame, static_cast<int>(i), camera, &scratch);
    }
    return hal::Status::Ok();
}

void Autonomy::BindTasks(hal::Schedule* schedule) {
    schedule->Bind("ekf", [this](MonotonicTime t) { Ekf(t); });
    schedule->Bind("drive", [this](MonotonicTime t) { Drive(t); });
    schedule->Bind("local_mapping", [this](MonotonicTime t) { LocalMapping(t); });
    schedule->Bind("global_mapping", [this](MonotonicTime t) { GlobalMapping(t); });
    schedule->Bind("graph_optimisation", [this](MonotonicTime t) { GraphOptimisation(t); });
    schedule->Bind("mission", [this](MonotonicTime t) { MissionStep(t); });
    schedule->Bind("replanning", [this](MonotonicTime t) { Replanning(t); });
    const auto names = rover_->CameraNames();
    for (std::size_t i = 0; i < names.size(); ++i) {
        schedule->Bind("detect_" + names[i], [this, i](MonotonicTime t) { Detect(i, t); });
    }
}

// ------------------------------------------------------------------ fast

void Autonomy::OnImuSample(const drivers::microstrain::ImuSample& sample) {
    if (ekf_started_) ekf_.UpdateImu(sample);
}

void Autonomy::OnWheelSpeeds(double left_rad_s, double right_rad_s, MonotonicTime time) {
    wheel_queue_.TryPush({left_rad_s, right_rad_s, time});
}

void Autonomy::Ekf(MonotonicTime now) {
    if (!ekf_started_) {
        ekf_.Reset(Eigen::Isometry2d::Identity(), now);
        ekf_started_ = true;
    }
    WheelSpeedSample w;
    while (wheel_queue_.TryPop(&w)) ekf_.UpdateWheelOdometry(w.left_rad_s, w.right_rad_s, w.time);
    PoseCorrection c;
    while (correction_queue_.TryPop(&c)) ekf_.CorrectPose(Iso(c.pose), c.covariance, c.time);
    ekf_.Predict(now);
    history_slot_.Write(ekf_.history());
    history_slot_camera_.Write(ekf_.history());
    const estimation::EkfState state = ekf_.state();
    if (state.held != ekf_held_) {
        ekf_held_ = state.held;
        if (state.held) {
            log_->Log(hal::LogLevel::kInfo, "ekf",
                      "held: the accelerometer felt the rover stop at odometry (%.1f, %.1f) m "
                      "while its wheels drive on; the odometry stands",
                      state.x_m, state.y_m);
        } else {
            log_->Log(hal::LogLevel::kInfo, "ekf", "free again at odometry (%.1f, %.1f) m",
                      state.x_m, state.y_m);
        }
    }
    ekf_state_slot_.Write(state);
    ekf_state_slot2_.Write(state);
}

// ----------------------------------------------------------------- lidar

void Autonomy::LocalMapping(MonotonicTime now) {
    (void)now;
    history_slot_.Read(&lidar_history_);
    const drivers::velodyne::Scan* scan = rover_->TakeScan();
    if (scan == nullptr || lidar_history_.empty()) return;
    local_mapper_.Process(*scan, lidar_history_, base_from_lidar_);
    cloud_ready_ = true;
}

void Autonomy::GlobalMapping(MonotonicTime now) {
    (void)now;
    if (!cloud_ready_) return;
    cloud_ready_ = false;
    const estimation::LabelledCloud& cloud = local_mapper_.cloud();
    estimation::PoseSample odom;
    lidar_history_.Query(cloud.stamp, &odom);
    const estimation::slam::SlamStepResult r = slam_.MapScan(cloud, PoseOf(odom));
    if (r.keyframe_added) ++keyframes_;
    // One line per revolution: whether CC-ICP's registration was taken, how far it moved the
    // prior, and the scores that decided it (diagnoses map corrections the odometry cannot do).
    char keyframe_note[96] = "";
    if (r.keyframe_added) {
        std::snprintf(keyframe_note, sizeof keyframe_note,
                      ", keyframe (%d edges, %d rejected; %d searched, %d found%s)", r.edges_added,
                      r.edges_rejected, r.loop_searches, r.loop_search_edges,
                      r.loop_closed ? "; loop closed" : "");
    }
    log_->Log(hal::LogLevel::kDebug, "slam",
              "t %.2f reg %s (%d corr, rms %.3f m, icp step %.3f m %.4f rad) step %.3f m "
              "%.4f rad, eq7 %.3f eq6 %.3f, prior %.2f %.2f %.3f, pose %.2f %.2f %.3f, since "
              "%.2f wheels %.3f m lidar %.3f m (%d corr), scale %.4f, odom %.3f %.3f %.4f%s%s",
              ToSeconds(cloud.stamp), estimation::slam::ToString(r.verdict),
              r.icp.correspondences, r.icp.rms_residual_m,
              estimation::slam::Se2Distance(r.registered, r.prior_in_map),
              estimation::slam::WrapAngle(r.registered.theta_rad - r.prior_in_map.theta_rad),
              estimation::slam::Se2Distance(r.pose, r.prior_in_map),
              estimation::slam::WrapAngle(r.pose.theta_rad - r.prior_in_map.theta_rad),
              r.scores.registration_uncertainty, r.scores.map_uncertainty, r.prior_in_map.x_m,
              r.prior_in_map.y_m, r.prior_in_map.theta_rad, r.pose.x_m,
              r.pose.y_m, r.pose.theta_rad, ToSeconds(r.scan_odometry_reference_stamp),
              r.scan_odometry_wheels_m, r.scan_odometry_lidar_m,
              r.scan_odometry_correspondences, slam_.odometry_scale(), odom.x_m, odom.y_m, odom.yaw_rad,
              r.wheel_slip ? ", slip" : "", keyframe_note);
    if (slam_.params().prior_in_map_frame && r.registration_accepted) {
        correction_queue_.TryPush({r.pose, slam_.RegistrationCovariance(), cloud.stamp});
    }
    map_state_.map_from_odom = Iso(slam_.map_from_odom());
    map_state_.revision = slam_.map_revision();
    map_state_.valid = true;
    map_slot_control_.Write(map_state_);
    map_slot_mission_.Write(map_state_);
    map_slot_camera_.Write(map_state_);
    if (map_state_.revision != published_map_revision_) {
        published_map_revision_ = map_state_.revision;
        auto raster = std::make_shared<const estimation::slam::DrivabilityImage>(
            slam_.DrivabilityRaster());
        drivability_slot_.Write(raster);
        drivability_slot_control_.Write(raster);
    }
    estimate_trace_.push_back(
        {ToSeconds(cloud.stamp), r.pose.x_m, r.pose.y_m, r.pose.theta_rad});
}

void Autonomy::GraphOptimisation(MonotonicTime now) {
    (void)now;
    const estimation::slam::OptimisationResult r = slam_.OptimiseIfPending();
    if (r.ran && r.rebuilding) {
        log_->Log(hal::LogLevel::kInfo, "slam",
                  "loop closure: pose graph optimised (chi2 %.3g -> %.3g), maps rebuilt over "
                  "the next revolutions",
                  r.summary.chi2_initial, r.summary.chi2_final);
    }
    // The pose, the EKF and the maps move only when the rebuilt maps take effect.
    if (!r.applied) return;
    log_->Log(hal::LogLevel::kInfo, "slam",
              "loop closure applied: pose graph optimised (chi2 %.3g -> %.3g, %d keyframes, "
              "largest shift %.2f m)",
              r.summary.chi2_initial, r.summary.chi2_final, r.keyframes_regenerated,
              r.largest_vertex_shift_m);
    if (slam_.params().prior_in_map_frame && !slam_.trajectory().empty()) {
        // The EKF jumps with the optimised graph (a near-exact measurement).
        correction_queue_.TryPush({slam_.pose(), 1e-8 * Eigen::Matrix3d::Identity(),
                                   slam_.trajectory().back().stamp});
    }
    map_state_.map_from_odom = Iso(slam_.map_from_odom());
    map_state_.revision = slam_.map_revision();
    map_slot_control_.Write(map_state_);
    map_slot_mission_.Write(map_state_);
    map_slot_camera_.Write(map_state_);
    published_map_revision_ = map_state_.revision;
    auto raster =
        std::make_shared<const estimation::slam::DrivabilityImage>(slam_.DrivabilityRaster());
    drivability_slot_.Write(raster);
    drivability_slot_control_.Write(raster);
}

// ---------------------------------------------------------------- camera

void Autonomy::Detect(std::size_t camera, MonotonicTime now) {
    (void)now;
    history_slot_camera_.Read(&camera_history_);
    map_slot_camera_.Read(&camera_map_);
    const hal::CameraFrame* frame = rover_->TakeFrame(camera);
    if (frame == nullptr || camera >= cascades_.size()) return;
    if (drivers::camera::ConvertToBgr(*frame, &camera_bgr_) !=
        drivers::camera::ConvertStatus::kOk) {
        return;
    }
    cascades_[camera]->Detect(camera_bgr_, static_cast<int>(camera), camera_models_[camera],
                              &camera_detections_);
    const std::vector<perception::Detection>& detections = camera_detections_;
    if (detections.empty()) return;
    estimation::PoseSample odom;
    if (camera_history_.Query(frame->time, &odom) == estimation::PoseQuery::kEmpty) return;
    const control::PlanarPose pose = MapPose(odom, camera_map_);
    for (const perception::Detection& d : detections) {
        if (d.detection_class == perception::DetectionClass::kBackground) continue;
        if (!std::isfinite(d.range_m) || d.range_m <= 0.0) continue;
        if (d.range_m > config_.perception.max_range_m) continue;
        Sighting s;
        const Eigen::Vector2d body(d.range_m * std::cos(d.bearing_rad),
                                   d.range_m * std::sin(d.bearing_rad));
        s.sighting.time = frame->time;
        s.sighting.position_m = control::ToMap(pose, body);
        s.sighting.class_id = static_cast<int>(d.detection_class);
        s.sighting.probability = d.probability;
        s.observation.time = frame->time;
        s.observation.bearing_rad = d.bearing_rad;
        s.observation.range_m = d.range_m;
        s.observation.probability = d.probability;
        s.observation.class_id = static_cast<int>(d.detection_class);
        s.pose = pose;
        s.record.t_s = ToSeconds(frame->time);
        s.record.camera = rover_->CameraNames()[camera];
        s.record.class_name = perception::ToString(d.detection_class);
        s.record.probability = d.probability;
        s.record.pixel_x = d.centre_px.x();
        s.record.pixel_y = d.centre_px.y();
        s.record.bearing_rad = d.bearing_rad;
        s.record.range_m = d.range_m;
        s.record.map_position_m = s.sighting.position_m;
        sighting_queue_.TryPush(s);
    }
}

// --------------------------------------------------------------- control

control::PlanarPose Autonomy::MapPose(const estimation::PoseSample& odom,
                                      const MapState& map) const {
    const Eigen::Isometry2d o = Iso(PoseOf(odom));
    const Eigen::Isometry2d m = map.map_from_odom * o;
    return {m.translation().x(), m.translation().y(),
            std::atan2(m.linear()(1, 0), m.linear()(0, 0))};
}

void Autonomy::Drive(MonotonicTime now) {
    estimation::EkfState ekf;
    if (ekf_state_slot_.Read(&ekf)) {
        control_ekf_ = ekf;
        control_ekf_valid_ = true;
    }
    map_slot_control_.Read(&control_map_);
    drive_order_slot_.Read(&drive_order_);
    path_slot_.Read(&path_order_);
    drivability_slot_control_.Read(&control_drivability_);
    if (!control_started_) {
        control_started_ = true;
        control_start_ = now;
    }

    estimation::PoseSample odom;
    odom.x_m = control_ekf_.x_m;
    odom.y_m = control_ekf_.y_m;
    odom.yaw_rad = control_ekf_.yaw_rad;
    const control::PlanarPose pose = MapPose(odom, control_map_);
    const double speed = commander_.last_twist().linear_m_s;
    if (control_ekf_valid_ &&
        (!trail_started_ || (pose.Position() - last_trail_point_).norm() >= kTrailStep_m) &&
        trail_queue_.TryPush(pose.Position())) {
        trail_started_ = true;
        last_trail_point_ = pose.Position();
    }

    // Re-detections for the approach, each with the pose it was seen from.
    ServoObservationAt obs;
    while (observation_queue_.TryPop(&obs)) {
        if (servo_.state() == control::ServoState::kApproaching) {
            servo_.Observe(obs.observation, obs.pose);
        }
    }

    DriveStatus status;
    control::Twist twist;
    switch (drive_order_.mode) {
        case DriveMode::kStop:
            break;
        case DriveMode::kFollowCoverage: {
            if (path_order_.path && path_order_.revision != applied_path_revision_) {
                coverage_tracker_.SetPath(*path_order_.path);
                applied_path_revision_ = path_order_.revision;
            }
            if (adaptive_cruise_) {
                const double elapsed_s = ToSeconds(now - control_start_);
                const double way_home_s = pose.Position().norm() / return_speed_m_s_;
                const double left_s = time_budget_s_ - elapsed_s - way_home_s - return_margin_s_;
                const double remaining_m =
                    coverage_tracker_.length_m() - coverage_tracker_.progress_m();
                coverage_tracker_.SetCruiseSpeed(
                    control::CruiseSpeedFor(cruise_policy_, remaining_m, left_s));
            }
            if (back_off_.Active(pose.Position(), now)) {
                twist = back_off_.Command();
            } else if (coverage_tracker_.has_path()) {
                const control::TrackerOutput out = coverage_tracker_.Update(pose, speed);
                twist = out.twist;
                status.coverage_arrived = out.state == control::TrackerState::kArrived;
                status.coverage_tracker = out.state;
            }
            break;
        }
        case DriveMode::kServo: {
            if (drive_order_.servo_revision != applied_servo_revision_ &&
                drive_order_.servo_start) {
                applied_servo_revision_ = drive_order_.servo_revision;
                servo_.Reset();
                control::ServoObservation first;
                first.time = drive_order_.servo_start->time;
                // The mission gives the sighting in the map frame: start from
                // the current pose with the equivalent bearing and range.
                const Eigen::Vector2d body =
                    control::ToBody(pose, drive_order_.servo_start->position_m);
                first.bearing_rad = std::atan2(body.y(), body.x());
                first.range_m = body.norm();
                first.probability = drive_order_.servo_start->probability;
                first.class_id = drive_order_.servo_start->class_id;
                servo_.Start(first, pose, now);
            }
            if (servo_.state() == control::ServoState::kApproaching &&
                back_off_.Active(pose.Position(), now)) {
                // A sighting right after a stall or a blocked approach: back off from what
                // held the rover first (it stood there and was judged blocked again at once).
                twist = back_off_.Command();
                status.servo = ServoOutcome::kTracking;
                break;
            }
            const bool was_approaching = servo_.state() == control::ServoState::kApproaching;
            const control::ServoOutput out = servo_.Update(pose, now);
            twist = out.twist;
            status.servo_target = out.target;
            const bool blocked = out.state == control::ServoState::kGaveUp &&
                                 out.give_up == control::ServoGiveUp::kBlocked;
            if (blocked && was_approaching) {
                // As a stall on the coverage path: what held the rover is marked for the
                // planner, and the rover backs off before it drives on.
                MarkStall(pose, now, "approach blocked");
            }
            switch (out.state) {
                case control::ServoState::kApproaching:
                    status.servo = ServoOutcome::kTracking;
                    break;
                case control::ServoState::kArrived:
                    status.servo = ServoOutcome::kArrived;
                    break;
                case control::ServoState::kGaveUp:
                    status.servo = blocked ? ServoOutcome::kBlocked : ServoOutcome::kGaveUp;
                    break;
                default:
                    status.servo = ServoOutcome::kNone;
            }
            break;
        }
        case DriveMode::kGoHome: {
            if (back_off_.Active(pose.Position(), now)) {
                twist = back_off_.Command();
                home_planned_ = false;  // planned anew round the stall place
                break;
            }
            if (!home_planned_) RequestHomePath(pose, now);
            if (home_path_pending_) {
                HomePath reply;
                const control::PlanarPose home{0.0, 0.0, 0.0};
                if (home_path_slot_.Read(&reply) && reply.sequence == home_request_sequence_ &&
                    reply.path && reply.path->size() >= 2) {
                    home_path_pending_ = false;
                    go_home_.SetPath(*reply.path, home);
                } else if (now - home_request_time_ >= FromSeconds(kHomePlanTimeout_s)) {
                    home_path_pending_ = false;
                    go_home_.SetPath({pose.Position(), control::Point(0.0, 0.0)}, home);
                } else {
                    break;  // stopped until the way home is planned
                }
            }
            if (adaptive_cruise_) {
                // The cruise speed while time is plentiful ("area covered" early), up to the
                // limit when the budget sent the rover home; the margin stays in hand.
                const double elapsed_s = ToSeconds(now - control_start_);
                const double left_s = time_budget_s_ - elapsed_s - return_margin_s_;
                const control::PathTracker& t = go_home_.tracker();
                go_home_.SetCruiseSpeed(control::CruiseSpeedFor(
                    cruise_policy_, std::max(0.0, t.length_m() - t.progress_m()), left_s));
            }
            const control::DriveToPoseOutput out = go_home_.Update(pose, speed);
            twist = out.twist;
            status.home_reached = out.state == control::DriveToPoseState::kArrived ||
                                  (pose.Position().norm() < kHomeTolerance_m &&
                                   std::abs(speed) < 0.05);
            break;
        }
    }
    if (drive_order_.mode != DriveMode::kGoHome) home_planned_ = false;

    // Stall watch while following the coverage path or driving home (the
    // servo has its own time-out).
    const bool watched = drive_order_.mode == DriveMode::kFollowCoverage ||
                         drive_order_.mode == DriveMode::kGoHome;
    const bool driving = watched && !back_off_.Pending(now) && std::abs(speed) >= kStallSpeed_m_s;
    // Judged per window of kStallTime_s: the net move against what the wheels
    // were told to drive. An anchor reset on every 0.3 m excursion never fired
    // on nsrrc while the rover stood stuck for 520 s at 2 m/s, because the map
    // pose sawtoothed (odometry ahead, SLAM pulling back) by more than that.
    bool stalled = false;
    if (!driving) {
        stall_watch_.Reset(pose.Position(), now);
    } else {
        stalled = stall_watch_.Step(pose.Position(), std::abs(speed) * kControlPeriod_s, now);
    }
    if (stalled) MarkStall(pose, now, "stalled");

    control::WheelCommand command = commander_.Step(twist, kControlPeriod_s);
    const RoverStatus& rs = rover_->status();
    control::SafetyInputs si;
    si.last_lidar = LastSeen(rs.lidar);
    si.last_imu = LastSeen(rs.imu);
    si.last_motor_feedback = rover_->OldestWheelFeedback();
    si.can_bus_off = rover_->BusState() == hal::CanBusState::kBusOff;
    si.motor_fault = rover_->AnyWheelFault();
    command = safety_.Gate(si, now, command, &commander_);
    rover_->SetWheelSpeeds(command.Left(), command.Right());

    status.safety_allowed = safety_.last_decision().allowed;
    status.speed_m_s = commander_.last_twist().linear_m_s;
    status.angular_rad_s = commander_.last_twist().angular_rad_s;
    status.coverage_progress_m = coverage_tracker_.progress_m();
    status.coverage_length_m = coverage_tracker_.length_m();
    status.coverage_path_revision = applied_path_revision_;
    status.pose = pose;
    drive_status_slot_.Write(status);
    drive_status_bg_slot_.Write(status);
}

void Autonomy::MarkStall(const control::PlanarPose& pose, MonotonicTime now, const char* what) {
    const StallMark mark = MarkForStall(pose, stall_positions_);
    if (stall_positions_.size() < kMaxBlockedPlaces) stall_positions_.push_back(pose.Position());
    blocked_queue_.TryPush(mark);
    back_off_.Start(pose.Position(), mark.earlier_stalls, now);
    commander_.Stop();  // the wheels spin against what holds the rover: no ramp to wait for
    ++stalls_;
    log_->Log(hal::LogLevel::kWarning, "drive",
              "%s at (%.1f, %.1f) m: backing off %.1f m, %.1f m round (%.1f, %.1f) m marked "
              "blocked (%d stalls here before)",
              what, pose.x_m, pose.y_m, back_off_.distance_m(), mark.radius_m, mark.centre_m.x(),
              mark.centre_m.y(), mark.earlier_stalls);
}

void Autonomy::OnOtherCanFrame(const hal::CanFrame& frame) {
    if (auto reply = drivers::collector::ParseReply(frame)) collect_replies_.TryPush(*reply);
}

// --------------------------------------------------------------- mission

void Autonomy::MissionStep(MonotonicTime now) {
    drive_status_slot_.Read(&mission_drive_);
    ekf_state_slot2_.Read(&mission_ekf_);
    map_slot_mission_.Read(&mission_map_);
    coverage_done_slot_.Read(&coverage_done_);

    drivers::collector::CollectReply reply;
    while (collect_replies_.TryPop(&reply)) {
        if (reply.sequence != static_cast<std::uint8_t>(collect_sequence_ - 1)) continue;
        collect_outcome_ = reply.result == drivers::collector::CollectResult::kCollected
                               ? CollectOutcome::kCollected
                               : CollectOutcome::kFailed;
        log_->Log(hal::LogLevel::kInfo, "collector", "%s",
                  drivers::collector::ToString(reply.result));
    }

    estimation::PoseSample odom;
    odom.x_m = mission_ekf_.x_m;
    odom.y_m = mission_ekf_.y_m;
    odom.yaw_rad = mission_ekf_.yaw_rad;
    const control::PlanarPose pose = MapPose(odom, mission_map_);

    MissionInputs in;
    in.now = now;
    in.streams_ready = mission_drive_.safety_allowed;
    in.healthy = mission_drive_.safety_allowed;
    in.coverage_done = coverage_done_;
    in.position_m = pose.Position();
    in.servo = mission_drive_.servo;
    in.collect = collect_outcome_;
    in.distance_home_m = pose.Position().norm();
    in.home_reached = mission_drive_.home_reached;
    in.stopped = std::abs(mission_drive_.speed_m_s) < 0.01 &&
                 std::abs(mission_drive_.angular_rad_s) < 0.01;
    Sighting s;
    while (sighting_queue_.TryPop(&s)) {
        in.sightings.push_back(s.sighting);
        if (detections_.size() < 100000) detections_.push_back(s.record);
        if (state_machine_.state() == MissionState::kApproach) {
            observation_queue_.TryPush({s.observation, s.pose});
        }
    }
    if (now - last_drive_log_ >= FromSeconds(5.0)) {
        last_drive_log_ = now;
        log_->Log(hal::LogLevel::kDebug, "drive",
                  "%s, tracker %s at %.1f of %.1f m (path %llu), %.2f m/s, %.2f rad/s, gate %s",
                  ToString(state_machine_.state()),
                  control::ToString(mission_drive_.coverage_tracker),
                  mission_drive_.coverage_progress_m, mission_drive_.coverage_length_m,
                  static_cast<unsigned long long>(mission_drive_.coverage_path_revision),
                  mission_drive_.speed_m_s, mission_drive_.angular_rad_s,
                  mission_drive_.safety_allowed ? "open" : "closed");
    }
    const MissionState before = state_machine_.state();
    const MissionCommand cmd = state_machine_.Step(in);
    if (state_machine_.state() != before) {
        const MissionEvent& e = state_machine_.events().back();
        log_->Log(hal::LogLevel::kInfo, "mission", "%s -> %s: %s", ToString(e.from),
                  ToString(e.to), e.reason.c_str());
    }
    DriveOrder order;
    order.mode = cmd.drive;
    if (cmd.start_servo && cmd.servo_target) {
        ++servo_revision_;
        order.servo_start = cmd.servo_target;
    } else {
        order.servo_start = cmd.servo_target;
    }
    order.servo_revision = servo_revision_;
    drive_order_slot_.Write(order);
    if (cmd.request_collect) {
        drivers::collector::CollectRequest request;
        request.sequence = collect_sequence_++;
        rover_->QueueCanFrame(drivers::collector::BuildRequest(request));
        collect_outcome_ = CollectOutcome::kPending;
    }
    if (cmd.state != MissionState::kCollect) collect_outcome_ = CollectOutcome::kNone;
    if ((cmd.state == MissionState::kDone || cmd.state == MissionState::kAborted) && !finished_) {
        finished_ = true;
        rover_->RequestStop();
    }

    // The run record: pose traces and, with ground truth, coverage and error.
    if (!trace_started_ || now - last_trace_ >= FromSeconds(kTracePeriod_s)) {
        trace_started_ = true;
        last_trace_ = now;
        const double t = ToSeconds(now);
        mission_estimate_trace_.push_back({t, pose.x_m, pose.y_m, pose.yaw_rad});
        if (options_.truth) {
            const StampedPose truth = options_.truth->PoseAt(now);
            truth_trace_.push_back(truth);
            error_trace_.push_back(
                {t, std::hypot(truth.x_m - pose.x_m, truth.y_m - pose.y_m)});
        }
    }
    if (options_.truth && !coverage_.empty()) {
        const StampedPose truth = options_.truth->PoseAt(now);
        coverage_.Observe(truth.x_m, truth.y_m, truth.yaw_rad);
        if (coverage_trace_.empty() || ToSeconds(now) - coverage_trace_.back().t_s >= 1.0) {
            coverage_trace_.push_back({ToSeconds(now), coverage_.camera_pct()});
        }
    }
}

// ------------------------------------------------------------ background

planning::OccupancyGrid Autonomy::PlanningGrid(
    const estimation::slam::DrivabilityImage& raster) const {
    // Unknown counts as drivable: the rover explores it, and the lidar sees
    // obstacles long before the rover reaches them (replanning takes them in).
    planning::OccupancyGrid grid;
    grid.resolution_m = raster.resolution_m;
    grid.origin_m = planning::Point(raster.origin_x_m, raster.origin_y_m);
    const std::uint8_t occupied = slam_.params().drivability.occupied_value;
    cv::compare(raster.image, occupied, grid.free, cv::CMP_NE);
    return grid;
}

namespace {

// The stretch of `path` between arc lengths s0 and s1.
std::vector<Eigen::Vector2d> Subpath(const std::vector<Eigen::Vector2d>& path, double s0,
                                     double s1) {
    std::vector<Eigen::Vector2d> out;
    double s = 0.0;
    for (std::size_t i = 0; i + 1 < path.size(); ++i) {
        const double len = (path[i + 1] - path[i]).norm();
        const double a = s, b = s + len;
        if (b >= s0 && a <= s1 && len > 0.0) {
            const double u0 = std::clamp((s0 - a) / len, 0.0, 1.0);
            const double u1 = std::clamp((s1 - a) / len, 0.0, 1.0);
            const Eigen::Vector2d p0 = path[i] + u0 * (path[i + 1] - path[i]);
            const Eigen::Vector2d p1 = path[i] + u1 * (path[i + 1] - path[i]);
            if (out.empty() || (out.back() - p0).norm() > 1e-6) out.push_back(p0);
            if ((out.back() - p1).norm() > 1e-6) out.push_back(p1);
        }
        s = b;
    }
    return out;
}

double Length(const std::vector<Eigen::Vector2d>& path) {
    double s = 0.0;
    for (std::size_t i = 1; i < path.size(); ++i) s += (path[i] - path[i - 1]).norm();
    return s;
}

void Append(std::vector<Eigen::Vector2d>* path, const std::vector<planning::Point>& points) {
    for (const auto& p : points) {
        if (path->empty() || (path->back() - p).norm() > 1e-6) path->push_back(p);
    }
}

}  // namespace

void Autonomy::RequestHomePath(const control::PlanarPose& pose, MonotonicTime now) {
    home_planned_ = true;
    home_path_pending_ = true;
    home_request_time_ = now;
    home_request_slot_.Write(HomeRequest{++home_request_sequence_, pose.Position()});
}

planning::OccupancyGrid Autonomy::DrivableSpace(const planning::OccupancyGrid& grid) const {
    planning::OccupancyGrid cspace = planning::ConfigurationSpace(grid, cspace_config_);
    planning::OpenDrivenTrail(driven_trail_, kTrailMaxStep_m, &cspace);
    return cspace;
}

void Autonomy::PlanHomeIfAsked() {
    HomeRequest request;
    if (!home_request_slot_.Read(&request)) return;
    const Eigen::Vector2d home = Eigen::Vector2d::Zero();
    std::vector<Eigen::Vector2d> path;
    if (latest_raster_) {
        planning::OccupancyGrid grid = PlanningGrid(*latest_raster_);
        MarkBlocked(blocked_places_, &grid);
        // In the configuration space: a path on the bare grid grazes
        // obstacles the rover's body cannot pass. The driven trail is open,
        // so the gaps the rover came through stay open.
        const planning::OccupancyGrid cspace = DrivableSpace(grid);
        if (auto route = planning::GridAStar(cspace, request.from_m, home)) path = *route;
    }
    if (path.size() < 2) {
        log_->Log(hal::LogLevel::kWarning, "planning",
                  "no planned way home from (%.1f, %.1f): driving straight", request.from_m.x(),
                  request.from_m.y());
        path = {request.from_m, home};
    } else {
        log_->Log(hal::LogLevel::kInfo, "planning", "way home: %zu waypoints, %.0f m",
                  path.size(), Length(path));
    }
    home_path_slot_.Write(
        HomePath{request.sequence, std::make_shared<const std::vector<Eigen::Vector2d>>(path)});
}

void Autonomy::MarkBlocked(const std::vector<StallMark>& places, planning::OccupancyGrid* grid) {
    for (const StallMark& p : places) {
        const Eigen::Vector2d cell = (p.centre_m - grid->origin_m) / grid->resolution_m;
        cv::circle(grid->free, cv::Point(static_cast<int>(cell.x()), static_cast<int>(cell.y())),
                   static_cast<int>(std::ceil(p.radius_m / grid->resolution_m)), cv::Scalar(0),
                   cv::FILLED);
    }
}

planning::OccupancyGrid Autonomy::PlanningGridWithBoundary(
    const estimation::slam::DrivabilityImage& raster) const {
    planning::OccupancyGrid map = PlanningGrid(raster);
    if (!boundary_ring_) {
        MarkBlocked(blocked_places_, &map);
        return map;
    }
    // The boundary reaches beyond what the lidar has seen: the grid covers
    // both, unseen cells drivable.
    const Eigen::Vector2d margin(2.0, 2.0);
    const Eigen::Vector2d lo = map.origin_m.cwiseMin(boundary_box_.min - margin);
    const Eigen::Vector2d hi =
        (map.origin_m + map.resolution_m * Eigen::Vector2d(map.free.cols, map.free.rows))
            .cwiseMax(boundary_box_.max + margin);
    const double res = map.resolution_m;
    const int dc = static_cast<int>(std::ceil((map.origin_m.x() - lo.x()) / res));
    const int dr = static_cast<int>(std::ceil((map.origin_m.y() - lo.y()) / res));
    planning::OccupancyGrid grid;
    grid.resolution_m = res;
    grid.origin_m = map.origin_m - res * Eigen::Vector2d(dc, dr);
    const int cols = static_cast<int>(std::ceil((hi.x() - grid.origin_m.x()) / res));
    const int rows = static_cast<int>(std::ceil((hi.y() - grid.origin_m.y()) / res));
    grid.free = cv::Mat(rows, cols, CV_8UC1, cv::Scalar(255));
    map.free.copyTo(grid.free(cv::Rect(dc, dr, map.free.cols, map.free.rows)));
    MarkBlocked(blocked_places_, &grid);
    return grid;
}

void Autonomy::Replanning(MonotonicTime now) {
    std::shared_ptr<const estimation::slam::DrivabilityImage> raster;
    if (drivability_slot_.Read(&raster)) latest_raster_ = raster;
    drive_status_bg_slot_.Read(&background_drive_);
    Eigen::Vector2d point;
    while (trail_queue_.TryPop(&point)) driven_trail_.push_back(point);
    StallMark mark;
    while (blocked_queue_.TryPop(&mark)) {
        if (blocked_places_.size() < kMaxBlockedPlaces) blocked_places_.push_back(mark);
        replan_now_ = true;
    }
    PlanHomeIfAsked();

    if (!options_.scripted_path.empty()) {
        if (path_revision_ == 0) {
            published_path_ = options_.scripted_path;
            planned_once_ = true;
            path_revision_ = 1;
            PathOrder order;
            order.path = std::make_shared<const std::vector<Eigen::Vector2d>>(published_path_);
            order.revision = path_revision_;
            path_slot_.Write(order);
            log_->Log(hal::LogLevel::kInfo, "planning", "scripted path: %zu waypoints, %.0f m",
                      published_path_.size(), Length(published_path_));
        } else if (replan_now_ && latest_raster_ &&
                   background_drive_.coverage_path_revision == path_revision_) {
            // A stall on the script: the rest of it driven round what blocked the rover. A
            // scripted path is fixed in the map frame, so where that frame has drifted it can
            // run through an obstacle; without the detour the rover ran into the same one
            // until the time ran out (the odometry-only ablation of the SLAM bench, 186
            // stalls at one tree).
            replan_now_ = false;
            planning::OccupancyGrid grid = PlanningGridWithBoundary(*latest_raster_);
            const planning::OccupancyGrid cspace = DrivableSpace(grid);
            planning::PathRepairStats stats;
            published_path_ = planning::DetourObstacles(
                cspace,
                Subpath(published_path_, background_drive_.coverage_progress_m,
                        Length(published_path_)),
                replanner_.config().repair, &stats);
            ++path_revision_;
            ++replans_;
            PathOrder order;
            order.path = std::make_shared<const std::vector<Eigen::Vector2d>>(published_path_);
            order.revision = path_revision_;
            path_slot_.Write(order);
            log_->Log(hal::LogLevel::kInfo, "planning",
                      "scripted path after a stall: %d detours, %d stretches kept blocked, %.0f m "
                      "left",
                      stats.detours, stats.unrepaired, Length(published_path_));
        } else if (background_drive_.coverage_path_revision == path_revision_ &&
                   background_drive_.coverage_arrived) {
            coverage_done_slot_.Write(true);
        }
        return;
    }

    // Sector bookkeeping: the tracker's progress along the path we published.
    while (background_drive_.coverage_path_revision == path_revision_ && path_revision_ > 0 &&
           !sector_end_m_.empty() &&
           background_drive_.coverage_progress_m >= sector_end_m_.front() - 0.5) {
        replanner_.CompleteCurrentSector();
        sector_end_m_.erase(sector_end_m_.begin());
    }
    const bool progress_known = background_drive_.coverage_path_revision == path_revision_;
    if (planned_once_ && replanner_.Done() && !replan_now_) {
        coverage_done_slot_.Write(true);
        return;
    }
    if (!latest_raster_) return;
    if (!replan_now_) {
        if (latest_raster_ == planned_raster_) return;
        if (planned_once_ && now - last_plan_ < FromSeconds(config_.planning.replan_period_s)) {
            return;
        }
        if (planned_once_ && !progress_known) return;  // the last path is not being driven yet
    }
    const bool after_stall = replan_now_;
    replan_now_ = false;

    const planning::OccupancyGrid grid = PlanningGridWithBoundary(*latest_raster_);
    const planning::Point position = background_drive_.pose.Position();
    replanner_.Update(grid, boundary_ring_, position, Eigen::Isometry2d::Identity(),
                      driven_trail_);
    planned_raster_ = latest_raster_;
    last_plan_ = now;
    ++replans_;

    // The sector being swept stays as it is: the rest of its stretch of the
    // old path, driven round what the map (or a stall) has blocked since,
    // then the new plan's following sectors.
    std::vector<Eigen::Vector2d> path;
    std::vector<double> ends;
    std::size_t first = replanner_.current();
    if (planned_once_ && progress_known && !sector_end_m_.empty()) {
        planning::PathRepairStats kept;
        path = planning::DetourObstacles(
            replanner_.configuration_space(),
            Subpath(published_path_, background_drive_.coverage_progress_m, sector_end_m_.front()),
            replanner_.config().repair, &kept);
        if (kept.unrepaired == 0 || !after_stall) {
            ends.push_back(Length(path));
            ++first;
        } else {
            // No detour reaches past what the stalls marked: kept, the rest of the sector
            // would run the rover into it again after every back-off. Its area is planned
            // again, round the marks, from here. (Only after a stall: a periodic replan that
            // dropped the sector each time would sweep its start again without end.)
            log_->Log(hal::LogLevel::kInfo, "planning",
                      "the sector in progress is blocked past (%.1f, %.1f) m (%d stretches no "
                      "detour reaches): planned again from here",
                      position.x(), position.y(), kept.unrepaired);
            path.clear();
            replanner_.AbandonCurrentSector();
            replanner_.Update(grid, boundary_ring_, position, Eigen::Isometry2d::Identity(),
                              driven_trail_);
            first = replanner_.current();
        }
    }
    const auto& plan = replanner_.plan();
    last_sectors_.clear();
    for (std::size_t k = 0; k < plan.size(); ++k) {
        std::vector<Eigen::Vector2d> ring(plan[k].sector.begin(), plan[k].sector.end());
        last_sectors_.push_back(ring);
        if (k < first) continue;
        Append(&path, plan[k].transit);
        Append(&path, plan[k].sweep);
        ends.push_back(Length(path));
    }
    planned_once_ = true;
    published_path_ = path;
    sector_end_m_ = ends;
    ++path_revision_;
    PathOrder order;
    order.path = std::make_shared<const std::vector<Eigen::Vector2d>>(path);
    order.revision = path_revision_;
    order.done = path.empty();
    path_slot_.Write(order);
    log_->Log(hal::LogLevel::kInfo, "planning",
              "plan %" PRIu64 ": %zu sectors, %.0f m of path, pitch %.2f m, %d regions "
              "(%.0f m2) out of reach",
              path_revision_, plan.size() - replanner_.current(), Length(path), sweep_pitch_m_,
              replanner_.stats().unreachable_regions, replanner_.stats().unreachable_area_m2);
    if (path.empty()) coverage_done_slot_.Write(true);
}

// ------------------------------------------------------------- record

RunRecord Autonomy::Record() const {
    RunRecord r;
    r.final_state = state_machine_.state();
    r.return_reason = state_machine_.return_reason();
    r.events = state_machine_.events();
    r.collected = state_machine_.collected();
    r.given_up = state_machine_.given_up();
    r.estimate = estimate_trace_.empty() ? mission_estimate_trace_ : estimate_trace_;
    r.truth = truth_trace_;
    r.detections = detections_;
    r.coverage_pct = coverage_trace_;
    r.coverage_pitch_disc_pct = coverage_.pitch_disc_pct();
    r.localisation_error_m = error_trace_;
    r.boundary = options_.boundary;
    r.sectors = last_sectors_;
    r.planned_path = published_path_;
    r.keyframes = keyframes_;
    r.loop_closures = static_cast<std::uint64_t>(slam_.loop_closures());
    {
        // Keyframe ids are increasing; a chain edge carries the chain's weaker information.
        const auto& keyframes = slam_.keyframes();
        const auto& kp = slam_.params().keyframes;
        const double icp_information_xy = 1.0 / (kp.edge_sigma_xy_m * kp.edge_sigma_xy_m);
        const auto stamp_of = [&](std::int64_t id) -> std::optional<double> {
            const auto it = std::lower_bound(
                keyframes.begin(), keyframes.end(), id,
                [](const estimation::slam::Keyframe& kf, std::int64_t v) { return kf.id < v; });
            if (it == keyframes.end() || it->id != id) return std::nullopt;
            return ToSeconds(it->scan.stamp);
        };
        for (const auto& e : slam_.pose_graph().edges()) {
            const auto from = stamp_of(e.from), to = stamp_of(e.to);
            if (!from || !to) continue;
            GraphEdgeRecord g;
            g.from_t_s = *from;
            g.to_t_s = *to;
            g.x_m = e.measurement.x_m;
            g.y_m = e.measurement.y_m;
            g.theta_rad = e.measurement.theta_rad;
            g.kind = e.information(0, 0) < 0.5 * icp_information_xy ? GraphEdgeKind::kChain
                     : e.to == e.from + 1                             ? GraphEdgeKind::kSequential
                                                                      : GraphEdgeKind::kLoop;
            r.graph_edges.push_back(g);
        }
    }
    r.replans = replans_;
    r.stalls = stalls_;
    r.wheel_slip_revolutions = slam_.wheel_slip_revolutions();
    r.imu_holds = ekf_.counters().holds;
    if (options_.truth) r.true_samples = options_.truth->Samples();
    const estimation::slam::DrivabilityImage raster = slam_.DrivabilityRaster();
    if (!raster.image.empty()) {
        const auto& p = slam_.params().drivability;
        cv::Mat picture(raster.image.size(), CV_8UC1, cv::Scalar(127));
        picture.setTo(0, raster.image == p.occupied_value);
        picture.setTo(200, raster.image == p.overhang_value);
        picture.setTo(255, raster.image == p.free_value);
        r.drivability = picture;
        r.drivability_resolution_m = raster.resolution_m;
        r.drivability_origin_m = Eigen::Vector2d(raster.origin_x_m, raster.origin_y_m);
        if (!coverage_.empty()) {
            // A true obstacle within 1 m: two map cells, more than the map's drift.
            constexpr double kTrueObstacleMargin_m = 1.0;
            const MapObstacleScore score =
                coverage_.ScoreObstacles(raster.image == p.occupied_value, raster.resolution_m,
                                         r.drivability_origin_m, kTrueObstacleMargin_m);
            r.false_obstacle_m2 = score.false_obstacle_m2;
            r.false_obstacle_pct = score.false_obstacle_pct;
        }
    }
    return r;
}

std::string Autonomy::DrivabilityPgm() const {
    return estimation::slam::DrivabilityPgm(slam_.DrivabilityRaster());
}

std::string Autonomy::DrivabilityYaml(const std::string& pgm_name) const {
    return estimation::slam::DrivabilityYaml(slam_.DrivabilityRaster(), pgm_name,
                                             slam_.params().drivability);
}

std::string Autonomy::PoseGraphG2o() const {
    return estimation::FormatG2o(slam_.pose_graph());
}

}  // namespace forager::mission
