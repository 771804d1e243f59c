#pragma once
// SPC-SLAM's global mapping and graph optimisation nodes (the paper's
// sections 2.1, 2.3-2.7), called once per lidar revolution.
//
// Per revolution (Process, or MapScan then OptimiseIfPending):
//  1. local map Lambda and ground adjacency of the obstacle points (eq. 1-3);
//     the wheel-slip check against a recent revolution's scan
//     (ScanOdometryParams), which may correct the odometry the prior comes from;
//  2. CC-ICP of the scan against the global map's model clouds, from the EKF
//     prior carried into the map frame by the current map<-odom correction;
//  3. scores eq. 4-7 of the registered scan; the registration is accepted
//     when CC-ICP found enough correspondences, stayed within the prior's
//     correction bounds (max_correction_*, and what the odometry since the last
//     accepted registration can have got wrong: odometry_slip_fraction), and the
//     registration uncertainty condition (eq. 7) holds; otherwise the pose is
//     the prior carried by the last correction;
//  4. keyframe: added when the map uncertainty condition (eq. 6) holds and
//     the registration was accepted, or forced once delta_max has been
//     travelled since the last keyframe; never within delta_min of any
//     keyframe. A keyframe's scan is integrated into the global map and the
//     drivability map, becomes a vertex, and gets edges by CC-ICP to its K
//     nearest vertices (each kept only when its eq. 7 score passes), plus a
//     chain edge to the previous keyframe when CC-ICP gave none;
//  5. loop closure: an accepted edge to a vertex that is not the previous
//     keyframe and lies at least loop_min_path_m back along the trajectory.
//     With the loop search on (KeyframeParams::loop_search_radius_m), the edges
//     to such vertices come from a multi-start search round the tracked pose
//     instead of the K-nearest registrations.
//     Then the pose graph is optimised and both maps are regenerated from the
//     keyframe scans at the optimised poses (OptimiseIfPending).
//
// Frames: the prior is the EKF pose in its odometry frame; the map frame is
// the odometry frame at the first revolution (the first keyframe is the
// graph's fixed vertex). All poses returned are in the map frame. With
// prior_in_map_frame the prior's frame is the map frame itself (the caller's
// EKF takes the registrations), and map_from_odom is the identity throughout.
//
// Time: bounded work per revolution (one CC-ICP against the global map, K
// more at a keyframe; the scene is subsampled to max_icp_points). The graph
// optimisation and regeneration grow with the number of keyframes and run
// only after a loop closure; map_rebuild_keyframes_per_call bounds the
// regeneration's share of one call. Single-threaded, no I/O, no clock.

#include <cstdint>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "estimation/ground/labelled_cloud.hpp"
#include "estimation/slam/cc_icp.hpp"
#include "estimation/slam/drivability_map.hpp"
#include "estimation/slam/global_map.hpp"
#include "estimation/slam/local_map.hpp"
#include "estimation/slam/pose_graph.hpp"
#include "estimation/slam/scores.hpp"
#include "estimation/slam/slam_types.hpp"

namespace forager::estimation::slam {

struct KeyframeParams {
    double delta_min_m = 10.0;  // no vertex within this of another (the paper's 2.8)
    double delta_max_m = 20.0;  // a vertex is forced after this much travel (2.8)
    int k_nearest = 3;          // edges to the K nearest vertices (2.8)
    double max_edge_distance_m = 40.0;  // farther vertices share too little of the scan
    double loop_min_path_m = 30.0;      // loop closure: this far back along the trajectory
    double edge_epsilon_o = 0.6;    // eq. 7 threshold for an edge (the paper uses epsilon_o)
    bool integrate_forced = true;  // a forced keyframe's scan is integrated too (else the map
                                   // stops growing wherever registration keeps failing)
    // Information of the edges (1 / sigma^2 on x, y, theta).
    double edge_sigma_xy_m = 0.05;
    double edge_sigma_theta_rad = 0.005;
    double chain_sigma_xy_m = 0.3;  // chain edge from the tracked poses (no CC-ICP edge)
    double chain_sigma_theta_rad = 0.03;
    // Loop search beyond the tracked pose's error. The K-nearest edges start CC-ICP from the
    // tracked poses, so they close a loop only while the new keyframe is within CC-ICP's reach
    // (max_correspondence_initial_m, 2 m) and max_correction_m of where the map has the old
    // one. A pose led off by a few wrong registrations on open ground (simulated nsrrc, seed 1:
    // 5 m and 4 deg within 60 s) then takes keyframes that fork the map, and the pose locks to
    // the wrong copy. So a keyframe that closed no loop is registered against the nearest
    // older keyframes (loop_min_path_m back along the trajectory, within max_edge_distance_m +
    // loop_search_radius_m) from a grid of starts round the tracked relative pose: every
    // loop_search_step_m in x and y out to loop_search_radius_m, every
    // loop_search_angle_step_rad out to loop_search_angle_rad. Each start gets a short CC-ICP
    // on loop_search_icp_points scene points; the best few are refined in full. An edge is
    // taken only when the best refined registration pairs loop_search_min_correspondences
    // points, passes eq. 7 with edge_epsilon_o, and no start that converged elsewhere (more
    // than loop_search_distinct_m or _rad from it) pairs loop_search_ambiguity_ratio of its
    // correspondences: a scene that fits two places is no evidence for either.
    // loop_search_radius_m <= 0: no such search (the paper's K-nearest edges alone), the
    // default: the whole simulated nsrrc mission (seed 1, no cameras) with 6 m came home
    // 30.4 m off against 0.51 m without; both graphs hold wrong edges (chi2 ~2000), which a
    // search that only adds edges does not take out.
    double loop_search_radius_m = 0.0;
    double loop_search_step_m = 2.0;
    double loop_search_angle_rad = 0.1;
    double loop_search_angle_step_rad = 0.05;
    int loop_search_candidates = 2;          // older keyframes searched per new keyframe
    int loop_search_icp_points = 250;        // scene points of the coarse registrations
    int loop_search_coarse_iterations = 8;
    int loop_search_refined = 3;             // best coarse starts refined in full
    int loop_search_min_correspondences = 50;
    double loop_search_ambiguity_ratio = 0.8;
    double loop_search_distinct_m = 1.0;
    double loop_search_distinct_rad = 0.03;
};

// Wheel-slip check by lidar odometry. Each revolution's scan is registered
// (2-D ICP, point to point, on the raw points of the obstacles lower than the
// vehicle) against a reference scan, a recent revolution's,
// from the wheel odometry's motion since it. Both scans share nearly every
// obstacle, so this holds where the registration against the global map has
// too few correspondences (open ground). When the two motions disagree by more
// than slip_tolerance_m + slip_tolerance_fraction x the wheels' motion, and
// the lidar's is not the longer (by more than slip_tolerance_m), the wheels
// slipped (a rover pushing against a rock spins them at full speed:
// 10 m of odometry in 10 s, none of it real), and the odometry takes the
// lidar's translation with its own heading change (the gyro is not fooled by
// slip); the difference is kept as a correction of the odometry from then on.
// Otherwise the wheels' motion stands: lidar odometry only replaces a wheel
// motion that is wrong, so its own small errors do not add up while the
// wheels are right. Measured on the whole simulated nsrrc mission, before the
// wheels' scale was learnt: it fired on 8 % of revolutions, most in ordinary
// driving where the wheels claimed about 5 cm too much per reference, the lidar
// the nearer to the truth in 74 % of them; ATE mean 0.21 m against 32 m
// without it. With the scale learnt, see max_start_disagreement_m.
//
// Point-to-point ICP between scans taken close together is pulled towards no
// motion where the firing azimuths, fixed in the rover frame, sample a surface
// more coarsely than the motion: on simulated forest scans at 0.8 deg, 0.049 m
// for a true 0.1 m; at the HDL-32E's 0.16 deg, within 0.01 m. So the motions
// are judged only once one of them reaches min_judged_motion_m (or the wheels
// already slipped against this reference), and the reference moves on to the
// current scan once the lidar's motion since it reaches reference_spacing_m
// (or its registration fails). A stalled rover keeps its reference: its pose
// stays put however long it is held.
struct ScanOdometryParams {
    bool enabled = true;
    int max_icp_points = 700;       // scene points (evenly subsampled)
    int max_model_points = 6000;    // reference scan points (evenly subsampled)
    int min_correspondences = 100;  // fewer: no check, a new reference (the wheels stand)
    double max_rms_residual_m = 0.1;
    double max_correspondence_initial_m = 0.5;  // a revolution's slip at 2 m/s is 0.2 m
    double max_correspondence_final_m = 0.2;
    double min_judged_motion_m = 0.2;
    double reference_spacing_m = 0.6;
    double slip_tolerance_m = 0.03;
    double slip_tolerance_fraction = 0.1;
    // A revolution about to be taken for slip is registered again from no motion (the
    // wheels' heading change kept), and taken only when the two registrations land within
    // this of each other; otherwise the wheels stand and the reference moves on to this
    // scan (0: from the wheels' motion alone). A large round obstacle (a shrub) seen from a
    // moving rover shows a side that turns with the viewpoint, and with little else in reach
    // the registration stays short of the motion: 40 m past a lone 1.1 m shrub at 1.9 m/s
    // (simulated HDL-32E scans, honest wheels), 16 revolutions were taken for slip and the
    // pose fell 2.8 m behind; from two starts the registrations disagreed there and no step
    // was overruled. Once the wheels' scale is learnt (OdometryScaleParams), the slips this
    // check finds while driving are mostly such: on the whole nsrrc mission with cameras
    // (seed 1), of 940 revolutions taken for slip while the rover moved, the wheels were
    // the nearer to the truth in 730; while it was held, the lidar in 47 of 48.
    double max_start_disagreement_m = 0.05;
};

// Longitudinal slip of the wheels, learnt. On grass and sand the wheels turn a few per cent
// more than the rover moves (the simulator: 3 % on green grass, 4 % brown, 8 % sand, 1.5 %
// noise), so wherever CC-ICP has too little to register on, the prior runs ahead along the
// motion by that fraction of the path, and a keyframe forced there puts its scan into the
// map that far off. The scale k of the
// wheels' translation is estimated from pairs of accepted registrations at least
// min_baseline_m apart along a straight stretch (chord / path >= min_straightness, heading
// change <= max_heading_change_rad): k_measured = registered displacement / wheel
// displacement, averaged over the last averaging_length_m of baselines (the first one is
// taken whole). A k_measured more than max_step off the estimate is refused (a rover held
// against a rock with its wheels spinning measures nearly 0), and k stays within
// [min_scale, max_scale]. The odometry the prior comes from then integrates each
// revolution's wheel motion with its translation times k. With a registration error of
// 0.2-0.3 m at either end, a 20 m baseline measures k to about 2 %.
struct OdometryScaleParams {
    bool enabled = true;
    double min_baseline_m = 20.0;
    double min_straightness = 0.98;
    double max_heading_change_rad = 0.1;
    double averaging_length_m = 30.0;
    double max_step = 0.1;
    double min_scale = 0.8;
    double max_scale = 1.1;
};

struct SpcSlamParams {
    LocalMapParams local_map;
    ScanOdometryParams scan_odometry;
    OdometryScaleParams odometry_scale;
    GlobalMapParams global_map;
    DrivabilityParams drivability;
    CcIcpParams icp;
    ScoreParams scores;
    KeyframeParams keyframes;
    PoseGraphOptions graph{100, 1.0, 1e-9, 1};  // Huber width 1 (whitened) on every edge
    int max_icp_points = 1500;        // scene voxels used by CC-ICP (evenly subsampled)
    int max_edge_icp_points = 700;    // the same for the K edge registrations of a keyframe
    // A registration against the global map on fewer correspondences is not taken (the
    // revolution keeps the prior). Few correspondences are a handful of rocks or shrubs in
    // reach on open ground, where CC-ICP can pair one rock with another: simulated nsrrc,
    // seed 1, 5996-6050 s: registrations on 27-38 correspondences moved the prior by 0.4-1.3 m
    // and 0.01 rad each, the pose left the truth by 5 m and 4 deg, and the keyframes taken
    // there forked the map (ATE max 26.8 m, home 26.6 m off). But the odometry alone drifts
    // further on the same ground: the whole mission (no cameras) with 35 gave ATE mean 3.3 m
    // (max 11.2 m, home 9.3 m off), with 50 11.6 m (max 68.5 m), against 2.16 m with 20. So
    // the default is CC-ICP's own minimum.
    int min_registration_correspondences = 20;
    double max_correction_m = 2.0;    // a registration may move the prior this much ...
    double max_correction_rad = 0.35;  // ... and turn it this much
    // Odometry consistency of an accepted registration. Each accepted registration resets the
    // prior's error to the registration's own (registration_sigma_*), and from then on wheel
    // odometry can be wrong by at most the motion it claims: slip only ever makes the wheels
    // report motion that did not happen (a stalled rover's spinning wheels: the whole of it),
    // and the gyro keeps the heading to a fraction of the turn. So the prior's translation
    // error is bounded by correction_floor_m + odometry_slip_fraction x (odometry path since
    // the last accepted registration), its heading error by correction_floor_rad +
    // odometry_turn_fraction x (turn since then). A registration that moves the prior further
    // contradicts both sensors: a wrong CC-ICP minimum (seen against a sparse global map: runs
    // of accepted registrations on 20-60 correspondences dragging the pose ahead along the
    // motion by 0.2-0.5 m per revolution). Rejected revolutions keep adding to the budget, so
    // real drift is still corrected, up to max_correction_*. <= 0: no such bound.
    double odometry_slip_fraction = 1.0;
    double correction_floor_m = 0.1;    // 2 registration sigmas
    double odometry_turn_fraction = 0.25;
    double correction_floor_rad = 0.015;  // 3 registration sigmas
    // Confirmation of a large correction. Within the bounds above a registration may still be
    // a wrong CC-ICP minimum: on open ground, against the few rocks in reach (20-70
    // correspondences), one such registration moved the prior 1.7 m sideways after 2.8 m of
    // driving, and the keyframe taken there spread the error over the map (simulated nsrrc,
    // seed 1: ATE 1 m -> 10 m within 130 s). Wheel odometry without slip is wrong by a few
    // per cent of the path, so a correction larger than confirm_floor_m +
    // confirm_path_fraction x (path since the last accepted registration), or turning by more
    // than confirm_floor_rad + odometry_turn_fraction x (turn since then), is held: it is taken
    // only when confirm_revolutions more registrations that pass every other test, made
    // from the same prior (the correction not applied), imply the same map <- odometry
    // correction within confirm_tolerance_m / _rad at the rover, with none between them
    // implying another. A real drift or slip persists from revolution to revolution, a wrong
    // minimum moves with the scene. Held revolutions count as rejected.
    // 0: every registration within the bounds is taken at once (the default: at a stall the
    // spinning wheels move the prior every revolution, so the implied corrections never agree
    // and the pose runs away from the held rover; simulated nsrrc, 57 m in 60 s).
    int confirm_revolutions = 0;
    double confirm_floor_m = 0.3;
    double confirm_path_fraction = 0.1;
    double confirm_floor_rad = 0.03;
    double confirm_tolerance_m = 0.15;
    double confirm_tolerance_rad = 0.01;
    // false: registrations are computed for nothing, the pose is the prior carried by the
    // first correction (identity) and keyframes come only from delta_max, chained by the
    // prior's motion, never closing a loop: wheel + IMU odometry alone (an ablation).
    bool apply_registrations = true;
    // true: the prior is already in the map frame (an EKF that the caller corrects with the
    // accepted registrations, RegistrationCovariance, and the pose after an optimisation), so
    // map_from_odom stays the identity. false: the prior is free-running odometry and
    // map_from_odom takes each accepted registration in full.
    bool prior_in_map_frame = false;
    // Uncertainty of an accepted registration against the global map (1 sigma), for the EKF.
    double registration_sigma_xy_m = 0.05;
    double registration_sigma_theta_rad = 0.005;
    // Regeneration after an optimisation (section 2.6) grows with the number of keyframes:
    // some hundred on the challenge field, far more than a 100 ms rate group can take in one
    // call. > 0: OptimiseIfPending integrates at most this many keyframe scans per call into
    // maps of their own, while MapScan goes on against the maps and poses from before, and
    // the optimised poses, the new maps and the pose correction take effect together once
    // the maps are complete (OptimisationResult::applied). 0: all at once, in the call that
    // optimises (offline tools, tests).
    int map_rebuild_keyframes_per_call = 0;
};

struct Keyframe {
    std::int64_t id = 0;
    Pose2 pose;        // map frame; updated by optimisation
    Pose2 odom_prior;  // the EKF prior it was taken at
    double path_m = 0.0;  // trajectory length when it was taken
    bool integrated = false;
    ScanCloud scan;
    // CC-ICP model of this keyframe's scan in its own frame, built on first use.
    std::shared_ptr<const ScanGridModel> model;
};

struct TrajectoryPoint {
    std::uint64_t sequence = 0;
    MonotonicTime stamp{};
    Pose2 pose;  // map frame, as estimated at that revolution
    bool registration_accepted = false;
    std::int64_t anchor_keyframe = -1;  // keyframe the pose is kept relative to
    Pose2 relative_to_anchor;
};

enum class RegistrationVerdict : std::uint8_t {
    kAccepted,
    kTooFewCorrespondences,  // CC-ICP invalid
    kOutOfBounds,            // moved the prior beyond the odometry consistency bound
    kUncertain,              // eq. 7 failed
    kAwaitingConfirmation,   // a large correction held (SpcSlamParams::confirm_revolutions)
    kNotApplied,             // apply_registrations is off
};
const char* ToString(RegistrationVerdict verdict);

struct SlamStepResult {
    Pose2 pose;  // map frame
    Pose2 prior_in_map;  // the prior carried by the correction (the CC-ICP start)
    bool registration_accepted = false;
    bool keyframe_added = false;
    bool keyframe_forced = false;
    bool loop_closed = false;        // a loop closure was detected at this revolution
    bool graph_optimised = false;    // set by Process when it ran the optimisation
    std::int64_t keyframe_id = -1;
    int edges_added = 0;
    int edges_rejected = 0;
    int loop_searches = 0;        // older keyframes searched beyond the tracked error
    int loop_search_edges = 0;    // edges those searches added
    std::uint64_t map_revision = 0;
    CcIcpResult icp;    // residuals_m left empty
    ScanScores scores;  // of the registered scan against the global map
    // Whether the registration was taken, and why not (kAccepted on the first revolution).
    RegistrationVerdict verdict = RegistrationVerdict::kAccepted;
    Pose2 registered;  // CC-ICP's pose, taken or not
    // Wheel-slip check (ScanOdometryParams): the wheels' and the lidar's motion since the
    // reference scan (lidar < 0: no valid registration against it), and whether the
    // odometry took the lidar's translation at this revolution.
    double scan_odometry_wheels_m = 0.0;
    double scan_odometry_lidar_m = -1.0;
    int scan_odometry_correspondences = 0;
    MonotonicTime scan_odometry_reference_stamp{};  // the reference scan's
    bool wheel_slip = false;
};

struct OptimisationResult {
    bool ran = false;      // the pose graph was optimised in this call
    // The optimised poses took effect in this call: keyframes, pose, map_from_odom and
    // both maps moved together (at once with ran, or when a rebuild completed).
    bool applied = false;
    bool rebuilding = false;  // a rebuild is under way after this call
    PoseGraphSummary summary;  // of the optimisation that ran or was applied
    int keyframes_regenerated = 0;
    double largest_vertex_shift_m = 0.0;
};

class SpcSlam {
  public:
    explicit SpcSlam(const SpcSlamParams& params = {});

    const SpcSlamParams& params() const { return params_; }

    // One revolution: MapScan, then OptimiseIfPending.
    SlamStepResult Process(const LabelledCloud& cloud, const Pose2& prior_odom);

    // Stage "global mapping": steps 1-5 above without the optimisation.
    SlamStepResult MapScan(const LabelledCloud& cloud, const Pose2& raw_odom);
    // Stage "graph optimisation": optimise and regenerate when a loop closure
    // is pending (or `force`); ran = false otherwise. With
    // map_rebuild_keyframes_per_call > 0 the regeneration is spread over this
    // and the following calls (see the parameter); `force` finishes it at once.
    OptimisationResult OptimiseIfPending(bool force = false);
    bool optimisation_pending() const { return optimisation_pending_; }
    bool rebuilding() const { return rebuild_.has_value(); }

    // Allocates both maps over the box [x_min, x_max] x [y_min, y_max] of the map frame
    // (the field and the lidar's reach beyond it) before the run, so that no revolution
    // pays for growing them; the maps of the first rebuild are allocated here as well. False when the box
    // is over GlobalMapParams::max_cells_per_side (nothing is then reserved).
    bool ReserveMapExtent(double x_min_m, double y_min_m, double x_max_m, double y_max_m);

    // Accessors.
    Pose2 pose() const { return pose_; }
    // map <- the caller's odometry frame (the scale and slip corrections included).
    Pose2 map_from_odom() const { return Se2Compose(correction_, Se2Compose(slip_, scaled_from_raw_)); }
    std::uint64_t map_revision() const { return map_revision_; }
    const GlobalMap& global_map() const { return global_map_; }
    const DrivabilityMap& drivability_map() const { return drivability_; }
    DrivabilityImage DrivabilityRaster() const { return drivability_.ToImage(); }
    const std::vector<Keyframe>& keyframes() const { return keyframes_; }
    const PoseGraph& pose_graph() const { return graph_; }
    // The poses as estimated at each revolution.
    const std::vector<TrajectoryPoint>& trajectory() const { return trajectory_; }
    // Revolutions whose odometry took the lidar's translation (wheel slip).
    std::uint64_t wheel_slip_revolutions() const { return wheel_slip_revolutions_; }
    // The learnt scale of the wheels' translation (OdometryScaleParams; 1 until measured) and
    // how many baselines measured it.
    double odometry_scale() const { return odometry_scale_; }
    int odometry_scale_measurements() const { return odometry_scale_measurements_; }
    // The same poses re-expressed through their anchor keyframes' current
    // (optimised) poses.
    std::vector<Pose2> CorrectedTrajectory() const;
    int loop_closures() const { return loop_closures_; }
    // Loop closures by the search beyond the tracked error (KeyframeParams::loop_search_*).
    int searched_loop_closures() const { return searched_loop_closures_; }
    int optimisations() const { return optimisations_; }
    // The result of the latest MapScan.
    const SlamStepResult& last_step() const { return last_step_; }
    // Covariance (x, y, theta) of an accepted registration, from the params.
    Eigen::Matrix3d RegistrationCovariance() const;

    // Building blocks, exposed for tests and benchmarks.
    std::vector<ScenePoint> IcpScene(const ScanCloud& scan) const;
    std::vector<ScenePoint> IcpScene(const ScanCloud& scan, int max_points) const;

  private:
    void AddKeyframe(ScanCloud scan, const Pose2& pose, const Pose2& prior_odom,
                     SlamStepResult* result);
    // The confirmation rule of SpcSlamParams::confirm_revolutions for a registration that
    // passed every other test: kAccepted, or kAwaitingConfirmation while a large correction
    // is held.
    // ScanOdometryParams::max_start_disagreement_m: the scan-to-scan registration of `scene`
    // from no motion lands within it of `lidar`, the one from the wheels' motion (true when
    // off). Made only for a revolution about to be taken for slip.
    bool StillStartAgrees(const std::vector<ScenePoint>& scene, const Pose2& wheels,
                          const Pose2& lidar) const;
    RegistrationVerdict ConfirmCorrection(const Pose2& registered, const Pose2& prior_odom,
                                          double step_m, double step_rad);
    const ScanGridModel& ModelOf(Keyframe& keyframe);
    // KeyframeParams::loop_search_*: the new keyframe (`scan`, tracked relative pose `initial`
    // in `other`'s frame) registered against `other` from the grid of starts; the edge's
    // measurement when the search found one unambiguous place.
    std::optional<Pose2> SearchLoop(Keyframe& other, const ScanCloud& scan, const Pose2& initial);
    // The maps of an optimisation built a few keyframes per call (map_rebuild_keyframes_per_call).
    struct MapRebuild {
        std::vector<Pose2> poses;  // optimised poses of keyframes_[0, poses.size())
        std::size_t next = 0;      // the next keyframe to integrate
        GlobalMap global_map;
        DrivabilityMap drivability;
        PoseGraphSummary summary;
    };
    // The maps a rebuild integrates into: the spares of the last one, cleared, or empty maps
    // over the live maps' extent.
    std::pair<GlobalMap, DrivabilityMap> TakeRebuildMaps();
    // Empty maps over exactly the live maps' extent, each allocated in one step.
    std::pair<GlobalMap, DrivabilityMap> EmptyMapsOverLiveExtent() const;
    // Integrates up to `budget` keyframes (any number when negative); applies when complete.
    void ContinueRebuild(int budget, OptimisationResult* out);
    void ApplyRebuild(OptimisationResult* out);
    void RecordTrajectory(const LabelledCloud& cloud, SlamStepResult& result);
    // The wheel-slip check of ScanOdometryParams: the caller's odometry pose with the slip
    // taken out; fills result's slip fields.
    Pose2 CheckWheelSlip(const LabelledCloud& cloud, const Pose2& raw_odom,
                         SlamStepResult* result);
    // The caller's odometry with the learnt scale on its translation (OdometryScaleParams).
    Pose2 ScaleOdometry(const Pose2& raw_odom);
    // Measures the scale between the last anchor and this accepted registration.
    void MeasureOdometryScale(const Pose2& pose, const Pose2& raw_odom);

    SpcSlamParams params_;
    LocalMap local_map_;
    GlobalMap global_map_;
    DrivabilityMap drivability_;
    CcIcp icp_;
    CcIcp scan_icp_;         // scan to reference scan (wheel-slip check)
    IcpModel reference_scan_;  // its low obstacle points, 2-D, its own frame
    Pose2 reference_odom_;     // its slip-corrected odometry pose
    MonotonicTime reference_stamp_{};
    bool have_reference_ = false;
    bool reference_slipped_ = false;  // a slip was seen against the current reference
    Pose2 slip_;  // slip-corrected odometry <- scaled odometry
    // Scaled odometry (OdometryScaleParams) and its relation to the caller's.
    Pose2 scaled_odom_;
    Pose2 scaled_from_raw_;
    Pose2 last_scaled_input_;
    bool have_scaled_ = false;
    double odometry_scale_ = 1.0;
    int odometry_scale_measurements_ = 0;
    double odometry_scale_evidence_m_ = 0.0;  // baselines behind the estimate, capped
    // The accepted registration a scale baseline starts from.
    struct ScaleAnchor {
        Pose2 pose;      // map frame
        Pose2 raw_odom;  // the caller's odometry there
        double raw_path_m = 0.0;  // the caller's odometry path since it
    };
    std::optional<ScaleAnchor> scale_anchor_;
    std::uint64_t wheel_slip_revolutions_ = 0;
    PoseGraph graph_;
    std::vector<Keyframe> keyframes_;
    std::vector<TrajectoryPoint> trajectory_;
    Pose2 correction_;  // map <- slip-corrected odometry
    Pose2 last_raw_odom_;
    Pose2 pose_;
    Pose2 last_prior_;
    bool have_prior_ = false;
    double path_m_ = 0.0;
    // Odometry motion since the last accepted registration (the consistency bound's budget).
    double path_since_accepted_m_ = 0.0;
    double turn_since_accepted_rad_ = 0.0;
    // A large correction awaiting confirmation: the map <- odometry correction it implies and
    // how many registrations in a row have implied it.
    Pose2 held_correction_;
    int held_agreements_ = -1;  // < 0: none held
    bool optimisation_pending_ = false;
    std::optional<MapRebuild> rebuild_;
    // The maps before the last applied rebuild, cleared and reused by the next one (their
    // cells are allocated already).
    std::optional<GlobalMap> spare_global_map_;
    std::optional<DrivabilityMap> spare_drivability_;
    int loop_closures_ = 0;
    int searched_loop_closures_ = 0;
    int optimisations_ = 0;
    SlamStepResult last_step_;
    std::uint64_t map_revision_ = 0;
};

}  // namespace forager::estimation::slam
