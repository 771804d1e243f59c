#pragma once
// The run folder's report: what a mission did, measured against the
// simulator's ground truth where there is one. RunRecord is filled by the
// mission as it runs; the functions here turn it into report.json,
// report.html (with a map picture and time plots), detections.csv, GeoJSON of
// the path driven and TUM trajectories. Writing the files is WriteRunReport's
// job; everything else returns strings or images.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "hal/status.hpp"
#include "mission/mission_state_machine.hpp"

namespace forager::mission {

struct StampedPose {
    double t_s = 0.0;  // mission time: seconds since the schedule started
    double x_m = 0.0, y_m = 0.0, yaw_rad = 0.0;
};

struct DetectionRecord {
    double t_s = 0.0;
    std::string camera;
    std::string class_name;
    double probability = 0.0;
    double pixel_x = 0.0, pixel_y = 0.0;
    double bearing_rad = 0.0, range_m = 0.0;
    Eigen::Vector2d map_position_m = Eigen::Vector2d::Zero();
};

struct TrueSample {
    std::string class_name;
    Eigen::Vector2d position_m = Eigen::Vector2d::Zero();  // map frame (the start pose's frame)
    bool collected = false;
};

struct TimeValue {
    double t_s = 0.0;
    double value = 0.0;
};

struct TaskTiming {
    std::string name;
    double cpu_s = 0.0;
    double max_ms = 0.0;
    std::uint64_t runs = 0;
    std::uint64_t deadline_misses = 0;
};

// A pose-graph edge, to be checked against the truth: when its two keyframes' scans were
// taken, and the measured pose of `to` in `from`'s frame.
enum class GraphEdgeKind : std::uint8_t {
    kSequential,  // CC-ICP between consecutive keyframes
    kLoop,        // CC-ICP to an earlier keyframe (K-nearest or the loop search)
    kChain,       // the tracked poses' motion, where CC-ICP gave no edge to the previous one
};

struct GraphEdgeRecord {
    double from_t_s = 0.0, to_t_s = 0.0;
    double x_m = 0.0, y_m = 0.0, theta_rad = 0.0;
    GraphEdgeKind kind = GraphEdgeKind::kSequential;
};

// Edges of one kind, and how many of them the truth says are wrong.
struct GraphEdgeTally {
    int edges = 0;
    int off_truth = -1;  // off by more than kGraphEdgeOff*; -1 without ground truth
};
inline constexpr double kGraphEdgeOffM = 0.5;
inline constexpr double kGraphEdgeOffRad = 0.02;

struct RunRecord {
    std::string world;     // sim world name, empty on hardware
    std::uint64_t seed = 0;
    std::string backend;   // sim | linux
    std::string git_commit;
    double mission_s = 0.0;  // schedule time at the end
    double wall_s = 0.0;
    MissionState final_state = MissionState::kStartup;
    std::string return_reason;
    std::vector<MissionEvent> events;
    std::vector<CollectedSample> collected;
    std::vector<Eigen::Vector2d> given_up;
    std::vector<TrueSample> true_samples;  // empty without ground truth
    std::vector<StampedPose> estimate;     // the rover's own pose estimate
    std::vector<StampedPose> truth;        // ground truth, when known
    std::vector<std::vector<Eigen::Vector2d>> sectors;  // last plan's sectors, map frame
    std::vector<Eigen::Vector2d> planned_path;          // last plan's waypoints
    std::vector<DetectionRecord> detections;
    // Of the true free area inside the boundary: seen by the cameras within
    // the detection range (coverage_pct), and within pitch/2 of the rover's
    // path (the planner's promise). See mission/coverage_score.hpp.
    std::vector<TimeValue> coverage_pct;
    double coverage_pitch_disc_pct = 0.0;
    std::vector<TimeValue> localisation_error_m;
    std::vector<Eigen::Vector2d> boundary;      // governing boundary, map frame
    std::vector<TaskTiming> tasks;
    std::uint64_t keyframes = 0;
    std::uint64_t loop_closures = 0;
    std::vector<GraphEdgeRecord> graph_edges;  // the final pose graph's
    std::uint64_t replans = 0;
    std::uint64_t stalls = 0;  // the rover was held and backed off
    std::uint64_t wheel_slip_revolutions = 0;  // revolutions whose odometry took the lidar's motion
    std::uint64_t imu_holds = 0;  // the accelerometer felt the rover stop, its wheels driving on
    // True free area the rover's map holds as obstacle, more than 1 m from any
    // true obstacle (mission/coverage_score.hpp); negative without ground truth.
    double false_obstacle_m2 = -1.0;
    double false_obstacle_pct = -1.0;
    std::string faults_ever;
    // More top-level members of report.json: (key, a JSON value as text), in
    // order (the raw recording's counters, what a replay played).
    std::vector<std::pair<std::string, std::string>> extra_json;
    // The drivability map for the picture: CV_8UC1 (0 obstacle, 127 unknown,
    // 200 overhang, 255 free), row 0 = lowest y; origin of cell (0, 0).
    cv::Mat drivability;
    double drivability_resolution_m = 0.5;
    Eigen::Vector2d drivability_origin_m = Eigen::Vector2d::Zero();
};

struct RunSummary {
    int samples_placed = 0;
    int samples_found = 0;     // collected, within match radius of a true sample when known
    double coverage_pct = 0.0;             // camera footprint
    double coverage_pitch_disc_pct = 0.0;  // pitch/2 around the path
    double path_length_m = 0.0;
    double mission_s = 0.0;
    double ate_mean_m = 0.0;   // estimate vs truth, position, no alignment (same start frame)
    double ate_max_m = 0.0;
    double home_distance_m = 0.0;  // final position to the start
    std::uint64_t deadline_misses = 0;
    // The final pose graph's edges by kind, checked against the truth: wrong edges are what
    // an optimisation cannot reconcile (its chi2 in the thousands on whole missions).
    GraphEdgeTally sequential_edges, loop_edges, chain_edges;
};

RunSummary Summarise(const RunRecord& record, double sample_match_radius_m = 1.5);

std::string ReportJson(const RunRecord& record, const RunSummary& summary);
std::string ReportHtml(const RunRecord& record, const RunSummary& summary);
std::string DetectionsCsv(const RunRecord& record);
// TUM: "t x y z qx qy qz qw" per line.
std::string TumTrajectory(const std::vector<StampedPose>& poses);
// The path driven and the last plan (sectors + waypoints) as GeoJSON, map frame metres.
std::string PathGeoJson(const RunRecord& record);
// Map picture: drivability map, sectors, planned path, path driven, true
// samples (circles) and detections (crosses), start. BGR.
cv::Mat DrawRunMap(const RunRecord& record, double pixels_per_m = 8.0);

// Writes report.json, report.html, map.png, detections.csv, path.geojson,
// trajectory_estimate.tum, trajectory_truth.tum (when there is truth) into
// `dir`. Fails naming the file that could not be written.
hal::Status WriteRunReport(const std::filesystem::path& dir, const RunRecord& record,
                      RunSummary* summary_out = nullptr);

}  // namespace forager::mission
