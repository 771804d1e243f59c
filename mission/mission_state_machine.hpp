#pragma once
// The mission's decisions (the paper's section 5 integration, the challenge's
// rules): start-up checks -> explore (follow the coverage path, replanned on
// map updates) -> approach a detected sample -> collect -> resume exploring ->
// return home when every expected sample is found, the area is covered, or
// the time budget requires it.
//
// Pure logic over values, stepped by the mission task every 100 ms: it reads
// what the other tasks report (health, coverage progress, detections in the
// map frame, servoing and collection outcomes, distance home) and says what
// the drive should do. Sample bookkeeping lives here too: where samples were
// collected, where an approach was given up (not approached again), so one
// sample seen by three cameras over many frames is approached once.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "hal/time.hpp"

namespace forager::mission {

enum class MissionState : std::uint8_t {
    kStartup,     // waiting for every sensor stream, wheels held at zero
    kExplore,     // following the coverage path
    kApproach,    // visual servoing towards a detected sample
    kCollect,     // stopped at the sample, collection requested
    kReturnHome,  // driving back to the start
    kDone,        // home, stopped
    kAborted,     // start-up checks failed or an unrecoverable fault: stopped
};
const char* ToString(MissionState state);

// What the drive is told to do this step.
enum class DriveMode : std::uint8_t { kStop, kFollowCoverage, kServo, kGoHome };
const char* ToString(DriveMode mode);

// kGaveUp: time-out or target lost; kBlocked: the rover stopped making progress (held).
enum class ServoOutcome : std::uint8_t { kNone, kTracking, kArrived, kGaveUp, kBlocked };
enum class CollectOutcome : std::uint8_t { kNone, kPending, kCollected, kFailed };

// A confident detection, already placed in the map frame by the caller.
struct SampleSighting {
    MonotonicTime time{};
    Eigen::Vector2d position_m = Eigen::Vector2d::Zero();  // map frame
    int class_id = 0;
    double probability = 0.0;
};

struct MissionInputs {
    MonotonicTime now{};
    bool streams_ready = false;  // lidar, IMU and motors all heard from and healthy
    bool healthy = true;         // no fault holding now (the safety supervisor stops the wheels)
    bool coverage_done = false;  // the replanner has no sector left
    Eigen::Vector2d position_m = Eigen::Vector2d::Zero();  // rover, map frame
    std::vector<SampleSighting> sightings;                 // since the last step
    ServoOutcome servo = ServoOutcome::kNone;
    CollectOutcome collect = CollectOutcome::kNone;
    bool stopped = false;             // the wheels are at rest (the arm needs it)
    double distance_home_m = 0.0;     // along the planned way home, or straight line
    bool home_reached = false;        // within the home tolerance and stopped
};

struct MissionParams {
    double time_budget_s = 7200.0;    // the challenge: 2 hours from the start
    int expected_samples = 10;        // go home once this many are collected
    double startup_timeout_s = 20.0;  // streams must be ready by then, else abort
    double return_speed_mps = 1.0;    // to estimate the time the way home takes
    double return_margin_s = 120.0;   // leave for home this much before it is needed
    double min_probability = 0.6;     // sightings below this are ignored
    // A sample is approached only once this many sightings (any camera, any
    // frame) fell within confirm_radius_m of each other, the newest within
    // confirm_window_s of the oldest kept: a lone false detection in one
    // frame (glare, a flower at one angle) does not send the rover off its path.
    int confirm_sightings = 3;
    double confirm_radius_m = 1.0;
    double confirm_window_s = 3.0;
    // Sightings within this distance of a collected sample or a given-up
    // place belong to it and start no new approach.
    double same_sample_radius_m = 1.5;
    int max_collect_attempts = 2;     // then the place is given up
};

struct CollectedSample {
    MonotonicTime time{};
    Eigen::Vector2d position_m = Eigen::Vector2d::Zero();
    int class_id = 0;
    double probability = 0.0;
};

struct MissionEvent {
    MonotonicTime time{};
    MissionState from = MissionState::kStartup;
    MissionState to = MissionState::kStartup;
    std::string reason;
};

struct MissionCommand {
    MissionState state = MissionState::kStartup;
    DriveMode drive = DriveMode::kStop;
    std::optional<SampleSighting> servo_target;  // set when an approach starts
    bool start_servo = false;                    // a new approach: reset the servo
    bool request_collect = false;                // ask the collector, once per attempt
};

class MissionStateMachine {
  public:
    explicit MissionStateMachine(MissionParams params = {});

    MissionCommand Step(const MissionInputs& in);

    MissionState state() const { return state_; }
    const std::vector<CollectedSample>& collected() const { return collected_; }
    const std::vector<Eigen::Vector2d>& given_up() const { return given_up_; }
    const std::vector<MissionEvent>& events() const { return events_; }
    // Why the rover went home (empty before).
    const std::string& return_reason() const { return return_reason_; }
    std::optional<MonotonicTime> start_time() const { return start_; }

  private:
    // Sightings of one place, merged until they confirm a sample.
    struct Candidate {
        Eigen::Vector2d position_sum_m = Eigen::Vector2d::Zero();
        int count = 0;
        MonotonicTime first_seen{};
        MonotonicTime last_seen{};
        std::vector<double> class_weight;  // summed probability per class id
        double best_probability = 0.0;
        Eigen::Vector2d Mean() const { return position_sum_m / static_cast<double>(count); }
    };

    void Enter(MissionState next, MonotonicTime now, std::string reason);
    void Accumulate(const MissionInputs& in);
    bool Known(const Eigen::Vector2d& p) const;
    // The nearest confirmed, not yet known place (its candidate is consumed).
    std::optional<SampleSighting> BestNewSighting(const MissionInputs& in);
    std::optional<std::string> ReturnHomeReason(const MissionInputs& in) const;

    MissionParams params_;
    MissionState state_ = MissionState::kStartup;
    std::optional<MonotonicTime> start_;
    std::optional<SampleSighting> target_;
    int collect_attempts_ = 0;
    bool collect_requested_ = false;
    std::vector<CollectedSample> collected_;
    std::vector<Eigen::Vector2d> given_up_;
    std::vector<MissionEvent> events_;
    std::vector<Candidate> candidates_;  // bounded: kMaxCandidates
    std::string return_reason_;
};

}  // namespace forager::mission
