#pragma once
// Drive safety gate of the 20 ms control task: decides, each control step, whether the wheels
// may turn. Stop reasons: a sensor or motor-feedback time-out, CAN bus-off, an e-stop input,
// a motor fault. A stop takes effect in the step it is first seen (Gate() returns the zero
// command in that same call); driving resumes only after every source has been healthy
// without interruption for resume_hold_s.
//
// Inputs are values the mission gathers: the time each source was last heard (nullopt:
// never, which counts as timed out), the bus state and the flags. `now` is the control
// step's time on the HAL's monotonic time line. Pure, no allocation.

#include <cstdint>
#include <optional>
#include <string>

#include "control/kinematics/drive_kinematics.hpp"
#include "common/time.hpp"

namespace forager::control {

struct SafetyParams {
    double lidar_timeout_s = 0.3;           // 3 revolutions of the 10 Hz HDL-32E
    double imu_timeout_s = 0.1;             // 10 samples of the 100 Hz IMU
    double motor_feedback_timeout_s = 0.2;  // config/rover.yaml motors.heartbeat_timeout_s
    double resume_hold_s = 1.0;             // all healthy this long before driving again
};

// Stop reasons, as bits of SafetyDecision::reasons.
enum SafetyReason : std::uint32_t {
    kSafetyLidarTimeout = 1u << 0,
    kSafetyImuTimeout = 1u << 1,
    kSafetyMotorFeedbackTimeout = 1u << 2,
    kSafetyCanBusOff = 1u << 3,
    kSafetyEstop = 1u << 4,
    kSafetyMotorFault = 1u << 5,
    kSafetyResumeHold = 1u << 6,  // healthy again, waiting out resume_hold_s
};

struct SafetyInputs {
    std::optional<MonotonicTime> last_lidar;           // last complete scan / packet
    std::optional<MonotonicTime> last_imu;             // last valid IMU sample
    std::optional<MonotonicTime> last_motor_feedback;  // oldest of the wheels' last heartbeats
    bool can_bus_off = false;
    bool estop = false;        // e-stop input asserted
    bool motor_fault = false;  // any wheel in fault (or lost)
};

struct SafetyDecision {
    bool allowed = false;
    std::uint32_t reasons = 0;  // SafetyReason bits; 0 when allowed
    std::uint32_t faults = 0;   // the fault bits seen this step (reasons without the hold)
};

// "lidar-timeout,estop", or "" for none.
std::string SafetyReasonNames(std::uint32_t reasons);

struct SafetyCounters {
    std::uint64_t stops = 0;    // transitions allowed -> stopped
    std::uint64_t resumes = 0;  // transitions stopped -> allowed
};

class SafetySupervisor {
  public:
    explicit SafetySupervisor(const SafetyParams& params = {});

    // The decision for the control step at `now`. Starts stopped (nothing is known healthy
    // until it has been so for resume_hold_s).
    SafetyDecision Update(const SafetyInputs& inputs, MonotonicTime now);

    // Update() and apply: the command unchanged when allowed; otherwise the zero command, and
    // `drive` (if given) reset so that driving resumes from rest through its ramps.
    WheelCommand Gate(const SafetyInputs& inputs, MonotonicTime now, const WheelCommand& command,
                      DriveCommander* drive = nullptr);

    const SafetyDecision& last_decision() const { return last_; }
    const SafetyCounters& counters() const { return counters_; }

  private:
    SafetyParams params_;
    SafetyDecision last_;
    std::optional<MonotonicTime> healthy_since_;
    SafetyCounters counters_;
    bool ever_allowed_ = false;
};

}  // namespace forager::control
