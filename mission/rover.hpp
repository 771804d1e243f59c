#pragma once
// The rover stack on the static schedule: owns the per-device task state,
// binds the task bodies of mission/schedule_table to the HAL devices, and
// keeps the health picture (which streams are alive, which faults hold).
//
// Safety rule (control issue): on a lidar, IMU or motor-feedback time-out,
// a CAN bus-off or an external stop request, the wheels are commanded to zero
// within one control period and stay there until every stream is healthy.

#include <array>
#include <atomic>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "drivers/microstrain/imu_driver.hpp"
#include "drivers/motor/odrive_motors.hpp"
#include "drivers/velodyne/model_detector.hpp"
#include "drivers/velodyne/scan_assembler.hpp"
#include "hal/hal.hpp"
#include "hal/log.hpp"
#include "hal/spsc_queue.hpp"
#include "mission/config/rover_config.hpp"

namespace forager::drivers::recording {
class Recorder;
}

namespace forager::mission {

enum class Fault : std::uint32_t {
    kLidarTimeout = 1u << 0,
    kImuTimeout = 1u << 1,
    kMotorTimeout = 1u << 2,
    kCanBusOff = 1u << 3,
    kStopRequested = 1u << 4,
    kLidarRefused = 1u << 5,    // the stream is not the configured sensor model
    kMotorFault = 1u << 6,      // a wheel controller reported a fault or was lost
};

std::string DescribeFaults(std::uint32_t faults);

struct StreamHealth {
    std::uint64_t messages = 0;       // datagrams, reads, CAN frames, camera frames
    std::uint64_t bytes = 0;
    std::uint64_t io_errors = 0;
    MonotonicTime last_message{};
    bool seen = false;
};

// Fingerprints (FNV-1a) of what the drivers decoded, so a replay can be
// checked against the run it replays message by message. Lidar: per
// revolution its point count, cut flags, packet count and every 16th point's
// coordinates, ring and intensity (not the times: pcap keeps microseconds).
// IMU: per sample its receive time (ns), device ticks, rates, acceleration,
// roll and pitch. Odometry: per wheel odometry event its wheel, receive time
// in whole microseconds (candump's resolution), position and velocity.
struct DecodedDigest {
    static constexpr std::uint64_t kEmpty = 14695981039346656037ull;
    std::uint64_t lidar = kEmpty;
    std::uint64_t lidar_points = 0;  // points of every assembled revolution
    std::uint64_t imu = kEmpty;
    std::uint64_t odometry = kEmpty;
};

struct RoverStatus {
    StreamHealth lidar, lidar_position, imu, motors;
    std::array<StreamHealth, 3> cameras;
    std::uint64_t scans = 0;                 // revolutions assembled
    std::uint64_t full_revolutions = 0;
    std::size_t last_scan_points = 0;
    std::uint64_t imu_samples = 0;
    drivers::microstrain::ImuSample last_imu;
    std::uint64_t odometry_messages = 0;
    std::uint64_t motor_faults = 0;
    std::uint32_t faults = 0;          // Fault bits holding now
    std::uint32_t faults_ever = 0;     // every Fault bit that held at some time
    std::uint64_t zero_velocity_commands = 0;
    DecodedDigest digest;
    // Raw reads the recorder did not take (write error, byte budget, stream
    // off after a failure); the recorder's counters say which stream.
    std::uint64_t recording_faults = 0;
};

// What the rover's device tasks hand on to the autonomy (mission/autonomy):
// called on the thread of the task that produced the data (imu_read: fast
// group, motor_io: control group, camera_<name>: camera group). Listeners
// pass data between groups through queues or latest-value slots.
class RoverListener {
public:
    virtual ~RoverListener() = default;
    virtual void OnImuSample(const drivers::microstrain::ImuSample& sample) { (void)sample; }
    // Mean wheel speed of each side (rad/s, positive forward) from the
    // controllers' feedback, at the time of the newest feedback frame.
    virtual void OnWheelSpeeds(double left_rad_s, double right_rad_s, MonotonicTime time) {
        (void)left_rad_s;
        (void)right_rad_s;
        (void)time;
    }
    // A CAN frame that is not the wheel controllers' (the sample collector).
    virtual void OnOtherCanFrame(const hal::CanFrame& frame) { (void)frame; }
};

class Rover {
public:
    Rover(const RoverConfig& config, hal::Hal* hal, hal::Logger* log);

    // Opens every device; the message names each one that failed.
    hal::Status Open();
    // Binds the body of every task in the rover's table.
    void BindTasks(hal::Schedule* schedule);
    // Closes the devices after commanding zero velocity.
    void Close();

    // Async-signal-safe: the next watchdog run stops the wheels and the run.
    void RequestStop() { stop_requested_.store(true, std::memory_order_relaxed); }
    const RoverStatus& status() const { return status_; }
    // Wheel speed set-points (rad/s, left wheels then right), held until
    // changed; the watchdogs override them with zero while a fault holds.
    void SetWheelSpeeds(double left_rad_s, double right_rad_s);
    std::vector<std::string> CameraNames() const;

    void SetListener(RoverListener* listener) { listener_ = listener; }
    // Every raw read (UDP payloads, IMU bytes read and written, CAN frames
    // received and sent, camera frames) goes to `recorder` right after the
    // I/O, from the task that did it. Set before BindTasks; the recorder is
    // opened and closed by the caller and outlives the run. A refused record
    // is counted in RoverStatus::recording_faults and never stops the rover.
    void SetRecorder(drivers::recording::Recorder* recorder) { recorder_ = recorder; }
    // The revolution completed by the last lidar_packets run, once: valid
    // until the next lidar_packets run (tasks of the lidar group after it).
    const drivers::velodyne::Scan* TakeScan();
    // The frame grabbed by the last camera_<index> run, once: valid until
    // that camera's next grab (tasks of the camera group after it).
    const hal::CameraFrame* TakeFrame(std::size_t index);
    // Queues a frame for the motor bus; sent by the next motor_io run.
    // False when the queue is full.
    bool QueueCanFrame(const hal::CanFrame& frame) { return can_out_.TryPush(frame); }
    // Wheel feedback: the oldest of the wheels' newest frames (nullopt before
    // every wheel was heard), for the safety supervisor.
    std::optional<MonotonicTime> OldestWheelFeedback() const { return oldest_wheel_feedback_; }
    bool AnyWheelFault() const { return any_wheel_fault_; }
    hal::CanBusState BusState() const { return bus_state_; }

private:
    void ImuRead(MonotonicTime now);
    void MotorIo(MonotonicTime now);
    void Watchdogs(MonotonicTime now);
    void LidarPackets(MonotonicTime now);
    void CameraGrab(std::size_t index, MonotonicTime now);
    void Health(MonotonicTime now);
    void StatusReport(MonotonicTime now);
    void CommandZeroVelocity(MonotonicTime now);
    void SetFault(Fault fault, bool active, const char* what);
    // Device writes that the recorder sees too.
    hal::IoStatus SendCan(const hal::CanFrame& frame, MonotonicTime now);
    hal::IoStatus WriteImu(std::span<const std::uint8_t> bytes, MonotonicTime now);
    void Recorded(bool ok) {
        if (!ok) ++status_.recording_faults;
    }

    const RoverConfig& config_;
    hal::Hal* hal_;
    hal::Logger* log_;
    RoverStatus status_;
    std::atomic<bool> stop_requested_{false};
    MonotonicTime started_{};
    bool started_set_ = false;
    drivers::velodyne::ModelDetector lidar_detector_;
    drivers::velodyne::ScanAssembler scan_assembler_;
    drivers::microstrain::ImuDriver imu_driver_;
    drivers::motor::OdriveMotors motors_;
    bool motors_started_ = false;
    bool imu_started_ = false;
    double left_rad_s_ = 0.0;
    double right_rad_s_ = 0.0;
    // Buffers sized once; the fast and control loops do not allocate.
    std::vector<std::uint8_t> datagram_;
    std::vector<std::uint8_t> serial_;
    std::array<hal::CameraFrame, 3> frames_;
    std::array<bool, 3> frame_fresh_{};
    bool scan_fresh_ = false;
    RoverListener* listener_ = nullptr;
    drivers::recording::Recorder* recorder_ = nullptr;
    hal::SpscQueue<hal::CanFrame, 16> can_out_;
    std::optional<MonotonicTime> oldest_wheel_feedback_;
    bool any_wheel_fault_ = false;
    hal::CanBusState bus_state_ = hal::CanBusState::kErrorActive;
};

}  // namespace forager::mission
