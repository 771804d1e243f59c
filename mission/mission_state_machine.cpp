#include "mission/mission_state_machine.hpp"

#include <algorithm>
#include <cstdio>

namespace forager::mission {

namespace {
// Places seen but not yet confirmed; far more than a frame can hold.
constexpr std::size_t kMaxCandidates = 64;
}  // namespace

const char* ToString(MissionState state) {
    switch (state) {
        case MissionState::kStartup:
            return "startup";
        case MissionState::kExplore:
            return "explore";
        case MissionState::kApproach:
            return "approach";
        case MissionState::kCollect:
            return "collect";
        case MissionState::kReturnHome:
            return "return-home";
        case MissionState::kDone:
            return "done";
        case MissionState::kAborted:
            return "aborted";
    }
    return "unknown";
}

const char* ToString(DriveMode mode) {
    switch (mode) {
        case DriveMode::kStop:
            return "stop";
        case DriveMode::kFollowCoverage:
            return "follow-coverage";
        case DriveMode::kServo:
            return "servo";
        case DriveMode::kGoHome:
            return "go-home";
    }
    return "unknown";
}

MissionStateMachine::MissionStateMachine(MissionParams params) : params_(params) {}

void MissionStateMachine::Enter(MissionState next, MonotonicTime now, std::string reason) {
    events_.push_back({now, state_, next, std::move(reason)});
    state_ = next;
}

bool MissionStateMachine::Known(const Eigen::Vector2d& p) const {
    const double r = params_.same_sample_radius_m;
    for (const CollectedSample& c : collected_) {
        if ((c.position_m - p).norm() < r) return true;
    }
    for (const Eigen::Vector2d& g : given_up_) {
        if ((g - p).norm() < r) return true;
    }
    return false;
}

void MissionStateMachine::Accumulate(const MissionInputs& in) {
    const Duration window = FromSeconds(params_.confirm_window_s);
    std::erase_if(candidates_, [&](const Candidate& c) { return in.now - c.last_seen > window; });
    for (const SampleSighting& s : in.sightings) {
        if (s.probability < params_.min_probability || Known(s.position_m) || s.class_id < 0) {
            continue;
        }
        Candidate* nearest = nullptr;
        double nearest_m = params_.confirm_radius_m;
        for (Candidate& c : candidates_) {
            const double d = (c.Mean() - s.position_m).norm();
            if (d <= nearest_m) {
                nearest = &c;
                nearest_m = d;
            }
        }
        if (nearest == nullptr) {
            if (candidates_.size() >= kMaxCandidates) {
                // Forget the stalest place rather than grow without bound.
                auto stalest = std::min_element(candidates_.begin(), candidates_.end(),
                                                [](const Candidate& a, const Candidate& b) {
                                                    return a.last_seen < b.last_seen;
                                                });
                candidates_.erase(stalest);
            }
            candidates_.push_back({});
            nearest = &candidates_.back();
            nearest->first_seen = s.time;
        }
        nearest->position_sum_m += s.position_m;
        ++nearest->count;
        nearest->last_seen = std::max(nearest->last_seen, s.time);
        const auto cls = static_cast<std::size_t>(s.class_id);
        if (nearest->class_weight.size() <= cls) nearest->class_weight.resize(cls + 1, 0.0);
        nearest->class_weight[cls] += s.probability;
        nearest->best_probability = std::max(nearest->best_probability, s.probability);
    }
}

std::optional<SampleSighting> MissionStateMachine::BestNewSighting(const MissionInputs& in) {
    auto best = candidates_.end();
    for (auto it = candidates_.begin(); it != candidates_.end(); ++it) {
        if (it->count < params_.confirm_sightings || Known(it->Mean())) continue;
        // Nearest first: the shortest detour from the coverage path.
        if (best == candidates_.end() || (it->Mean() - in.position_m).norm() <
                                             (best->Mean() - in.position_m).norm()) {
            best = it;
        }
    }
    if (best == candidates_.end()) return std::nullopt;
    SampleSighting sighting;
    sighting.time = best->last_seen;
    sighting.position_m = best->Mean();
    // The class the sightings agree on most, weighted by their probability.
    sighting.class_id = static_cast<int>(
        std::max_element(best->class_weight.begin(), best->class_weight.end()) -
        best->class_weight.begin());
    sighting.probability = best->best_probability;
    candidates_.erase(best);
    return sighting;
}

std::optional<std::string> MissionStateMachine::ReturnHomeReason(const MissionInputs& in) const {
    char text[128];
    if (static_cast<int>(collected_.size()) >= params_.expected_samples) {
        std::snprintf(text, sizeof text, "all %d samples collected", params_.expected_samples);
        return std::string(text);
    }
    if (in.coverage_done) return std::string("area covered");
    const double elapsed_s = ToSeconds(in.now - *start_);
    const double way_home_s = in.distance_home_m / params_.return_speed_mps;
    if (elapsed_s + way_home_s + params_.return_margin_s >= params_.time_budget_s) {
        std::snprintf(text, sizeof text, "time budget: %.0f s elapsed, %.0f s to get home",
                      elapsed_s, way_home_s);
        return std::string(text);
    }
    return std::nullopt;
}

MissionCommand MissionStateMachine::Step(const MissionInputs& in) {
    if (!start_) start_ = in.now;
    MissionCommand cmd;
    Accumulate(in);
    switch (state_) {
        case MissionState::kStartup:
            if (in.streams_ready && in.healthy) {
                Enter(MissionState::kExplore, in.now, "sensors and motors ready");
            } else if (ToSeconds(in.now - *start_) > params_.startup_timeout_s) {
                Enter(MissionState::kAborted, in.now, "start-up checks failed: streams not ready");
            }
            break;
        case MissionState::kExplore:
            if (auto reason = ReturnHomeReason(in)) {
                return_reason_ = *reason;
                Enter(MissionState::kReturnHome, in.now, *reason);
            } else if (auto sighting = BestNewSighting(in)) {
                target_ = sighting;
                cmd.start_servo = true;
                char text[96];
                std::snprintf(text, sizeof text, "sample class %d sighted at (%.1f, %.1f) m",
                              sighting->class_id, sighting->position_m.x(),
                              sighting->position_m.y());
                Enter(MissionState::kApproach, in.now, text);
            }
            break;
        case MissionState::kApproach:
            if (in.servo == ServoOutcome::kArrived) {
                collect_attempts_ = 0;
                collect_requested_ = false;
                Enter(MissionState::kCollect, in.now, "at pick-up distance");
            } else if (in.servo == ServoOutcome::kGaveUp) {
                given_up_.push_back(target_->position_m);
                Enter(MissionState::kExplore, in.now, "approach timed out: place marked");
            } else if (in.servo == ServoOutcome::kBlocked) {
                given_up_.push_back(target_->position_m);
                Enter(MissionState::kExplore, in.now, "approach blocked: place marked");
            } else if (auto reason = ReturnHomeReason(in);
                       reason && reason->rfind("time budget", 0) == 0) {
                given_up_.push_back(target_->position_m);
                return_reason_ = *reason;
                Enter(MissionState::kReturnHome, in.now, *reason);
            }
            break;
        case MissionState::kCollect:
            if (in.collect == CollectOutcome::kCollected && collect_requested_) {
                collected_.push_back(
                    {in.now, target_->position_m, target_->class_id, target_->probability});
                char text[64];
                std::snprintf(text, sizeof text, "sample %zu collected", collected_.size());
                Enter(MissionState::kExplore, in.now, text);
            } else if (in.collect == CollectOutcome::kFailed && collect_requested_) {
                if (collect_attempts_ < params_.max_collect_attempts) {
                    collect_requested_ = false;  // ask again below
                } else {
                    given_up_.push_back(target_->position_m);
                    Enter(MissionState::kExplore, in.now, "collection failed: place marked");
                }
            }
            break;
        case MissionState::kReturnHome:
            if (in.home_reached) Enter(MissionState::kDone, in.now, "home");
            break;
        case MissionState::kDone:
        case MissionState::kAborted:
            break;
    }
    // Entering kCollect (or a failed attempt) asks the collector as soon as
    // the rover is at rest.
    if (state_ == MissionState::kCollect && !collect_requested_ && in.stopped) {
        cmd.request_collect = true;
        collect_requested_ = true;
        ++collect_attempts_;
    }
    cmd.state = state_;
    switch (state_) {
        case MissionState::kExplore:
            cmd.drive = DriveMode::kFollowCoverage;
            break;
        case MissionState::kApproach:
            cmd.drive = DriveMode::kServo;
            cmd.servo_target = target_;
            break;
        case MissionState::kReturnHome:
            cmd.drive = DriveMode::kGoHome;
            break;
        default:
            cmd.drive = DriveMode::kStop;
            break;
    }
    // A new approach starts only on the step that entered kApproach.
    if (state_ != MissionState::kApproach) cmd.start_servo = false;
    return cmd;
}

}  // namespace forager::mission
