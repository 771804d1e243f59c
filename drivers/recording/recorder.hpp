#pragma once
// Recorder: stores every raw sensor stream of a run in one folder (layout and
// time conventions in run_files.hpp) so ReplaySource can feed the same bytes
// back through the same drivers.
//
// It is fed by the caller: whoever owns a device hands the bytes (or frame)
// and their HAL time stamp right after reading them. The recorder opens no
// device and runs no thread; it only writes files.
//
// Recording path contract (the Record* calls):
// - never throws, never blocks on anything but the buffered file write;
// - a fault is a value: the call returns false and the stream's counters say
//   why (errors = write failed, dropped = not written: stream off, failed
//   before, or over the byte budget);
// - after a write error the stream stops (state kFailed), so its file stays a
//   valid prefix of what was recorded; the other streams go on;
// - memory is bounded: stdio buffers sized at Open, one scratch image for
//   camera frames that need a channel swap; files are written as they go and
//   flushed at least every flush_period_s of record time, so a crash loses at
//   most that much (velodyne.pcap: at most libpcap's stdio buffer, a few packets).
//
// Threads: each stream (lidar, imu, can, camera) may be fed from its own
// task, each stream from one task at a time (the byte budget is shared
// atomically). The counters and states are plain values: read a stream's from
// the task that feeds it, or all of them once the feeding stopped. Open and
// Close at start-up / shutdown, while no task records.
// PNG encoding costs milliseconds per frame: record cameras from a task with
// the budget for it, or decimate (camera_decimation; camera k keeps the frames
// whose index is k modulo the decimation, so cameras grabbing in lockstep take
// turns rather than all encoding in the same period).

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <map>
#include <memory>
#include <opencv2/core.hpp>
#include <span>
#include <string>
#include <vector>

#include "drivers/recording/byte_log.hpp"
#include "drivers/velodyne/pcap_io.hpp"
#include "hal/camera.hpp"
#include "hal/can.hpp"
#include "hal/status.hpp"
#include "hal/time.hpp"

namespace forager::drivers::recording {

struct RecorderConfig {
    std::string folder;  // created if missing; existing recording files are replaced
    bool record_lidar = true;
    bool record_imu = true;
    bool record_can = true;
    bool record_cameras = true;
    // Wall-clock minus HAL monotonic time, ns, measured once by the caller at
    // start-up; stamps pcap and candump in Unix time. 0 = unknown (the files
    // then show monotonic time as if it were 1970).
    std::int64_t unix_offset_ns = 0;
    std::string can_interface = "can0";     // interface name in the candump log
    std::string imu_device = "gx3";         // informational, in the manifest
    std::vector<std::string> camera_names;  // by camera id, informational
    int camera_decimation = 1;              // record one frame in n of each camera
    int png_compression = 1;                // 0 (none, fastest) .. 9 (smallest)
    double flush_period_s = 1.0;
    std::uint64_t max_bytes = 0;  // byte budget of the whole recording; 0 = none
    std::size_t stream_buffer_bytes = 1 << 16;
    // More manifest lines for whoever replays the recording (e.g. the HAL
    // time the run's schedule started at); keys must not clash with the
    // recorder's own and hold no '=' or line break.
    std::map<std::string, std::string> extra;
};

enum class StreamState : std::uint8_t {
    kOff,  // not recorded (config) or recorder closed
    kRecording,
    kFailed,  // a write failed; nothing more is written to this stream
    kFull,    // the byte budget is spent
};
const char* ToString(StreamState state);

struct StreamCounters {
    std::uint64_t records = 0;    // written: packets, chunks, frames
    std::uint64_t bytes = 0;      // file bytes written (framing included)
    std::uint64_t errors = 0;     // write failures
    std::uint64_t dropped = 0;    // offered but not written (off, failed, full, bad input)
    std::uint64_t decimated = 0;  // camera frames left out on purpose
};

enum class RecorderState : std::uint8_t {
    kClosed,
    kRecording,  // every enabled stream is recording
    kDegraded,   // at least one enabled stream failed or is full
};
const char* ToString(RecorderState state);

class Recorder {
  public:
    Recorder();
    ~Recorder();
    Recorder(const Recorder&) = delete;
    Recorder& operator=(const Recorder&) = delete;

    // Start-up: creates the folder, the files of the enabled streams and the
    // manifest. Fails (and records nothing) when the folder or a file cannot
    // be created.
    hal::Status Open(const RecorderConfig& config);

    // Each Record* returns true when the record was written, false when not
    // (the stream's counters and state say why; a decimated camera frame is
    // counted in `decimated`). Bad input (empty or oversize payload, CAN id or
    // length out of range, a camera frame whose geometry does not fit its
    // buffer, camera id outside 0..15) is dropped without stopping the stream.

    // One Velodyne UDP payload as received on `port` (2368 data, 8308 position).
    bool RecordLidar(std::span<const std::uint8_t> payload, std::uint16_t port,
                     MonotonicTime receive_time);
    // IMU serial bytes as read (or, sent = true, as written to the unit).
    bool RecordImu(std::span<const std::uint8_t> bytes, MonotonicTime time, bool sent = false);
    // A CAN frame at frame.time, received or (sent = true) sent by the rover.
    bool RecordCan(const hal::CanFrame& frame, bool sent = false);
    bool RecordCanError(const hal::CanError& error);
    bool RecordCanEvent(const hal::CanEvent& event);
    // A camera frame exactly as grabbed (raw Bayer stays raw), rows without padding.
    bool RecordCameraFrame(int camera_id, const hal::CameraFrame& frame);

    // Sets (or replaces) an extra manifest line, written by Close: what is
    // known only at the end (e.g. the time the run's schedule stopped). Call
    // while no task records; same key rules as RecorderConfig::extra.
    void SetManifestValue(const std::string& key, const std::string& value) {
        config_.extra[key] = value;
    }
    // Pushes buffered data of every stream to the files (also done on a timer).
    void Flush();
    // Flushes and closes every file; the status reports write errors of the run.
    hal::Status Close();

    RecorderState state() const;
    StreamState lidar_state() const { return lidar_.state; }
    StreamState imu_state() const { return imu_.state; }
    StreamState can_state() const { return can_.state; }
    StreamState camera_state() const { return camera_.state; }
    const StreamCounters& lidar_counters() const { return lidar_.counters; }
    const StreamCounters& imu_counters() const { return imu_.counters; }
    const StreamCounters& can_counters() const { return can_.counters; }
    const StreamCounters& camera_counters() const { return camera_.counters; }
    std::uint64_t total_bytes() const { return used_bytes_.load(); }
    const RecorderConfig& config() const { return config_; }
    // First error message of each stream, for the run report (empty = none).
    std::string lidar_error() const { return lidar_.error; }
    std::string imu_error() const { return imu_.error; }
    std::string can_error() const { return can_.error; }
    std::string camera_error() const { return camera_.error; }

  private:
    struct Stream {
        StreamState state = StreamState::kOff;
        StreamCounters counters;
        std::string error;
        MonotonicTime last_flush{};
        bool flushed_once = false;
    };

    // Admission of `bytes` more: false (and counted as dropped) when the
    // stream is not recording or the budget would be exceeded.
    bool Admit(Stream* stream, std::uint64_t bytes);
    void Fail(Stream* stream, const std::string& why);
    bool FlushDue(Stream* stream, MonotonicTime time);
    bool WriteLine(std::FILE* file, Stream* stream, const char* line, std::size_t length);
    bool RecordCandump(const void* candump_record, MonotonicTime time);
    hal::Status WriteManifest(bool complete) const;

    RecorderConfig config_;
    bool opened_ = false;            // files may be open: Close has work to do
    bool manifest_written_ = false;  // Open completed: Close rewrites the manifest
    std::int64_t unix_offset_ns_ = 0;
    std::atomic<std::uint64_t> used_bytes_{0};

    Stream lidar_;
    velodyne::PcapWriter pcap_;

    Stream imu_;
    ByteLogWriter imu_log_;

    Stream can_;
    std::FILE* can_file_ = nullptr;
    std::vector<char> can_buffer_;

    Stream camera_;
    std::FILE* index_file_ = nullptr;
    std::vector<char> index_buffer_;
    std::vector<std::uint64_t> camera_frames_seen_;     // by camera id
    std::vector<std::uint64_t> camera_frames_written_;  // by camera id
    std::vector<bool> camera_folder_made_;
    std::vector<int> png_params_;
    std::vector<std::uint8_t> png_buffer_;  // encoded frame, capacity kept
    cv::Mat scratch_;                       // RGB8 -> BGR for the PNG encoder
};

}  // namespace forager::drivers::recording
