#pragma once
// The replay backend: a hal::Hal whose devices deliver the events of a raw
// recording (drivers/recording, written by `forager run`) at their recorded
// times on virtual time, so the same Rover and Autonomy run on it unchanged.
//
// Devices. The lidar sockets, the IMU serial port and the motor CAN bus are
// the sim backend's (hal/sim), fed from the recording instead of a simulated
// world: on every advance of the VirtualClock (from, to], the events with
// to >= time are taken from the ReplaySource in time order and queued at
// their recorded times, before any task runs at `to`, exactly as the sim
// world queues what fell due. A task at time T thus reads what the recorded
// run's task read at T. The cameras are ReplayCamera below.
//
// What the rover sends is accepted and counted, not acted on: motor CAN
// frames (and the collector's), IMU commands. Recorded sent frames and bytes
// are not replayed (they are the rover's own output); CAN error events are
// replayed as error events (the controller state itself is not changed).
//
// End: a forager run's recording says when its schedule stopped
// (kScheduleEndKey): the replay runs the schedule over the same span
// (recorded_duration(), for RunLimits), so it makes the same task runs. A
// recording without it (the run crashed, or another recorder made it) plays
// until every stream has ended and `tail` more (the tasks take what the last
// events delivered), then the executor is asked to stop.
//
// Times: the clock starts at the recorded run's schedule start (manifest
// key kScheduleStartKey) so the task releases fall where they fell; lidar
// and CAN times are whole microseconds (pcap, candump), below the recorded
// nanoseconds by less than 1 us.
//
// Single-threaded, like the sim backend. ReplayHal must not move (the clock
// listener points at it): it is made by Open.

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "drivers/recording/replay_source.hpp"
#include "hal/hal.hpp"
#include "hal/sim/sim_hal.hpp"

namespace forager::mission {

// Manifest keys: HAL times (ns) at which the recorded run's schedule started
// and stopped.
inline constexpr const char* kScheduleStartKey = "schedule_start_ns";
inline constexpr const char* kScheduleEndKey = "schedule_end_ns";

// A camera that hands out recorded frames. A frame exposed at t is available
// from t + one frame period (the sensor is read out during the next period,
// as with the sim cameras), so a grab at the recorded grab time gets the
// recorded frame. A frame whose time is the sim camera's exposure time of its
// sequence number since Start (start + k / rate, to the nanosecond) is
// available from the sim's time of frame k + 1, computed the same way. Grab returns the newest
// available frame not yet returned (older ones are counted as dropped); frames come from Push, held
// in a ring of kSlots frames whose buffers are reused.
class ReplayCamera final : public hal::Camera {
  public:
    static constexpr std::size_t kSlots = 4;

    explicit ReplayCamera(const hal::Clock* clock) : clock_(clock) {}
    hal::Status Configure(const hal::CameraConfig& config) override;
    hal::Status Start() override;
    void Stop() override { streaming_ = false; }
    hal::IoStatus Grab(hal::CameraFrame* frame, Duration timeout) override;
    hal::Status SetExposure(double exposure_s, double gain_db) override;
    hal::CameraCounters Counters() const override { return counters_; }

    // A recorded frame, copied. The oldest waiting one is dropped when all
    // slots are taken.
    void Push(const hal::CameraFrame& frame);

  private:
    MonotonicTime SimFrameTime(std::uint64_t k) const;
    MonotonicTime AvailableAt(const hal::CameraFrame& frame) const;

    const hal::Clock* clock_;
    double rate_hz_ = 15.0;
    Duration period_{};
    MonotonicTime start_{};
    bool streaming_ = false;
    std::array<hal::CameraFrame, kSlots> slots_;
    std::size_t head_ = 0;  // oldest waiting frame
    std::size_t count_ = 0;
    hal::CameraCounters counters_;
};

struct ReplayHalOptions {
    // As the recorded run's configuration names them (lidar ports come from
    // the recording: each payload carries its port).
    std::string imu_device = "/dev/ttyUSB0";
    std::string can_interface = "can0";
    std::uint32_t lidar_source_address = 0xC0A801C9;  // 192.168.1.201, the HDL-32E default
    // Cameras: one ReplayCamera per camera the recording names (camera.N.name).
    Duration tail = std::chrono::milliseconds(500);
};

struct ReplayCounters {
    std::uint64_t lidar_packets = 0;     // payloads queued at a lidar socket
    std::uint64_t imu_chunks = 0;        // received chunks queued at the serial link
    std::uint64_t can_frames = 0;        // received frames queued at the CAN bus
    std::uint64_t can_errors = 0;        // error events queued
    std::uint64_t camera_frames = 0;     // frames handed to a ReplayCamera
    std::uint64_t undelivered = 0;       // refused: no socket / port closed, queue full, bad camera
    std::uint64_t rover_can_frames = 0;  // frames the rover sent (counted, not acted on)
    std::uint64_t rover_imu_bytes = 0;   // bytes the rover wrote to the IMU
    std::uint64_t recorded_sent = 0;     // recorded rover output passed over
};

class ReplayHal {
  public:
    // Opens the recording folder; fails without a valid manifest (damage to
    // the streams goes to report()).
    static std::unique_ptr<ReplayHal> Open(const std::string& folder,
                                           const ReplayHalOptions& options, hal::Status* status);
    ~ReplayHal();
    ReplayHal(const ReplayHal&) = delete;
    ReplayHal& operator=(const ReplayHal&) = delete;

    hal::Hal& hal() { return sim_.hal; }
    const drivers::recording::ReplayReport& report() const { return source_.report(); }
    const drivers::recording::Manifest& manifest() const { return source_.manifest(); }
    const ReplayCounters& counters() const { return counters_; }
    std::vector<std::string> camera_names() const { return camera_names_; }
    // True once every stream ended (the run then stops after `tail`).
    bool finished() const { return finished_; }
    MonotonicTime start_time() const { return start_; }
    // The recorded run's schedule span; nullopt when the recording lacks it.
    std::optional<Duration> recorded_duration() const { return recorded_duration_; }

  private:
    ReplayHal() = default;
    void OnAdvance(MonotonicTime to);
    void Deliver(const drivers::recording::ReplayEvent& event);

    ReplayHalOptions options_;
    hal::SimHal sim_;
    drivers::recording::ReplaySource source_;
    std::vector<ReplayCamera*> cameras_;  // owned by sim_.hal.cameras
    std::vector<std::string> camera_names_;
    ReplayCounters counters_;
    MonotonicTime start_{};
    std::optional<Duration> recorded_duration_;
    bool finished_ = false;
    MonotonicTime stop_at_{};
    std::array<std::uint8_t, 4096> sent_scratch_{};
};

}  // namespace forager::mission
