#include "drivers/recording/recorder.hpp"

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <exception>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <system_error>

#include "drivers/camera/frame_conversion.hpp"
#include "drivers/can_log/candump.hpp"
#include "drivers/recording/run_files.hpp"

namespace forager::drivers::recording {
namespace fs = std::filesystem;

const char* ToString(StreamState state) {
    switch (state) {
        case StreamState::kOff:
            return "off";
        case StreamState::kRecording:
            return "recording";
        case StreamState::kFailed:
            return "failed";
        case StreamState::kFull:
            return "full";
    }
    return "?";
}

const char* ToString(RecorderState state) {
    switch (state) {
        case RecorderState::kClosed:
            return "closed";
        case RecorderState::kRecording:
            return "recording";
        case RecorderState::kDegraded:
            return "degraded";
    }
    return "?";
}

namespace {

std::string Errno() { return std::strerror(errno); }

std::FILE* OpenBuffered(const fs::path& path, std::vector<char>* buffer, std::size_t bytes) {
    std::FILE* f = std::fopen(path.c_str(), "wb");
    if (f == nullptr) return nullptr;
    buffer->assign(std::max<std::size_t>(bytes, 512), 0);
    std::setvbuf(f, buffer->data(), _IOFBF, buffer->size());
    return f;
}

bool CloseFile(std::FILE** file) {
    if (*file == nullptr) return true;
    const bool flushed = std::fflush(*file) == 0;
    const bool closed = std::fclose(*file) == 0;
    *file = nullptr;
    return flushed && closed;
}

// Unix-epoch time of a monotonic stamp; candump and pcap have no time before 1970.
std::int64_t LogTimeNs(MonotonicTime t, std::int64_t offset_ns) {
    return std::max<std::int64_t>(0, t.time_since_epoch().count() + offset_ns);
}

}  // namespace

Recorder::Recorder() = default;

Recorder::~Recorder() { Close(); }

hal::Status Recorder::WriteManifest(bool complete) const {
    Manifest m;
    for (const auto& [key, value] : config_.extra) m.values[key] = value;
    m.values["format"] = kManifestFormat;
    m.values["version"] = std::to_string(kManifestVersion);
    m.values["unix_offset_ns"] = std::to_string(unix_offset_ns_);
    m.values["complete"] = complete ? "true" : "false";
    if (config_.record_lidar) m.values["lidar"] = kLidarFile;
    if (config_.record_imu) {
        m.values["imu"] = kImuFile;
        m.values["imu_device"] = config_.imu_device;
    }
    if (config_.record_can) {
        m.values["can"] = kCanFile;
        m.values["can_interface"] = config_.can_interface;
    }
    if (config_.record_cameras) {
        m.values["camera_index"] = kCameraIndexFile;
        m.values["camera_decimation"] = std::to_string(config_.camera_decimation);
        for (std::size_t i = 0; i < config_.camera_names.size(); ++i) {
            m.values["camera." + std::to_string(i) + ".name"] = config_.camera_names[i];
        }
    }
    auto counts = [&](const char* name, const Stream& s) {
        m.values[std::string(name) + ".state"] = ToString(s.state);
        m.values[std::string(name) + ".records"] = std::to_string(s.counters.records);
        m.values[std::string(name) + ".bytes"] = std::to_string(s.counters.bytes);
        m.values[std::string(name) + ".errors"] = std::to_string(s.counters.errors);
        m.values[std::string(name) + ".dropped"] = std::to_string(s.counters.dropped);
    };
    counts("lidar", lidar_);
    counts("imu", imu_);
    counts("can", can_);
    counts("camera", camera_);
    const fs::path path = fs::path(config_.folder) / kManifestFile;
    std::FILE* f = std::fopen(path.c_str(), "wb");
    if (f == nullptr) return hal::Status::Error("cannot write " + path.string() + ": " + Errno());
    const std::string text = m.Format();
    const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
    if (!CloseFile(&f) || !ok) {
        return hal::Status::Error("cannot write " + path.string() + ": " + Errno());
    }
    return hal::Status::Ok();
}

hal::Status Recorder::Open(const RecorderConfig& config) {
    Close();
    config_ = config;
    config_.camera_decimation = std::max(1, config_.camera_decimation);
    config_.png_compression = std::clamp(config_.png_compression, 0, 9);
    if (!(config_.flush_period_s >= 0.0)) config_.flush_period_s = 1.0;
    unix_offset_ns_ = RoundToMicroseconds(config.unix_offset_ns);
    used_bytes_ = 0;
    lidar_ = imu_ = can_ = camera_ = Stream{};
    if (config_.folder.empty()) return hal::Status::Error("recorder: no folder given");
    can_log::CandumpRecord probe;
    if (config_.record_can && !probe.SetInterface(config_.can_interface)) {
        return hal::Status::Error("recorder: CAN interface name '" + config_.can_interface +
                                  "' is not 1..15 characters without spaces");
    }
    const fs::path folder(config_.folder);
    std::error_code ec;
    fs::create_directories(folder, ec);
    if (ec)
        return hal::Status::Error("recorder: cannot create " + folder.string() + ": " +
                                  ec.message());
    opened_ = true;

    auto fail_open = [&](const std::string& why) {
        Close();
        return hal::Status::Error("recorder: " + why);
    };
    if (config_.record_lidar) {
        if (hal::Status s = pcap_.Open((folder / kLidarFile).string()); !s)
            return fail_open(s.message());
        lidar_.state = StreamState::kRecording;
    }
    if (config_.record_imu) {
        if (hal::Status s =
                imu_log_.Open((folder / kImuFile).string(), "imu", config_.stream_buffer_bytes);
            !s) {
            return fail_open(s.message());
        }
        imu_.state = StreamState::kRecording;
    }
    if (config_.record_can) {
        can_file_ = OpenBuffered(folder / kCanFile, &can_buffer_, config_.stream_buffer_bytes);
        if (can_file_ == nullptr)
            return fail_open("cannot create " + (folder / kCanFile).string() + ": " + Errno());
        can_.state = StreamState::kRecording;
    }
    if (config_.record_cameras) {
        fs::create_directories(folder / kCameraFolder, ec);
        if (ec) return fail_open("cannot create the camera folder: " + ec.message());
        index_file_ =
            OpenBuffered(folder / kCameraIndexFile, &index_buffer_, config_.stream_buffer_bytes);
        if (index_file_ == nullptr) return fail_open("cannot create the camera index: " + Errno());
        const std::string header = std::string(kCameraIndexHeader) + "\n";
        if (std::fwrite(header.data(), 1, header.size(), index_file_) != header.size()) {
            return fail_open("cannot write the camera index: " + Errno());
        }
        camera_.counters.bytes = header.size();
        used_bytes_ += header.size();
        camera_frames_seen_.assign(kMaxCameras, 0);
        camera_frames_written_.assign(kMaxCameras, 0);
        camera_folder_made_.assign(kMaxCameras, false);
        png_params_ = {cv::IMWRITE_PNG_COMPRESSION, config_.png_compression};
        png_buffer_.reserve(1 << 20);
        camera_.state = StreamState::kRecording;
    }
    if (hal::Status s = WriteManifest(false); !s) return fail_open(s.message());
    manifest_written_ = true;
    return hal::Status::Ok();
}

RecorderState Recorder::state() const {
    const Stream* streams[] = {&lidar_, &imu_, &can_, &camera_};
    bool any = false;
    bool degraded = false;
    for (const Stream* s : streams) {
        if (s->state != StreamState::kOff) any = true;
        if (s->state == StreamState::kFailed || s->state == StreamState::kFull) degraded = true;
    }
    if (!any) return RecorderState::kClosed;
    return degraded ? RecorderState::kDegraded : RecorderState::kRecording;
}

bool Recorder::Admit(Stream* stream, std::uint64_t bytes) {
    if (stream->state != StreamState::kRecording) {
        ++stream->counters.dropped;
        return false;
    }
    const std::uint64_t before = used_bytes_.fetch_add(bytes);
    if (config_.max_bytes > 0 && before + bytes > config_.max_bytes) {
        used_bytes_.fetch_sub(bytes);
        stream->state = StreamState::kFull;
        ++stream->counters.dropped;
        return false;
    }
    return true;
}

void Recorder::Fail(Stream* stream, const std::string& why) {
    ++stream->counters.errors;
    ++stream->counters.dropped;
    stream->state = StreamState::kFailed;
    if (stream->error.empty()) stream->error = why;
}

bool Recorder::FlushDue(Stream* stream, MonotonicTime time) {
    if (!stream->flushed_once) {
        stream->flushed_once = true;
        stream->last_flush = time;
        return false;
    }
    if (ToSeconds(time - stream->last_flush) < config_.flush_period_s) return false;
    stream->last_flush = time;
    return true;
}

bool Recorder::WriteLine(std::FILE* file, Stream* stream, const char* line, std::size_t length) {
    if (std::fwrite(line, 1, length, file) != length || std::fputc('\n', file) == EOF) {
        Fail(stream, "write failed: " + Errno());
        return false;
    }
    ++stream->counters.records;
    stream->counters.bytes += length + 1;
    return true;
}

bool Recorder::RecordLidar(std::span<const std::uint8_t> payload, std::uint16_t port,
                           MonotonicTime receive_time) {
    // Bad input is not a write failure: count it, keep the stream going.
    if (payload.empty() || payload.size() > 65507) {
        ++lidar_.counters.dropped;
        return false;
    }
    const std::uint64_t file_bytes = 16 + velodyne::kFrameHeaderBytes + payload.size();
    if (!Admit(&lidar_, file_bytes)) return false;
    const hal::Status s = pcap_.Write(payload, port, LogTimeNs(receive_time, unix_offset_ns_));
    if (!s) {
        used_bytes_.fetch_sub(file_bytes);
        Fail(&lidar_, s.message());
        return false;
    }
    ++lidar_.counters.records;
    lidar_.counters.bytes += file_bytes;
    return true;
}

bool Recorder::RecordImu(std::span<const std::uint8_t> bytes, MonotonicTime time, bool sent) {
    if (bytes.empty()) {
        ++imu_.counters.dropped;
        return false;
    }
    const std::uint64_t records = (bytes.size() + kMaxRecordBytes - 1) / kMaxRecordBytes;
    const std::uint64_t file_bytes = records * kByteLogRecordHeaderBytes + bytes.size();
    if (!Admit(&imu_, file_bytes)) return false;
    if (!imu_log_.Write(time, bytes, sent ? Direction::kSent : Direction::kReceived)) {
        Fail(&imu_, "write to " + std::string(kImuFile) + " failed: " + Errno());
        return false;
    }
    imu_.counters.records += records;
    imu_.counters.bytes += file_bytes;
    if (FlushDue(&imu_, time) && !imu_log_.Flush()) {
        Fail(&imu_, "flush of " + std::string(kImuFile) + " failed: " + Errno());
        return false;
    }
    return true;
}

bool Recorder::RecordCandump(const void* candump_record, MonotonicTime time) {
    const auto& record = *static_cast<const can_log::CandumpRecord*>(candump_record);
    std::array<char, can_log::kMaxFormattedChars> line{};
    const std::size_t length = can_log::FormatLine(record, line);
    if (length == 0) {  // not a frame the format can hold (id or length out of range)
        ++can_.counters.dropped;
        return false;
    }
    if (!Admit(&can_, length + 1)) return false;
    if (!WriteLine(can_file_, &can_, line.data(), length)) return false;
    if (FlushDue(&can_, time) && std::fflush(can_file_) != 0) {
        Fail(&can_, "flush of " + std::string(kCanFile) + " failed: " + Errno());
        return false;
    }
    return true;
}

bool Recorder::RecordCan(const hal::CanFrame& frame, bool sent) {
    if (frame.length > 8 || frame.id > (frame.extended ? 0x1FFFFFFFu : 0x7FFu)) {
        ++can_.counters.dropped;
        return false;
    }
    const can_log::CandumpRecord r = can_log::MakeRecord(
        LogTimeNs(frame.time, unix_offset_ns_), config_.can_interface, frame, sent ? 'T' : 'R');
    return RecordCandump(&r, frame.time);
}

bool Recorder::RecordCanError(const hal::CanError& error) {
    can_log::CandumpRecord r;
    r.kind = can_log::CandumpRecord::Kind::kError;
    r.time_ns = LogTimeNs(error.time, unix_offset_ns_);
    r.SetInterface(config_.can_interface);
    r.error = error;
    r.error_length = 8;
    r.direction = 'R';
    return RecordCandump(&r, error.time);
}

bool Recorder::RecordCanEvent(const hal::CanEvent& event) {
    return event.kind == hal::CanEvent::Kind::kFrame ? RecordCan(event.frame)
                                                     : RecordCanError(event.error);
}

bool Recorder::RecordCameraFrame(int camera_id, const hal::CameraFrame& frame) {
    if (camera_id < 0 || camera_id >= kMaxCameras ||
        camera::CheckFrame(frame) != camera::ConvertStatus::kOk) {
        ++camera_.counters.dropped;
        return false;
    }
    if (camera_.state != StreamState::kRecording) {
        ++camera_.counters.dropped;
        return false;
    }
    const auto id = static_cast<std::size_t>(camera_id);
    // Camera k keeps frames k, k + n, k + 2n, ... (n = camera_decimation): cameras
    // that grab in lockstep do not all encode a PNG in the same period.
    const auto decimation = static_cast<std::uint64_t>(config_.camera_decimation);
    if (camera_frames_seen_[id]++ % decimation != id % decimation) {
        ++camera_.counters.decimated;
        return false;
    }
    // The bytes as they came: grey for 1-byte formats and for YUYV (2 x width),
    // colour (BGR, as PNG viewers expect it) for RGB8 / BGR8.
    cv::Mat image = camera::WrapFrame(frame);
    if (frame.format == hal::PixelFormat::kYuv422) {
        image = cv::Mat(frame.height, 2 * frame.width, CV_8UC1, image.data, frame.stride);
    }
    try {
        if (frame.format == hal::PixelFormat::kRgb8) {
            cv::cvtColor(image, scratch_, cv::COLOR_RGB2BGR);
            image = scratch_;
        }
        if (!cv::imencode(".png", image, png_buffer_, png_params_)) {
            Fail(&camera_, "PNG encoding failed");
            return false;
        }
    } catch (const std::exception& e) {
        Fail(&camera_, std::string("PNG encoding failed: ") + e.what());
        return false;
    }

    const fs::path camera_folder = fs::path(config_.folder) / kCameraFolder;
    const std::string sub = "cam" + std::to_string(camera_id);
    if (!camera_folder_made_[id]) {
        std::error_code ec;
        fs::create_directories(camera_folder / sub, ec);
        if (ec) {
            Fail(&camera_, "cannot create " + (camera_folder / sub).string() + ": " + ec.message());
            return false;
        }
        camera_folder_made_[id] = true;
    }
    std::array<char, 16> name{};
    std::snprintf(name.data(), name.size(), "%08llu.png",
                  static_cast<unsigned long long>(camera_frames_written_[id]));
    CameraIndexEntry entry;
    entry.file = sub + "/" + name.data();
    entry.camera = camera_id;
    entry.sequence = frame.sequence;
    entry.time_ns = frame.time.time_since_epoch().count();
    entry.format = frame.format;
    entry.exposure_s = frame.exposure_s;
    entry.gain_db = frame.gain_db;
    std::array<char, 512> line{};
    const std::size_t length = FormatIndexLine(entry, line.data(), line.size());
    if (!Admit(&camera_, png_buffer_.size() + length + 1)) return false;

    const fs::path path = camera_folder / entry.file;
    std::FILE* f = std::fopen(path.c_str(), "wb");
    if (f == nullptr) {
        Fail(&camera_, "cannot create " + path.string() + ": " + Errno());
        return false;
    }
    const bool written =
        std::fwrite(png_buffer_.data(), 1, png_buffer_.size(), f) == png_buffer_.size();
    if (!CloseFile(&f) || !written) {
        Fail(&camera_, "cannot write " + path.string() + ": " + Errno());
        return false;
    }
    // The index line goes after the image is complete: an index line always names a whole PNG.
    camera_.counters.bytes += png_buffer_.size();
    if (!WriteLine(index_file_, &camera_, line.data(), length)) return false;
    ++camera_frames_written_[id];
    if (FlushDue(&camera_, frame.time) && std::fflush(index_file_) != 0) {
        Fail(&camera_, "flush of the camera index failed: " + Errno());
        return false;
    }
    return true;
}

void Recorder::Flush() {
    if (imu_.state == StreamState::kRecording && !imu_log_.Flush()) {
        Fail(&imu_, "flush of " + std::string(kImuFile) + " failed: " + Errno());
    }
    if (can_file_ != nullptr && can_.state == StreamState::kRecording &&
        std::fflush(can_file_) != 0) {
        Fail(&can_, "flush of " + std::string(kCanFile) + " failed: " + Errno());
    }
    if (index_file_ != nullptr && camera_.state == StreamState::kRecording &&
        std::fflush(index_file_) != 0) {
        Fail(&camera_, "flush of the camera index failed: " + Errno());
    }
}

hal::Status Recorder::Close() {
    if (!opened_) return hal::Status::Ok();
    std::string errors;
    auto note = [&](const char* what, const std::string& why) {
        if (!why.empty()) errors += std::string(errors.empty() ? "" : "; ") + what + ": " + why;
    };
    if (hal::Status s = pcap_.Close(); !s) {
        ++lidar_.counters.errors;
        note("lidar", s.message());
    }
    if (imu_log_.is_open()) {
        if (hal::Status s = imu_log_.Close(); !s) {
            ++imu_.counters.errors;
            note("imu", s.message());
        }
    }
    if (!CloseFile(&can_file_)) {
        ++can_.counters.errors;
        note("can", Errno());
    }
    if (!CloseFile(&index_file_)) {
        ++camera_.counters.errors;
        note("camera index", Errno());
    }
    note("lidar", lidar_.error);
    note("imu", imu_.error);
    note("can", can_.error);
    note("camera", camera_.error);
    if (manifest_written_) {
        if (hal::Status s = WriteManifest(true); !s) note("manifest", s.message());
    }
    manifest_written_ = false;
    // Counters stay readable; the states say the streams are off.
    lidar_.state = imu_.state = can_.state = camera_.state = StreamState::kOff;
    opened_ = false;
    can_buffer_.clear();
    index_buffer_.clear();
    if (!errors.empty()) return hal::Status::Error("recorder: " + errors);
    return hal::Status::Ok();
}

}  // namespace forager::drivers::recording
