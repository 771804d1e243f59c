#include "estimation/slam/spc_slam.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace forager::estimation::slam {

namespace {

// Odometry that is straight wanders this much off its chord (wheel speed noise, a standing
// rover's jitter) without bending the stretch.
constexpr double kStraightnessSlackM = 0.05;

Eigen::Matrix3d Information(double sigma_xy_m, double sigma_theta_rad) {
    const double sxy = std::max(1e-4, sigma_xy_m), st = std::max(1e-5, sigma_theta_rad);
    Eigen::Matrix3d info = Eigen::Matrix3d::Zero();
    info(0, 0) = info(1, 1) = 1.0 / (sxy * sxy);
    info(2, 2) = 1.0 / (st * st);
    return info;
}

CcIcpParams ScanOdometryIcp(const CcIcpParams& base, const ScanOdometryParams& p) {
    CcIcpParams icp = base;
    icp.class_constrained = false;  // raw points carry no ground adjacency
    icp.height_gating = false;
    icp.max_correspondence_initial_m = p.max_correspondence_initial_m;
    icp.max_correspondence_final_m = p.max_correspondence_final_m;
    icp.min_correspondences = p.min_correspondences;
    return icp;
}

// Scan odometry works on the raw points of the obstacles below the vehicle height, in
// 2-D: a ring crosses a vertical surface (trunk, rock, wall) on that surface's outline
// wherever the rover is, but crosses a canopy, or the top of a slope, where its own
// elevation meets it, so those points move with the rover. Voxels would do the same:
// their grid is the rover's, and voxels of two scans 0.1 m apart registered to 0.047 m.
constexpr float kScanOdometryMinRange_m = 1.0f;   // nearer: the rover's own wheels, dust
constexpr float kScanOdometryMaxRange_m = 40.0f;  // farther: too sparse to pair point by point

// The points scan odometry uses, x-y in the levelled base frame, in cloud order.
std::vector<Eigen::Vector2f> ScanOdometryPoints(const LabelledCloud& cloud) {
    std::vector<Eigen::Vector2f> used;
    used.reserve(cloud.points.size() / 4);
    for (const LabelledPoint& p : cloud.points) {
        if (p.label != PointLabel::kNonDrivableObstacle) continue;
        const Eigen::Vector2f xy = p.position_m.head<2>();
        const float r2 = xy.squaredNorm();
        if (r2 >= kScanOdometryMinRange_m * kScanOdometryMinRange_m &&
            r2 <= kScanOdometryMaxRange_m * kScanOdometryMaxRange_m) {
            used.push_back(xy);
        }
    }
    return used;
}

// Every k-th point, at most max_points (k chosen from the count).
template <class Emit>
void Subsample(const std::vector<Eigen::Vector2f>& points, int max_points, Emit&& emit) {
    const std::size_t cap = static_cast<std::size_t>(std::max(1, max_points));
    const std::size_t stride = points.size() <= cap ? 1 : (points.size() + cap - 1) / cap;
    for (std::size_t k = 0; k < points.size(); k += stride) emit(points[k]);
}

void BuildScanOdometryModel(const std::vector<Eigen::Vector2f>& points, int max_points,
                            IcpModel* model) {
    std::vector<ModelPoint> model_points;
    Subsample(points, max_points, [&](const Eigen::Vector2f& p) {
        model_points.push_back({p.x(), p.y(), 0.0f, -1.0f});  // no height gate
    });
    model->Build(std::move(model_points), {});
}

std::vector<ScenePoint> ScanOdometryScene(const std::vector<Eigen::Vector2f>& points,
                                          int max_points) {
    std::vector<ScenePoint> scene;
    Subsample(points, max_points, [&](const Eigen::Vector2f& p) {
        scene.push_back({p.x(), p.y(), 0.0f, Adjacency::kGroundAdjacent});
    });
    return scene;
}

}  // namespace

SpcSlam::SpcSlam(const SpcSlamParams& params)
    : params_(params),
      local_map_(params.local_map),
      global_map_(params.global_map),
      drivability_(params.global_map, params.drivability),
      icp_(params.icp),
      scan_icp_(ScanOdometryIcp(params.icp, params.scan_odometry)) {}

std::vector<ScenePoint> SpcSlam::IcpScene(const ScanCloud& scan) const {
    return IcpScene(scan, params_.max_icp_points);
}

std::vector<ScenePoint> SpcSlam::IcpScene(const ScanCloud& scan, int max_points) const {
    std::vector<ScenePoint> scene;
    const std::size_t n = scan.obstacles.size();
    const std::size_t cap = static_cast<std::size_t>(std::max(1, max_points));
    const std::size_t take = std::min(n, cap);
    scene.reserve(take);
    // Even subsampling over the voxels, which are sorted by class and position.
    for (std::size_t k = 0; k < take; ++k) {
        const ScanVoxel& v = scan.obstacles[k * n / take];
        scene.push_back({v.x_m, v.y_m, v.height_m, v.adjacency});
    }
    return scene;
}

const ScanGridModel& SpcSlam::ModelOf(Keyframe& keyframe) {
    if (!keyframe.model) {
        keyframe.model = std::make_shared<ScanGridModel>(keyframe.scan, params_.global_map);
    }
    return *keyframe.model;
}

SlamStepResult SpcSlam::Process(const LabelledCloud& cloud, const Pose2& prior_odom) {
    SlamStepResult result = MapScan(cloud, prior_odom);
    if (optimisation_pending_) {
        result.graph_optimised = OptimiseIfPending().ran;
        result.pose = pose_;
        result.map_revision = map_revision_;
    }
    return result;
}

SlamStepResult SpcSlam::MapScan(const LabelledCloud& cloud, const Pose2& raw_odom) {
    SlamStepResult result;
    ScanCloud scan = local_map_.Prepare(cloud);  // eq. 1-3
    // From here on "odometry" is the wheels' odometry with the learnt scale applied and the
    // slip the lidar saw taken out.
    const Pose2 prior_odom = CheckWheelSlip(cloud, ScaleOdometry(raw_odom), &result);
    if (have_prior_) {
        const double step_m = Se2Distance(last_prior_, prior_odom);
        const double raw_step_m = Se2Distance(last_raw_odom_, raw_odom);
        path_m_ += step_m;
        // The consistency bound's budget keeps the larger claim: what the odometry can
        // have got wrong since the last accepted registration.
        path_since_accepted_m_ += std::max(step_m, raw_step_m);
        turn_since_accepted_rad_ +=
            std::abs(WrapAngle(prior_odom.theta_rad - last_prior_.theta_rad));
        if (scale_anchor_) {
            // A scale baseline must be one straight stretch of the wheels' own odometry.
            ScaleAnchor& a = *scale_anchor_;
            a.raw_path_m += raw_step_m;
            const double chord_m = Se2Distance(a.raw_odom, raw_odom);
            const OdometryScaleParams& sp = params_.odometry_scale;
            if (std::abs(WrapAngle(raw_odom.theta_rad - a.raw_odom.theta_rad)) >
                    sp.max_heading_change_rad ||
                chord_m < sp.min_straightness * a.raw_path_m - kStraightnessSlackM) {
                scale_anchor_.reset();
            }
        }
    }
    last_prior_ = prior_odom;
    last_raw_odom_ = raw_odom;
    have_prior_ = true;

    const Pose2 prior_map = Se2Compose(correction_, prior_odom);
    result.prior_in_map = prior_map;
    Pose2 pose = prior_map;

    if (keyframes_.empty()) {
        // The first revolution fixes the SLAM frame at the start position.
        result.registration_accepted = true;
        result.pose = pose;
        pose_ = pose;
        AddKeyframe(std::move(scan), pose, prior_odom, &result);
        RecordTrajectory(cloud, result);
        return result;
    }

    if (params_.apply_registrations) {
        // CC-ICP against P_GA^M / P_NGA^M of the global map (section 2.4).
        const IcpModel& model = global_map_.Model();
        const std::vector<ScenePoint> scene = IcpScene(scan);
        result.icp = icp_.Register(model, scene, prior_map);
        result.icp.residuals_m.clear();
        const Pose2 registered = result.icp.transform;
        result.registered = registered;
        const double step_m = Se2Distance(registered, prior_map);
        const double step_rad = std::abs(WrapAngle(registered.theta_rad - prior_map.theta_rad));
        double bound_m = params_.max_correction_m, bound_rad = params_.max_correction_rad;
        if (params_.odometry_slip_fraction > 0.0) {
            bound_m = std::min(bound_m,
                               params_.correction_floor_m +
                                   params_.odometry_slip_fraction * path_since_accepted_m_);
        }
        if (params_.odometry_turn_fraction > 0.0) {
            bound_rad = std::min(bound_rad,
                                 params_.correction_floor_rad +
                                     params_.odometry_turn_fraction * turn_since_accepted_rad_);
        }
        // Eq. 4-7 of the registered scan P-bar.
        result.scores = ScoreScan(global_map_.Lookup(), ToMapVoxels(scan, registered),
                                  global_map_.cell_size_m(), params_.scores);
        if (!result.icp.valid ||
            result.icp.correspondences < params_.min_registration_correspondences) {
            result.verdict = RegistrationVerdict::kTooFewCorrespondences;
        } else if (step_m > bound_m || step_rad > bound_rad) {
            result.verdict = RegistrationVerdict::kOutOfBounds;
        } else if (!result.scores.registration_good) {
            result.verdict = RegistrationVerdict::kUncertain;
        } else {
            result.verdict = ConfirmCorrection(registered, prior_odom, step_m, step_rad);
        }
        // A failed registration neither confirms nor drops a held correction: in reach of
        // few obstacles most revolutions fail eq. 7, and real drift must still be taken.
        result.registration_accepted = result.verdict == RegistrationVerdict::kAccepted;
        if (result.registration_accepted) pose = registered;
    } else {
        result.verdict = RegistrationVerdict::kNotApplied;
    }
    if (result.registration_accepted) {
        MeasureOdometryScale(pose, raw_odom);
        path_since_accepted_m_ = 0.0;
        turn_since_accepted_rad_ = 0.0;
        if (!params_.prior_in_map_frame) correction_ = Se2Compose(pose, Se2Inverse(prior_odom));
    } else {
        // The map uncertainty of an unaccepted pose says nothing; score at the prior.
        result.scores = ScoreScan(global_map_.Lookup(), ToMapVoxels(scan, pose),
                                  global_map_.cell_size_m(), params_.scores);
        result.scores.registration_good = false;
    }
    pose_ = pose;
    result.pose = pose;

    // Keyframe rules (sections 2.5, 2.6).
    const KeyframeParams& kp = params_.keyframes;
    double nearest_m = std::numeric_limits<double>::infinity();
    for (const Keyframe& kf : keyframes_) nearest_m = std::min(nearest_m, Se2Distance(kf.pose, pose));
    const double travelled_m = path_m_ - keyframes_.back().path_m;
    const bool forced = travelled_m >= kp.delta_max_m;
    const bool wanted = result.registration_accepted && result.scores.map_uncertain;  // eq. 6, 7
    if (nearest_m >= kp.delta_min_m && (wanted || forced)) {
        result.keyframe_forced = !wanted;
        AddKeyframe(std::move(scan), pose, prior_odom, &result);
    }

    RecordTrajectory(cloud, result);
    return result;
}

RegistrationVerdict SpcSlam::ConfirmCorrection(const Pose2& registered, const Pose2& prior_odom,
                                               double step_m, double step_rad) {
    const int needed = params_.confirm_revolutions;
    const double ordinary_m =
        params_.confirm_floor_m + params_.confirm_path_fraction * path_since_accepted_m_;
    const double ordinary_rad =
        params_.confirm_floor_rad + params_.odometry_turn_fraction * turn_since_accepted_rad_;
    if (needed <= 0 || (step_m <= ordinary_m && step_rad <= ordinary_rad)) {
        held_agreements_ = -1;
        return RegistrationVerdict::kAccepted;
    }
    // map <- odometry as this registration has it; compared where it puts the rover now.
    const Pose2 implied = Se2Compose(registered, Se2Inverse(prior_odom));
    if (held_agreements_ >= 0) {
        const Pose2 by_held = Se2Compose(held_correction_, prior_odom);
        const bool agrees =
            Se2Distance(by_held, registered) <= params_.confirm_tolerance_m &&
            std::abs(WrapAngle(by_held.theta_rad - registered.theta_rad)) <=
                params_.confirm_tolerance_rad;
        if (agrees && ++held_agreements_ >= needed) {
            held_agreements_ = -1;
            return RegistrationVerdict::kAccepted;
        }
        if (agrees) return RegistrationVerdict::kAwaitingConfirmation;
    }
    held_correction_ = implied;
    held_agreements_ = 0;
    return RegistrationVerdict::kAwaitingConfirmation;
}

const char* ToString(RegistrationVerdict verdict) {
    switch (verdict) {
        case RegistrationVerdict::kAccepted: return "accepted";
        case RegistrationVerdict::kTooFewCorrespondences: return "too few correspondences";
        case RegistrationVerdict::kOutOfBounds: return "beyond the odometry bound";
        case RegistrationVerdict::kUncertain: return "uncertain (eq. 7)";
        case RegistrationVerdict::kAwaitingConfirmation: return "awaiting confirmation";
        case RegistrationVerdict::kNotApplied: return "not applied";
    }
    return "?";
}

Pose2 SpcSlam::ScaleOdometry(const Pose2& raw_odom) {
    if (!params_.odometry_scale.enabled || !params_.apply_registrations ||
        params_.prior_in_map_frame) {
        return raw_odom;
    }
    if (!have_scaled_) {
        scaled_odom_ = raw_odom;
        have_scaled_ = true;
    } else {
        const Pose2 step = Se2Between(last_scaled_input_, raw_odom);
        scaled_odom_ = Se2Compose(scaled_odom_, Pose2{odometry_scale_ * step.x_m,
                                                      odometry_scale_ * step.y_m, step.theta_rad});
    }
    last_scaled_input_ = raw_odom;
    scaled_from_raw_ = Se2Compose(scaled_odom_, Se2Inverse(raw_odom));
    return scaled_odom_;
}

void SpcSlam::MeasureOdometryScale(const Pose2& pose, const Pose2& raw_odom) {
    const OdometryScaleParams& p = params_.odometry_scale;
    if (!p.enabled || params_.prior_in_map_frame) return;
    if (scale_anchor_ && scale_anchor_->raw_path_m < p.min_baseline_m) return;  // not yet
    if (scale_anchor_) {
        const double wheels_m = Se2Distance(scale_anchor_->raw_odom, raw_odom);
        const double measured = Se2Distance(scale_anchor_->pose, pose) / wheels_m;
        if (std::abs(measured - odometry_scale_) <= p.max_step) {
            // A running mean of the baselines until they add up to averaging_length_m, then
            // a moving one over that length (the ground, and with it the slip, changes).
            const double weight = wheels_m / (wheels_m + odometry_scale_evidence_m_);
            odometry_scale_ = std::clamp(odometry_scale_ + weight * (measured - odometry_scale_),
                                         p.min_scale, p.max_scale);
            odometry_scale_evidence_m_ =
                std::min(p.averaging_length_m, odometry_scale_evidence_m_ + wheels_m);
            ++odometry_scale_measurements_;
        }
    }
    scale_anchor_ = ScaleAnchor{pose, raw_odom, 0.0};
}

Pose2 SpcSlam::CheckWheelSlip(const LabelledCloud& cloud, const Pose2& raw_odom,
                              SlamStepResult* result) {
    const ScanOdometryParams& p = params_.scan_odometry;
    // The odometry ablation keeps the wheels' every step; with the prior in the map frame
    // the caller's EKF owns the odometry.
    if (!p.enabled || !params_.apply_registrations || params_.prior_in_map_frame) return raw_odom;
    Pose2 odom = Se2Compose(slip_, raw_odom);
    const std::vector<Eigen::Vector2f> points = ScanOdometryPoints(cloud);
    bool new_reference = !have_reference_;
    if (have_reference_) {
        const Pose2 wheels = Se2Between(reference_odom_, odom);  // motion since the reference
        const std::vector<ScenePoint> scene = ScanOdometryScene(points, p.max_icp_points);
        const CcIcpResult icp = scan_icp_.Register(reference_scan_, scene, wheels);
        result->scan_odometry_correspondences = icp.correspondences;
        result->scan_odometry_wheels_m = std::hypot(wheels.x_m, wheels.y_m);
        result->scan_odometry_reference_stamp = reference_stamp_;
        if (!icp.valid || !(icp.rms_residual_m <= p.max_rms_residual_m)) {
            new_reference = true;  // the reference is out of sight: the wheels stand
        } else {
            const Pose2& lidar = icp.transform;  // reference scan <- this scan
            const double lidar_m = std::hypot(lidar.x_m, lidar.y_m);
            result->scan_odometry_lidar_m = lidar_m;
            const double disagreement_m =
                std::hypot(lidar.x_m - wheels.x_m, lidar.y_m - wheels.y_m);
            // Once the wheels slipped against this reference, every revolution is judged:
            // a held rover's pose then stays put instead of creeping min_judged_motion_m.
            const bool judged = reference_slipped_ ||
                                std::max(lidar_m, result->scan_odometry_wheels_m) >=
                                    p.min_judged_motion_m;
            // Slip makes wheels claim motion that did not happen; a lidar that claims more
            // than the wheels is more likely a wrong registration than a rover pushed along.
            const bool shorter = lidar_m <= result->scan_odometry_wheels_m + p.slip_tolerance_m;
            const bool slipped =
                judged && shorter &&
                disagreement_m >
                    p.slip_tolerance_m + p.slip_tolerance_fraction * result->scan_odometry_wheels_m;
            if (slipped && !StillStartAgrees(scene, wheels, lidar)) {
                // Ambiguous: the wheels stand, and the next revolution starts afresh.
                new_reference = true;
            } else if (slipped) {
                // The lidar's translation, the odometry's heading change (the gyro's).
                const Pose2 corrected =
                    Se2Compose(reference_odom_, Pose2{lidar.x_m, lidar.y_m, wheels.theta_rad});
                slip_ = Se2Compose(corrected, Se2Inverse(raw_odom));
                odom = corrected;
                result->wheel_slip = true;
                reference_slipped_ = true;
                ++wheel_slip_revolutions_;
            }
            new_reference = new_reference || lidar_m >= p.reference_spacing_m;
        }
    }
    if (new_reference) {
        BuildScanOdometryModel(points, p.max_model_points, &reference_scan_);
        reference_odom_ = odom;
        reference_stamp_ = cloud.stamp;
        have_reference_ = !reference_scan_.empty();
        reference_slipped_ = false;
    }
    return odom;
}

bool SpcSlam::StillStartAgrees(const std::vector<ScenePoint>& scene, const Pose2& wheels,
                               const Pose2& lidar) const {
    const double tolerance_m = params_.scan_odometry.max_start_disagreement_m;
    if (!(tolerance_m > 0.0)) return true;
    const CcIcpResult still =
        scan_icp_.Register(reference_scan_, scene, Pose2{0.0, 0.0, wheels.theta_rad});
    return still.valid && Se2Distance(still.transform, lidar) <= tolerance_m;
}

void SpcSlam::RecordTrajectory(const LabelledCloud& cloud, SlamStepResult& result) {
    TrajectoryPoint point;
    point.sequence = cloud.sequence;
    point.stamp = cloud.stamp;
    point.pose = result.pose;
    point.registration_accepted = result.registration_accepted;
    point.anchor_keyframe = keyframes_.back().id;
    point.relative_to_anchor = Se2Between(keyframes_.back().pose, result.pose);
    trajectory_.push_back(point);
    result.map_revision = map_revision_;
    last_step_ = result;
}

void SpcSlam::AddKeyframe(ScanCloud scan, const Pose2& pose, const Pose2& prior_odom,
                          SlamStepResult* result) {
    const KeyframeParams& kp = params_.keyframes;
    Keyframe kf;
    kf.id = keyframes_.empty() ? 0 : keyframes_.back().id + 1;
    kf.pose = pose;
    kf.odom_prior = prior_odom;
    kf.path_m = path_m_;
    kf.scan = std::move(scan);
    kf.integrated = !result->keyframe_forced || kp.integrate_forced;
    if (kf.integrated) {
        global_map_.Integrate(kf.scan, pose);
        drivability_.Integrate(kf.scan, pose);
        ++map_revision_;
    }
    graph_.AddVertex(kf.id, pose);
    if (keyframes_.empty()) graph_.SetFixed(kf.id, true);
    result->keyframe_added = true;
    result->keyframe_id = kf.id;

    bool linked_previous = false;
    if (!keyframes_.empty() && params_.apply_registrations) {
        // K nearest vertices by position.
        std::vector<std::pair<double, std::size_t>> near;
        for (std::size_t i = 0; i < keyframes_.size(); ++i) {
            const double d = Se2Distance(keyframes_[i].pose, pose);
            if (d <= kp.max_edge_distance_m) near.emplace_back(d, i);
        }
        std::sort(near.begin(), near.end());
        if (near.size() > static_cast<std::size_t>(std::max(0, kp.k_nearest))) {
            near.resize(static_cast<std::size_t>(std::max(0, kp.k_nearest)));
        }
        const std::int64_t previous = keyframes_.back().id;
        const std::vector<ScenePoint> scene = IcpScene(kf.scan, params_.max_edge_icp_points);
        ScoreParams edge_scores = params_.scores;
        edge_scores.epsilon_o = kp.edge_epsilon_o;
        const bool searching = kp.loop_search_radius_m > 0.0;
        for (const auto& [distance, index] : near) {
            Keyframe& other = keyframes_[index];
            // With the loop search on, edges back along the trajectory are its alone.
            if (searching && kf.path_m - other.path_m >= kp.loop_min_path_m) continue;
            const ScanGridModel& model = ModelOf(other);
            // The new keyframe in the other's frame; CC-ICP between the two scans.
            const Pose2 initial = Se2Between(other.pose, pose);
            const CcIcpResult icp = icp_.Register(model.model(), scene, initial);
            const bool within_bounds =
                Se2Distance(icp.transform, initial) <= params_.max_correction_m &&
                std::abs(WrapAngle(icp.transform.theta_rad - initial.theta_rad)) <=
                    params_.max_correction_rad;
            const ScanScores scores = ScoreScan(model.Lookup(), ToMapVoxels(kf.scan, icp.transform),
                                                model.cell_size_m(), edge_scores);
            if (!icp.valid || !within_bounds || !scores.registration_good) {
                ++result->edges_rejected;
                continue;
            }
            PoseGraphEdge edge;
            edge.from = other.id;
            edge.to = kf.id;
            edge.measurement = icp.transform;
            edge.information = Information(kp.edge_sigma_xy_m, kp.edge_sigma_theta_rad);
            graph_.AddEdge(edge);
            ++result->edges_added;
            if (other.id == previous) {
                linked_previous = true;
            } else if (kf.path_m - other.path_m >= kp.loop_min_path_m) {
                result->loop_closed = true;
            }
        }
    }
    if (!keyframes_.empty() && params_.apply_registrations && kp.loop_search_radius_m > 0.0) {
        // The nearest older keyframes in reach of the tracked pose's possible error.
        std::vector<std::pair<double, std::size_t>> older;
        for (std::size_t i = 0; i < keyframes_.size(); ++i) {
            const double d = Se2Distance(keyframes_[i].pose, pose);
            if (kf.path_m - keyframes_[i].path_m >= kp.loop_min_path_m &&
                d <= kp.max_edge_distance_m + kp.loop_search_radius_m) {
                older.emplace_back(d, i);
            }
        }
        std::sort(older.begin(), older.end());
        const std::size_t searched =
            std::min(older.size(), static_cast<std::size_t>(std::max(0, kp.loop_search_candidates)));
        for (std::size_t n = 0; n < searched; ++n) {
            Keyframe& other = keyframes_[older[n].second];
            ++result->loop_searches;
            const std::optional<Pose2> found =
                SearchLoop(other, kf.scan, Se2Between(other.pose, pose));
            if (!found) continue;
            PoseGraphEdge edge;
            edge.from = other.id;
            edge.to = kf.id;
            edge.measurement = *found;
            edge.information = Information(kp.edge_sigma_xy_m, kp.edge_sigma_theta_rad);
            graph_.AddEdge(edge);
            ++result->edges_added;
            ++result->loop_search_edges;
            result->loop_closed = true;
        }
        if (result->loop_search_edges > 0) ++searched_loop_closures_;
    }
    if (!keyframes_.empty() && !linked_previous) {
        // Keeps the graph connected: the tracked poses' relative motion.
        PoseGraphEdge chain;
        chain.from = keyframes_.back().id;
        chain.to = kf.id;
        chain.measurement = Se2Between(keyframes_.back().pose, pose);
        chain.information = Information(kp.chain_sigma_xy_m, kp.chain_sigma_theta_rad);
        graph_.AddEdge(chain);
    }
    keyframes_.push_back(std::move(kf));
    if (result->loop_closed) {
        ++loop_closures_;
        optimisation_pending_ = true;
    }
}

std::optional<Pose2> SpcSlam::SearchLoop(Keyframe& other, const ScanCloud& scan,
                                        const Pose2& initial) {
    const KeyframeParams& kp = params_.keyframes;
    const ScanGridModel& model = ModelOf(other);
    CcIcpParams coarse_params = params_.icp;
    coarse_params.max_iterations = std::max(1, kp.loop_search_coarse_iterations);
    const CcIcp coarse_icp(coarse_params);
    const std::vector<ScenePoint> coarse_scene = IcpScene(scan, kp.loop_search_icp_points);

    struct Start {
        Pose2 transform;
        int correspondences = 0;
    };
    std::vector<Start> starts;
    const double step_m = std::max(0.1, kp.loop_search_step_m);
    const double step_rad = std::max(1e-3, kp.loop_search_angle_step_rad);
    const int reach_xy = static_cast<int>(std::floor(kp.loop_search_radius_m / step_m + 1e-9));
    const int reach_theta =
        static_cast<int>(std::floor(std::max(0.0, kp.loop_search_angle_rad) / step_rad + 1e-9));
    for (int ix = -reach_xy; ix <= reach_xy; ++ix) {
        for (int iy = -reach_xy; iy <= reach_xy; ++iy) {
            if (std::hypot(ix, iy) * step_m > kp.loop_search_radius_m + 1e-9) continue;
            for (int it = -reach_theta; it <= reach_theta; ++it) {
                const Pose2 seed{initial.x_m + ix * step_m, initial.y_m + iy * step_m,
                                 WrapAngle(initial.theta_rad + it * step_rad)};
                const CcIcpResult r = coarse_icp.Register(model.model(), coarse_scene, seed);
                if (r.valid) starts.push_back({r.transform, r.correspondences});
            }
        }
    }
    if (starts.empty()) return std::nullopt;
    std::sort(starts.begin(), starts.end(),
              [](const Start& a, const Start& b) { return a.correspondences > b.correspondences; });
    const auto distinct = [&](const Pose2& a, const Pose2& b) {
        return Se2Distance(a, b) > kp.loop_search_distinct_m ||
               std::abs(WrapAngle(a.theta_rad - b.theta_rad)) > kp.loop_search_distinct_rad;
    };

    // The best few places (one start each) refined with the full scene.
    const std::vector<ScenePoint> scene = IcpScene(scan, params_.max_edge_icp_points);
    std::optional<CcIcpResult> best;
    std::vector<Pose2> refined_from;
    for (const Start& start : starts) {
        if (static_cast<int>(refined_from.size()) >= std::max(1, kp.loop_search_refined)) break;
        bool seen = false;
        for (const Pose2& r : refined_from) seen = seen || !distinct(r, start.transform);
        if (seen) continue;
        refined_from.push_back(start.transform);
        CcIcpResult r = icp_.Register(model.model(), scene, start.transform);
        if (r.valid && (!best || r.correspondences > best->correspondences)) best = std::move(r);
    }
    if (!best || best->correspondences < kp.loop_search_min_correspondences) return std::nullopt;
    ScoreParams edge_scores = params_.scores;
    edge_scores.epsilon_o = kp.edge_epsilon_o;
    const ScanScores scores = ScoreScan(model.Lookup(), ToMapVoxels(scan, best->transform),
                                        model.cell_size_m(), edge_scores);
    if (!scores.registration_good) return std::nullopt;

    // Unambiguous: the coarse fit there against the best coarse fit anywhere else.
    int here = 0, elsewhere = 0;
    for (const Start& start : starts) {
        int& count = distinct(start.transform, best->transform) ? elsewhere : here;
        count = std::max(count, start.correspondences);
    }
    if (elsewhere >= kp.loop_search_ambiguity_ratio * here) return std::nullopt;
    return best->transform;
}

OptimisationResult SpcSlam::OptimiseIfPending(bool force) {
    OptimisationResult out;
    if (rebuild_) {
        // One optimisation at a time: a loop closed meanwhile waits for this one's maps.
        ContinueRebuild(force ? -1 : params_.map_rebuild_keyframes_per_call, &out);
        if (!force || rebuild_) return out;
    }
    if (!(optimisation_pending_ || force) || keyframes_.size() < 2) return out;
    optimisation_pending_ = false;
    out = OptimisationResult{};
    out.summary = graph_.Optimize(params_.graph);
    out.ran = true;
    ++optimisations_;
    if (!out.summary.solved) return out;
    std::vector<Pose2> poses;
    poses.reserve(keyframes_.size());
    for (const Keyframe& kf : keyframes_) {
        const auto it = graph_.vertices().find(kf.id);
        poses.push_back(it == graph_.vertices().end() ? kf.pose : it->second);
    }
    auto [global_map, drivability] = TakeRebuildMaps();
    rebuild_.emplace(MapRebuild{std::move(poses), 0, std::move(global_map),
                                std::move(drivability), out.summary});
    const bool spread = params_.map_rebuild_keyframes_per_call > 0 && !force;
    ContinueRebuild(spread ? params_.map_rebuild_keyframes_per_call : -1, &out);
    return out;
}

std::pair<GlobalMap, DrivabilityMap> SpcSlam::TakeRebuildMaps() {
    if (spare_global_map_ && spare_drivability_) {
        std::pair<GlobalMap, DrivabilityMap> maps{std::move(*spare_global_map_),
                                                  std::move(*spare_drivability_)};
        spare_global_map_.reset();
        spare_drivability_.reset();
        maps.first.Clear();
        maps.second.Clear();
        return maps;
    }
    // The first rebuild without a reserved extent. Grown scan by scan from nothing, a margin
    // at a time, its maps copied every cell at each step (1.07 s in one call on nsrrc).
    return EmptyMapsOverLiveExtent();
}

std::pair<GlobalMap, DrivabilityMap> SpcSlam::EmptyMapsOverLiveExtent() const {
    std::pair<GlobalMap, DrivabilityMap> maps{
        GlobalMap(params_.global_map), DrivabilityMap(params_.global_map, params_.drivability)};
    maps.first.ResetToExtentOf(global_map_);
    maps.second.ResetToExtentOf(drivability_);
    return maps;
}

bool SpcSlam::ReserveMapExtent(double x_min_m, double y_min_m, double x_max_m, double y_max_m) {
    if (!(x_max_m >= x_min_m && y_max_m >= y_min_m)) return false;
    // The two maps share the grid parameters, so the global map's refusal (the side cap)
    // comes first and leaves both untouched.
    if (!global_map_.Reserve(x_min_m, y_min_m, x_max_m, y_max_m) ||
        !drivability_.Reserve(x_min_m, y_min_m, x_max_m, y_max_m)) {
        return false;
    }
    // The first rebuild's maps too, now rather than in the revolution of a loop closure
    // (one allocation of the field's cells took 307 ms there on nsrrc).
    auto [global_map, drivability] = EmptyMapsOverLiveExtent();
    spare_global_map_.emplace(std::move(global_map));
    spare_drivability_.emplace(std::move(drivability));
    return true;
}

void SpcSlam::ContinueRebuild(int budget, OptimisationResult* out) {
    MapRebuild& r = *rebuild_;
    const std::size_t optimised = r.poses.size();
    while (r.next < optimised && budget != 0) {
        const Keyframe& kf = keyframes_[r.next];
        if (kf.integrated) {
            r.global_map.Integrate(kf.scan, r.poses[r.next]);
            r.drivability.Integrate(kf.scan, r.poses[r.next]);
            if (budget > 0) --budget;
        }
        ++r.next;
    }
    if (r.next < optimised) {
        out->rebuilding = true;
        return;
    }
    ApplyRebuild(out);
}

void SpcSlam::ApplyRebuild(OptimisationResult* out) {
    MapRebuild& r = *rebuild_;
    const std::size_t optimised = r.poses.size();
    // Keyframes taken while the maps were rebuilt hang off the newest optimised one: they
    // move with it (their own edges are relative measurements, for the next optimisation).
    const Pose2 moved = Se2Compose(r.poses[optimised - 1], Se2Inverse(keyframes_[optimised - 1].pose));
    for (std::size_t i = 0; i < keyframes_.size(); ++i) {
        Keyframe& kf = keyframes_[i];
        const Pose2 pose = i < optimised ? r.poses[i] : Se2Compose(moved, kf.pose);
        out->largest_vertex_shift_m = std::max(out->largest_vertex_shift_m, Se2Distance(kf.pose, pose));
        kf.pose = pose;
        if (i >= optimised) {
            graph_.AddVertex(kf.id, pose);  // the vertex's estimate, in the new frame
            if (kf.integrated) {
                r.global_map.Integrate(kf.scan, pose);
                r.drivability.Integrate(kf.scan, pose);
            }
        }
    }
    // The current pose moves with the last keyframe it is relative to.
    pose_ = Se2Compose(moved, pose_);
    // With the prior in the map frame the caller moves the EKF to pose_ instead.
    if (!params_.prior_in_map_frame) correction_ = Se2Compose(pose_, Se2Inverse(last_prior_));
    held_agreements_ = -1;  // a held correction was against the maps and frame of before
    // The scale baseline's start moves with the rover (both ends in the new frame).
    if (scale_anchor_) scale_anchor_->pose = Se2Compose(moved, scale_anchor_->pose);
    std::swap(global_map_, r.global_map);
    std::swap(drivability_, r.drivability);
    spare_global_map_.emplace(std::move(r.global_map));
    spare_drivability_.emplace(std::move(r.drivability));
    ++map_revision_;
    out->applied = true;
    out->rebuilding = false;
    out->summary = r.summary;
    out->keyframes_regenerated = static_cast<int>(keyframes_.size());
    rebuild_.reset();
}

Eigen::Matrix3d SpcSlam::RegistrationCovariance() const {
    const double sxy = params_.registration_sigma_xy_m;
    const double st = params_.registration_sigma_theta_rad;
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    cov(0, 0) = cov(1, 1) = sxy * sxy;
    cov(2, 2) = st * st;
    return cov;
}

std::vector<Pose2> SpcSlam::CorrectedTrajectory() const {
    std::vector<Pose2> out;
    out.reserve(trajectory_.size());
    for (const TrajectoryPoint& p : trajectory_) {
        const auto it = std::lower_bound(
            keyframes_.begin(), keyframes_.end(), p.anchor_keyframe,
            [](const Keyframe& kf, std::int64_t id) { return kf.id < id; });
        if (it == keyframes_.end() || it->id != p.anchor_keyframe) {
            out.push_back(p.pose);
        } else {
            out.push_back(Se2Compose(it->pose, p.relative_to_anchor));
        }
    }
    return out;
}

}  // namespace forager::estimation::slam
