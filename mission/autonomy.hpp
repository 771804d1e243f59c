#pragma once
// The rover's autonomy on the static schedule: the modules wired output to
// input (ARCHITECTURE.md "Data flow"), each step in the rate group the table
// gives it.
//
//   fast 10 ms       ekf            IMU samples and wheel speeds -> EKF predict/update,
//                                   pose history published
//   control 20 ms    drive          map pose -> path tracker / visual servo / drive home
//                                   -> drive kinematics -> safety gate -> wheel speeds
//   lidar 100 ms     local_mapping  scan + pose history -> deskewed, labelled cloud
//                    global_mapping CC-ICP registration, keyframes, maps (SPC-SLAM)
//                    graph_optimisation  after a loop closure: optimise, regenerate
//   camera 66 ms     detect_<name>  frame -> detection cascade -> sightings
//   mission 100 ms   mission        state machine, detections into the map frame,
//                                   collector, run record
//   background 1 s   replanning     drivability map -> coverage replanner -> path
//
// Frames: the EKF runs in its odometry frame (started at the mission start
// pose); SPC-SLAM estimates map_from_odom; everything above (paths, targets,
// samples, the report) is in the map frame = the odometry frame at start, so
// a pose in the map frame is map_from_odom * odometry pose.
//
// Between rate groups data moves only through latest-value slots and
// single-producer queues (nothing blocks a faster loop on a slower one); on
// the sim and mock backends all groups run on one thread on virtual time.

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "control/kinematics/drive_kinematics.hpp"
#include "control/safety/safety_supervisor.hpp"
#include "control/servo/visual_servo.hpp"
#include "control/tracking/back_off.hpp"
#include "control/tracking/cruise_policy.hpp"
#include "control/tracking/drive_to_pose.hpp"
#include "control/tracking/path_tracker.hpp"
#include "control/tracking/progress_watch.hpp"
#include "drivers/camera/camera_model.hpp"
#include "drivers/collector/collector_protocol.hpp"
#include "estimation/ekf/ekf.hpp"
#include "estimation/ground/local_mapper.hpp"
#include "estimation/slam/spc_slam.hpp"
#include "hal/latest_value.hpp"
#include "hal/log.hpp"
#include "hal/schedule.hpp"
#include "hal/spsc_queue.hpp"
#include "mission/config/rover_config.hpp"
#include "mission/coverage_score.hpp"
#include "mission/mission_state_machine.hpp"
#include "mission/rover.hpp"
#include "mission/run_report.hpp"
#include "mission/stall_marks.hpp"
#include "perception/cascade.hpp"
#include "planning/polygons/polygon.hpp"
#include "planning/replanning/coverage_replanner.hpp"

namespace forager::mission {

// What the simulator knows and the rover does not, for scoring the run.
// The rover's code never reads it; only the run record does.
struct GroundTruthSource {
    virtual ~GroundTruthSource() = default;
    // Rover pose in the map frame (the world start pose's frame) at time t.
    virtual StampedPose PoseAt(MonotonicTime t) const = 0;
    virtual std::vector<TrueSample> Samples() const = 0;
    // Free (drivable) cells inside the boundary, map frame, for coverage.
    virtual planning::OccupancyGrid FreeSpace(double resolution_m) const = 0;
};

struct AutonomyOptions {
    std::vector<Eigen::Vector2d> boundary;  // governing boundary, map frame; empty: map only
    const GroundTruthSource* truth = nullptr;
    int expected_samples = 10;
    double sweep_pitch_m = 0.0;  // 0: from the cameras' ground footprint (SweepPitchFromCameras)
    // Map-frame waypoints driven instead of the coverage plan (benchmarks, field tests of the
    // estimation): published once by the replanning task; driven to its end, the area counts
    // as covered and the mission returns home. Empty: the coverage planner decides.
    std::vector<Eigen::Vector2d> scripted_path;
    // Replaces the SPC-SLAM parameters the configuration gives (benchmarks: ablations, the
    // EKF correction mode SpcSlamParams::prior_in_map_frame).
    std::optional<estimation::slam::SpcSlamParams> slam;
};

// The SPC-SLAM parameters the configuration's slam.* section gives (the rest at the
// estimation defaults): what Autonomy runs unless AutonomyOptions::slam replaces them.
estimation::slam::SpcSlamParams SlamParamsFromConfig(const RoverConfig& config);

// The sweep pitch from the cameras (the paper's section 5.2 trade-off): the
// lateral width of the ground the cameras see between min and max detection
// range, times an overlap factor so neighbouring sweeps overlap.
double SweepPitchFromCameras(const std::vector<drivers::camera::CameraModel>& cameras,
                             double max_detection_range_m, double overlap);

class Autonomy final : public RoverListener {
  public:
    Autonomy(const RoverConfig& config, const AutonomyOptions& options, Rover* rover,
             hal::Logger* log);
    ~Autonomy() override;

    // Loads the detector models; the message names the file that failed.
    hal::Status Open();
    void BindTasks(hal::Schedule* schedule);

    // The mission is over (home, or aborted): the run may end.
    bool Finished() const { return finished_; }
    const MissionStateMachine& state_machine() const { return state_machine_; }
    // The run record so far (pose traces, detections, maps, events). Call
    // after the schedule stopped.
    RunRecord Record() const;
    // Files of the estimation (drivability PGM/YAML, pose graph g2o).
    std::string DrivabilityPgm() const;
    std::string DrivabilityYaml(const std::string& pgm_name) const;
    std::string PoseGraphG2o() const;
    double sweep_pitch_m() const { return sweep_pitch_m_; }
    // The lidar group's estimation state, for benchmarks that time its tasks: read only from
    // the lidar group's thread (or after the schedule stopped).
    const estimation::slam::SpcSlam& slam() const { return slam_; }
    const estimation::LocalMapper& local_mapper() const { return local_mapper_; }

    // RoverListener
    void OnImuSample(const drivers::microstrain::ImuSample& sample) override;
    void OnWheelSpeeds(double left_rad_s, double right_rad_s, MonotonicTime time) override;
    void OnOtherCanFrame(const hal::CanFrame& frame) override;

  private:
    struct WheelSpeedSample {
        double left_rad_s = 0.0, right_rad_s = 0.0;
        MonotonicTime time{};
    };
    // From the lidar group to the EKF (SpcSlamParams::prior_in_map_frame): a registered pose.
    struct PoseCorrection {
        estimation::Pose2 pose;  // map frame = the EKF's frame in that mode
        Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity();
        MonotonicTime time{};  // the scan's stamp
    };
    // From the lidar group: the map correction and map revision.
    struct MapState {
        Eigen::Isometry2d map_from_odom = Eigen::Isometry2d::Identity();
        std::uint64_t revision = 0;
        bool valid = false;
    };
    // From the background group: the coverage path.
    struct PathOrder {
        std::shared_ptr<const std::vector<Eigen::Vector2d>> path;
        std::uint64_t revision = 0;
        bool done = false;  // nothing left to cover
    };
    struct HomeRequest {
        std::uint64_t sequence = 0;
        Eigen::Vector2d from_m = Eigen::Vector2d::Zero();  // map frame
    };
    struct HomePath {
        std::uint64_t sequence = 0;  // of the request it answers
        std::shared_ptr<const std::vector<Eigen::Vector2d>> path;
    };
    // From the mission group: what the drive does.
    struct DriveOrder {
        DriveMode mode = DriveMode::kStop;
        std::uint64_t servo_revision = 0;  // a new approach when it changes
        std::optional<SampleSighting> servo_start;
    };
    // From the control group: how the drive is doing.
    struct DriveStatus {
        ServoOutcome servo = ServoOutcome::kNone;
        Eigen::Vector2d servo_target = Eigen::Vector2d::Zero();
        double coverage_progress_m = 0.0;
        double coverage_length_m = 0.0;
        control::TrackerState coverage_tracker = control::TrackerState::kIdle;
        std::uint64_t coverage_path_revision = 0;
        bool coverage_arrived = false;
        bool home_reached = false;
        bool safety_allowed = false;
        double speed_m_s = 0.0;      // commanded, after every limit
        double angular_rad_s = 0.0;
        control::PlanarPose pose;  // map frame
    };
    // A detection as the servo takes it, with the pose it was seen from.
    struct ServoObservationAt {
        control::ServoObservation observation;
        control::PlanarPose pose;
    };
    // A detection placed in the map frame by the camera task.
    struct Sighting {
        SampleSighting sighting;
        control::ServoObservation observation;
        control::PlanarPose pose;  // map frame, at the frame's time
        DetectionRecord record;
    };

    void Ekf(MonotonicTime now);
    void Drive(MonotonicTime now);
    // What held the rover to the planner (a mark that grows where it stalled before), a
    // back-off, and a count.
    void MarkStall(const control::PlanarPose& pose, MonotonicTime now, const char* what);
    void LocalMapping(MonotonicTime now);
    void GlobalMapping(MonotonicTime now);
    void GraphOptimisation(MonotonicTime now);
    void Detect(std::size_t camera, MonotonicTime now);
    void MissionStep(MonotonicTime now);
    void Replanning(MonotonicTime now);

    control::PlanarPose MapPose(const estimation::PoseSample& odom, const MapState& map) const;
    planning::OccupancyGrid PlanningGrid(const estimation::slam::DrivabilityImage& raster) const;
    // Stall places as obstacles in a planning grid.
    static void MarkBlocked(const std::vector<StallMark>& places, planning::OccupancyGrid* grid);
    // The grid grown by the robot radius (the configuration space), with the driven trail
    // open: the gaps the rover came through stay passable.
    planning::OccupancyGrid DrivableSpace(const planning::OccupancyGrid& grid) const;
    // The way home from `pose`: A* in the configuration space of the latest
    // map with the stall places blocked (control group).
    void RequestHomePath(const control::PlanarPose& pose, MonotonicTime now);
    void PlanHomeIfAsked();
    planning::OccupancyGrid PlanningGridWithBoundary(
        const estimation::slam::DrivabilityImage& raster) const;

    const RoverConfig& config_;
    AutonomyOptions options_;
    Rover* rover_;
    hal::Logger* log_;
    double sweep_pitch_m_ = 0.0;
    bool finished_ = false;

    // fast group
    estimation::Ekf ekf_;
    bool ekf_started_ = false;
    bool ekf_held_ = false;  // the EKF's held state last logged
    hal::SpscQueue<WheelSpeedSample, 64> wheel_queue_;  // control -> fast
    hal::SpscQueue<PoseCorrection, 8> correction_queue_;  // lidar -> fast
    hal::LatestValue<estimation::PoseHistory> history_slot_;  // fast -> lidar
    hal::LatestValue<estimation::EkfState> ekf_state_slot_;   // fast -> control, mission
    hal::LatestValue<estimation::EkfState> ekf_state_slot2_;  // fast -> mission

    // lidar group
    estimation::LocalMapper local_mapper_;
    estimation::PoseHistory lidar_history_;
    Eigen::Isometry3d base_from_lidar_ = Eigen::Isometry3d::Identity();
    bool cloud_ready_ = false;
    estimation::slam::SpcSlam slam_;
    MapState map_state_;
    std::uint64_t published_map_revision_ = 0;
    hal::LatestValue<MapState> map_slot_control_;  // lidar -> control
    hal::LatestValue<MapState> map_slot_mission_;  // lidar -> mission
    hal::LatestValue<MapState> map_slot_camera_;   // lidar -> camera
    hal::LatestValue<std::shared_ptr<const estimation::slam::DrivabilityImage>>
        drivability_slot_;  // lidar -> background
    hal::LatestValue<std::shared_ptr<const estimation::slam::DrivabilityImage>>
        drivability_slot_control_;  // lidar -> control (local obstacle check)
    std::vector<StampedPose> estimate_trace_;  // lidar group, one per revolution
    std::uint64_t keyframes_ = 0;

    // camera group
    std::vector<drivers::camera::CameraModel> camera_models_;
    std::vector<std::unique_ptr<perception::DetectionCascade>> cascades_;
    cv::Mat camera_bgr_;
    std::vector<perception::Detection> camera_detections_;
    hal::LatestValue<estimation::PoseHistory> history_slot_camera_;  // fast -> camera
    estimation::PoseHistory camera_history_;
    MapState camera_map_;
    hal::SpscQueue<Sighting, 64> sighting_queue_;  // camera -> mission

    // control group
    control::PathTracker coverage_tracker_;
    control::VisualServo servo_;
    control::DriveToPose go_home_;
    control::DriveCommander commander_;
    control::SafetySupervisor safety_;
    MapState control_map_;
    estimation::EkfState control_ekf_;
    bool control_ekf_valid_ = false;
    DriveOrder drive_order_;
    std::uint64_t applied_servo_revision_ = 0;
    std::uint64_t applied_path_revision_ = 0;
    PathOrder path_order_;
    bool home_planned_ = false;
    std::uint64_t stalls_ = 0;
    std::shared_ptr<const estimation::slam::DrivabilityImage> control_drivability_;
    hal::LatestValue<DriveOrder> drive_order_slot_;  // mission -> control
    hal::LatestValue<PathOrder> path_slot_;          // background -> control
    hal::LatestValue<DriveStatus> drive_status_slot_;  // control -> mission
    hal::LatestValue<DriveStatus> drive_status_bg_slot_;  // control -> background
    hal::SpscQueue<ServoObservationAt, 64> observation_queue_;  // mission -> control
    ServoOutcome last_servo_outcome_ = ServoOutcome::kNone;
    // Stall: the wheels are driven but the map pose does not move (a rock
    // the lidar map missed, a wheel in a hole). The place ahead is marked
    // blocked, the rover backs off, and the coverage path is replanned.
    control::ProgressWatch stall_watch_;  // |commanded speed| against the map pose's move
    control::BackOff back_off_;
    std::vector<Eigen::Vector2d> stall_positions_;  // control task: where the rover stalled
    hal::SpscQueue<StallMark, 8> blocked_queue_;  // control -> background
    // The way home is planned by the background group (a configuration space
    // of the whole map costs more than the control period): the control group
    // asks, stops, and drives the answer.
    hal::LatestValue<HomeRequest> home_request_slot_;  // control -> background
    hal::LatestValue<HomePath> home_path_slot_;        // background -> control
    std::uint64_t home_request_sequence_ = 0;
    bool home_path_pending_ = false;
    MonotonicTime home_request_time_{};
    // Where the rover's centre has been (map frame), one point per
    // kTrailStep_m: drivable for planning whatever the map shows.
    hal::SpscQueue<Eigen::Vector2d, 256> trail_queue_;  // control -> background
    Eigen::Vector2d last_trail_point_ = Eigen::Vector2d::Zero();
    bool trail_started_ = false;
    // Adaptive cruise (mission.adaptive_cruise): coverage speed from the
    // remaining path and the time budget.
    bool adaptive_cruise_ = false;
    control::CruisePolicyParams cruise_policy_;
    double time_budget_s_ = 7200.0;
    double return_margin_s_ = 120.0;
    // The speed the way home is budgeted at (the mission's time-budget rule) and driven at
    // when the clock needs it: the cruise speed, or with adaptive cruise the speed limit less
    // the policy's slack for bends and turns.
    double return_speed_m_s_ = 1.0;
    bool control_started_ = false;
    MonotonicTime control_start_{};
    planning::MapPolygonsConfig cspace_config_;  // robot radius for the way home (immutable)

    // mission group
    MissionStateMachine state_machine_;
    DriveStatus mission_drive_;
    estimation::EkfState mission_ekf_;
    MapState mission_map_;
    std::uint64_t servo_revision_ = 0;
    bool coverage_done_ = false;
    hal::LatestValue<bool> coverage_done_slot_;  // background -> mission
    std::uint8_t collect_sequence_ = 0;
    CollectOutcome collect_outcome_ = CollectOutcome::kNone;
    hal::SpscQueue<drivers::collector::CollectReply, 8> collect_replies_;  // control -> mission
    std::vector<DetectionRecord> detections_;
    std::vector<StampedPose> truth_trace_;
    std::vector<TimeValue> coverage_trace_;
    std::vector<TimeValue> error_trace_;
    std::vector<StampedPose> mission_estimate_trace_;
    MonotonicTime last_trace_{};
    MonotonicTime last_drive_log_{};
    bool trace_started_ = false;
    // Coverage bookkeeping against ground truth (scoring only).
    CoverageScore coverage_;  // against ground truth, when known

    // background group
    planning::CoverageReplanner replanner_;
    std::shared_ptr<const estimation::slam::DrivabilityImage> latest_raster_;
    std::shared_ptr<const estimation::slam::DrivabilityImage> planned_raster_;
    MonotonicTime last_plan_{};
    bool planned_once_ = false;
    std::uint64_t path_revision_ = 0;
    std::vector<Eigen::Vector2d> published_path_;
    std::vector<double> sector_end_m_;  // arc length where each sector's sweep ends
    DriveStatus background_drive_;
    estimation::EkfState background_ekf_;
    MapState background_map_;
    std::vector<std::vector<Eigen::Vector2d>> last_sectors_;
    std::vector<StallMark> blocked_places_;  // map frame, from stalls
    std::vector<Eigen::Vector2d> driven_trail_;    // map frame, from trail_queue_
    bool replan_now_ = false;                     // a stall: replan at once, current sector too
    std::uint64_t replans_ = 0;
    std::optional<planning::Ring> boundary_ring_;
    planning::Box boundary_box_;  // of boundary_ring_, when there is one
};

}  // namespace forager::mission
