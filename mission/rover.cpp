#include "mission/rover.hpp"

#include <cinttypes>
#include <cmath>
#include <cstring>

#include "drivers/recording/recorder.hpp"
#include "mission/schedule_table.hpp"

namespace forager::mission {

namespace {
namespace velodyne = drivers::velodyne;
namespace microstrain = drivers::microstrain;
namespace motor = drivers::motor;

constexpr std::size_t kDatagramBytes = 1500;
constexpr std::size_t kSerialChunkBytes = 4096;
// One lidar task run (100 ms) drains at most this many datagrams: 181 data
// packets arrive per 100 ms at 10 Hz, so this leaves ample room for bursts.
constexpr int kMaxDatagramsPerRun = 1024;
constexpr int kMaxCanEventsPerRun = 256;

// FNV-1a, for the decoded-message digests.
void Mix(std::uint64_t* h, const void* data, std::size_t size) {
    const auto* p = static_cast<const std::uint8_t*>(data);
    for (std::size_t i = 0; i < size; ++i) {
        *h ^= p[i];
        *h *= 1099511628211ull;
    }
}
template <typename T>
void MixValue(std::uint64_t* h, const T& value) {
    Mix(h, &value, sizeof value);
}

void DigestScan(const velodyne::Scan& scan, DecodedDigest* d) {
    d->lidar_points += scan.size();
    MixValue(&d->lidar, static_cast<std::uint64_t>(scan.size()));
    const int cut_flags = (scan.starts_at_cut ? 1 : 0) | (scan.ends_at_cut ? 2 : 0);
    MixValue(&d->lidar, static_cast<std::uint8_t>(cut_flags));
    MixValue(&d->lidar, scan.stats.packets);
    const auto points = scan.points();
    for (std::size_t i = 0; i < points.size(); i += 16) {
        const velodyne::Point& p = points[i];
        MixValue(&d->lidar, p.x_m);
        MixValue(&d->lidar, p.y_m);
        MixValue(&d->lidar, p.z_m);
        MixValue(&d->lidar, p.ring);
        MixValue(&d->lidar, p.intensity);
    }
}

void DigestImu(const microstrain::ImuSample& s, DecodedDigest* d) {
    MixValue(&d->imu, s.receive_time.time_since_epoch().count());
    MixValue(&d->imu, s.device_ticks);
    for (int i = 0; i < 3; ++i) {
        MixValue(&d->imu, s.angular_rate_rad_s[i]);
        MixValue(&d->imu, s.acceleration_m_s2[i]);
    }
    MixValue(&d->imu, s.roll_rad);
    MixValue(&d->imu, s.pitch_rad);
}

void DigestOdometry(const motor::WheelOdometry& o, DecodedDigest* d) {
    MixValue(&d->odometry, static_cast<std::uint64_t>(o.wheel));
    MixValue(&d->odometry, o.time.time_since_epoch().count() / 1000);
    MixValue(&d->odometry, o.position_rad);
    MixValue(&d->odometry, o.velocity_rad_s);
}

bool TimedOut(const StreamHealth& s, MonotonicTime now, MonotonicTime started, double timeout_s) {
    const MonotonicTime reference = s.seen ? s.last_message : started;
    return now - reference > FromSeconds(timeout_s);
}

velodyne::ModelDetectorConfig DetectorConfig(const RoverConfig&) {
    velodyne::ModelDetectorConfig c;
    c.expected_model = velodyne::SensorModel::kHdl32e;  // lidar.expected_model allows only this
    return c;
}

velodyne::ScanAssemblerConfig AssemblerConfig(const RoverConfig& config) {
    velodyne::ScanAssemblerConfig c;
    c.cut_azimuth_deg = config.lidar.scan_cut_azimuth_deg;
    return c;
}

microstrain::ImuDriverConfig ImuConfig(const RoverConfig& config) {
    microstrain::ImuDriverConfig c;
    if (config.imu.protocol == "gx3-25") c.protocol = microstrain::ProtocolSelection::kGx3;
    if (config.imu.protocol == "gx1") c.protocol = microstrain::ProtocolSelection::kGx1;
    c.record_period_s = 1.0 / config.imu.rate_hz;
    c.sample_timeout_s = config.imu.timeout_s;
    c.mounting.roll_rad = config.imu.mount.roll_rad;
    c.mounting.pitch_rad = config.imu.mount.pitch_rad;
    c.mounting.yaw_rad = config.imu.mount.yaw_rad;
    return c;
}

motor::OdriveConfig MotorConfig(const RoverConfig& config) {
    motor::OdriveConfig c;
    namespace odrive = drivers::motor::odrive;
    odrive::Firmware firmware = odrive::Firmware::kUnknown;
    if (config.motors.odrive_firmware == "0.5") firmware = odrive::Firmware::k0_5;
    if (config.motors.odrive_firmware == "0.6") firmware = odrive::Firmware::k0_6;
    for (int id : config.motors.node_ids) {
        c.wheels.push_back({static_cast<std::uint8_t>(id), config.motors.gear_ratio, 1, firmware});
    }
    c.command_timeout_s = config.motors.command_timeout_s;
    c.heartbeat_timeout_s = config.motors.heartbeat_timeout_s;
    c.max_wheel_speed_rad_s = config.mission.max_speed_mps / config.motors.wheel_radius_m;
    return c;
}
}  // namespace

std::string DescribeFaults(std::uint32_t faults) {
    static constexpr struct { Fault f; const char* name; } kNames[] = {
        {Fault::kLidarTimeout, "lidar time-out"}, {Fault::kImuTimeout, "IMU time-out"},
        {Fault::kMotorTimeout, "motor feedback time-out"}, {Fault::kCanBusOff, "CAN bus-off"},
        {Fault::kStopRequested, "stop requested"}, {Fault::kLidarRefused, "lidar stream refused"},
        {Fault::kMotorFault, "motor controller fault"},
    };
    std::string text;
    for (const auto& n : kNames) {
        if (faults & static_cast<std::uint32_t>(n.f)) text += (text.empty() ? "" : ", ") + std::string(n.name);
    }
    return text.empty() ? "none" : text;
}

Rover::Rover(const RoverConfig& config, hal::Hal* hal, hal::Logger* log)
    : config_(config),
      hal_(hal),
      log_(log),
      lidar_detector_(DetectorConfig(config)),
      scan_assembler_(AssemblerConfig(config)),
      imu_driver_(ImuConfig(config)),
      motors_(MotorConfig(config)),
      datagram_(kDatagramBytes),
      serial_(kSerialChunkBytes) {}

std::vector<std::string> Rover::CameraNames() const {
    std::vector<std::string> names;
    for (std::size_t i = 0; i < hal_->cameras.size() && i < config_.cameras.size(); ++i) {
        names.push_back(config_.cameras[i].name);
    }
    return names;
}

void Rover::SetWheelSpeeds(double left_rad_s, double right_rad_s) {
    left_rad_s_ = left_rad_s;
    right_rad_s_ = right_rad_s;
}

hal::Status Rover::Open() {
    std::string failures;
    auto note = [&](const char* device, const hal::Status& s) {
        if (!s.ok()) failures += std::string(failures.empty() ? "" : "; ") + device + ": " + s.message();
    };
    hal::UdpConfig data;
    data.bind_address = config_.lidar.bind_address;
    data.port = static_cast<std::uint16_t>(config_.lidar.data_port);
    data.accept_source = config_.lidar.sensor_address;
    data.receive_buffer_bytes = config_.lidar.receive_buffer_bytes;
    note("lidar data socket", hal_->lidar_data->Open(data));
    hal::UdpConfig position = data;
    position.port = static_cast<std::uint16_t>(config_.lidar.position_port);
    position.receive_buffer_bytes = 1 << 16;
    note("lidar position socket", hal_->lidar_position->Open(position));
    // The IMU driver opens the serial port itself (at the baud rate of the
    // protocol it probes), through the actions of its state machine.
    note("motor CAN bus", hal_->motors->Open({config_.motors.can_interface, false}));
    for (std::size_t i = 0; i < hal_->cameras.size() && i < config_.cameras.size(); ++i) {
        const CameraSection& c = config_.cameras[i];
        hal::CameraConfig cc;
        cc.device = c.device;
        cc.width = c.width_px;
        cc.height = c.height_px;
        hal::ParsePixelFormat(c.pixel_format, &cc.format);
        cc.frame_rate_hz = c.frame_rate_hz;
        cc.exposure_s = c.exposure_s;
        cc.gain_db = c.gain_db;
        const std::string what = "camera " + c.name;
        hal::Status s = hal_->cameras[i]->Configure(cc);
        if (s.ok()) s = hal_->cameras[i]->Start();
        note(what.c_str(), s);
        // Size the frame buffer once, so Grab never allocates.
        frames_[i].pixels.reserve(static_cast<std::size_t>(c.width_px) * c.height_px * 3);
    }
    if (!failures.empty()) return hal::Status::Error(failures);
    return hal::Status::Ok();
}

void Rover::Close() {
    const MonotonicTime now = hal_->clock->Now();
    CommandZeroVelocity(now);
    motors_.Stop(now);
    motors_.Update(now);
    hal::CanFrame frame;
    while (motors_.PopFrame(&frame)) SendCan(frame, now);
    imu_driver_.Stop();
    for (auto a = imu_driver_.Poll(now); a.kind == microstrain::SerialAction::Kind::kWrite;
         a = imu_driver_.Poll(now)) {
        WriteImu(a.command.span(), now);
    }
    for (auto& camera : hal_->cameras) camera->Stop();
    hal_->motors->Close();
    hal_->imu->Close();
    hal_->lidar_position->Close();
    hal_->lidar_data->Close();
}

void Rover::BindTasks(hal::Schedule* schedule) {
    schedule->Bind("imu_read", [this](MonotonicTime t) { ImuRead(t); });
    schedule->Bind("motor_io", [this](MonotonicTime t) { MotorIo(t); });
    schedule->Bind("watchdogs", [this](MonotonicTime t) { Watchdogs(t); });
    schedule->Bind("lidar_packets", [this](MonotonicTime t) { LidarPackets(t); });
    schedule->Bind("health", [this](MonotonicTime t) { Health(t); });
    schedule->Bind("status_report", [this](MonotonicTime t) { StatusReport(t); });
    const auto names = CameraNames();
    for (std::size_t i = 0; i < names.size(); ++i) {
        schedule->Bind("camera_" + names[i], [this, i](MonotonicTime t) { CameraGrab(i, t); });
    }
}

void Rover::ImuRead(MonotonicTime now) {
    if (!imu_started_) {
        imu_driver_.Start(now);
        imu_started_ = true;
    }
    if (hal_->imu->IsOpen()) {
        for (int reads = 0; reads < 8; ++reads) {
            const hal::SerialRead r = hal_->imu->Read(serial_, Duration(0));
            if (r.status == hal::IoStatus::kClosed) {
                ++status_.imu.io_errors;
                imu_driver_.OnPortError(now);
                break;
            }
            if (r.status != hal::IoStatus::kOk || r.bytes == 0) break;
            status_.imu.bytes += r.bytes;
            const std::span<const std::uint8_t> bytes(serial_.data(), r.bytes);
            if (recorder_) Recorded(recorder_->RecordImu(bytes, r.time));
            imu_driver_.OnBytes(bytes, r.time,
                                [this](const microstrain::ImuSample& sample) {
                                    ++status_.imu_samples;
                                    ++status_.imu.messages;
                                    status_.imu.last_message = sample.receive_time;
                                    status_.imu.seen = true;
                                    status_.last_imu = sample;
                                    DigestImu(sample, &status_.digest);
                                    if (listener_) listener_->OnImuSample(sample);
                                });
            if (r.bytes < serial_.size()) break;
        }
    }
    for (int i = 0; i < 8; ++i) {
        const microstrain::SerialAction a = imu_driver_.Poll(now);
        if (a.kind == microstrain::SerialAction::Kind::kNone) break;
        if (a.kind == microstrain::SerialAction::Kind::kOpen) {
            hal_->imu->Close();
            const hal::Status s = hal_->imu->Open({config_.imu.device, a.baud_rate, true});
            if (!s.ok()) {
                ++status_.imu.io_errors;
                imu_driver_.OnPortError(now);
                break;
            }
        } else if (WriteImu(a.command.span(), now) != hal::IoStatus::kOk) {
            ++status_.imu.io_errors;
            imu_driver_.OnPortError(now);
            break;
        }
    }
}

void Rover::MotorIo(MonotonicTime now) {
    if (!motors_started_) {
        motors_.Start(now);
        motors_started_ = true;
    }
    hal::CanEvent event;
    for (int i = 0; i < kMaxCanEventsPerRun; ++i) {
        const hal::IoStatus s = hal_->motors->Receive(&event, Duration(0));
        if (s != hal::IoStatus::kOk) {
            if (s == hal::IoStatus::kError) ++status_.motors.io_errors;
            break;
        }
        if (recorder_) {
            Recorded(event.kind == hal::CanEvent::Kind::kFrame
                         ? recorder_->RecordCan(event.frame)
                         : recorder_->RecordCanError(event.error));
        }
        if (event.kind == hal::CanEvent::Kind::kFrame) {
            if (motors_.OnFrame(event.frame)) {
                ++status_.motors.messages;
                status_.motors.bytes += event.frame.length;
                status_.motors.last_message = event.frame.time;
                status_.motors.seen = true;
            } else if (listener_) {
                listener_->OnOtherCanFrame(event.frame);
            }
        } else {
            ++status_.motors.io_errors;
        }
    }
    const bool hold = status_.faults != 0;
    const std::size_t wheels = motors_.WheelCount();
    for (std::size_t w = 0; w < wheels; ++w) {
        const bool left = w < wheels / 2;
        motors_.SetWheelVelocity(w, hold ? 0.0 : (left ? left_rad_s_ : right_rad_s_), now);
    }
    motors_.Update(now);
    hal::CanFrame frame;
    while (motors_.PopFrame(&frame)) {
        if (SendCan(frame, now) != hal::IoStatus::kOk) {
            ++status_.motors.io_errors;
            break;
        }
    }
    while (can_out_.TryPop(&frame)) {
        if (SendCan(frame, now) != hal::IoStatus::kOk) ++status_.motors.io_errors;
    }
    motor::MotorEvent e;
    bool wheel_fault = false;
    bool new_odometry = false;
    while (motors_.PopEvent(&e)) {
        if (e.kind == motor::MotorEvent::Kind::kOdometry) {
            ++status_.odometry_messages;
            DigestOdometry(e.odometry, &status_.digest);
            new_odometry = true;
        } else if (e.kind == motor::MotorEvent::Kind::kFault) {
            ++status_.motor_faults;
            log_->Log(hal::LogLevel::kWarning, "motors", "wheel %zu: %s (code 0x%" PRIx64 ")",
                      e.wheel, motor::ToString(e.fault.source), e.fault.code);
        }
    }
    for (std::size_t w = 0; w < wheels; ++w) {
        const motor::WheelState st = motors_.State(w);
        wheel_fault |= st == motor::WheelState::kFault || st == motor::WheelState::kLost;
    }
    SetFault(Fault::kMotorFault, wheel_fault, "motor controller fault");
    any_wheel_fault_ = wheel_fault;
    bus_state_ = hal_->motors->State();
    // Side speeds and the feedback age, from every wheel's newest frame.
    double side_sum[2] = {0.0, 0.0};
    int side_count[2] = {0, 0};
    std::optional<MonotonicTime> oldest, newest;
    bool all_heard = wheels > 0;
    for (std::size_t w = 0; w < wheels; ++w) {
        const auto odometry = motors_.LatestWheelOdometry(w);
        if (!odometry) {
            all_heard = false;
            continue;
        }
        const int side = w < wheels / 2 ? 0 : 1;
        side_sum[side] += odometry->velocity_rad_s;
        ++side_count[side];
        if (!oldest || odometry->time < *oldest) oldest = odometry->time;
        if (!newest || odometry->time > *newest) newest = odometry->time;
    }
    oldest_wheel_feedback_ = all_heard ? oldest : std::nullopt;
    if (listener_ && new_odometry && side_count[0] > 0 && side_count[1] > 0) {
        listener_->OnWheelSpeeds(side_sum[0] / side_count[0], side_sum[1] / side_count[1],
                                 *newest);
    }
    SetFault(Fault::kCanBusOff, hal_->motors->State() == hal::CanBusState::kBusOff, "CAN bus-off");
}

void Rover::Watchdogs(MonotonicTime now) {
    if (!started_set_) {
        started_ = now;
        started_set_ = true;
    }
    SetFault(Fault::kLidarTimeout, TimedOut(status_.lidar, now, started_, config_.lidar.timeout_s),
             "no lidar data");
    // The IMU's start-up (probe, settle, set-up commands) takes a while: its
    // time-out counts from the first sample on, or from a generous start.
    const double imu_grace_s = status_.imu.seen ? config_.imu.timeout_s : 5.0;
    SetFault(Fault::kImuTimeout, TimedOut(status_.imu, now, started_, imu_grace_s), "no IMU data");
    SetFault(Fault::kMotorTimeout,
             TimedOut(status_.motors, now, started_, config_.motors.heartbeat_timeout_s),
             "no motor controller feedback");
    SetFault(Fault::kStopRequested, stop_requested_.load(std::memory_order_relaxed),
             "stop requested");
    if (status_.faults != 0) CommandZeroVelocity(now);
}

void Rover::LidarPackets(MonotonicTime now) {
    (void)now;
    hal::DatagramInfo info;
    for (int i = 0; i < kMaxDatagramsPerRun; ++i) {
        const hal::IoStatus s = hal_->lidar_data->Receive(datagram_, Duration(0), &info);
        if (s != hal::IoStatus::kOk) {
            if (s == hal::IoStatus::kError) ++status_.lidar.io_errors;
            break;
        }
        const std::span<const std::uint8_t> payload(datagram_.data(), info.size);
        if (recorder_) {
            const auto port = static_cast<std::uint16_t>(config_.lidar.data_port);
            Recorded(recorder_->RecordLidar(payload, port, info.receive_time));
        }
        const velodyne::Detection& d = lidar_detector_.detection();
        if (!d.decided()) {
            const velodyne::Detection& verdict = lidar_detector_.Observe(payload, info.receive_time);
            if (verdict.decided()) {
                log_->Log(verdict.accepted() ? hal::LogLevel::kInfo : hal::LogLevel::kError, "lidar",
                          "%s", verdict.message.c_str());
            }
        }
        if (lidar_detector_.detection().decided() && !lidar_detector_.detection().accepted()) {
            SetFault(Fault::kLidarRefused, true, "lidar stream refused");
            continue;  // never map with a sensor the configuration does not describe
        }
        ++status_.lidar.messages;
        status_.lidar.bytes += info.size;
        status_.lidar.last_message = info.receive_time;
        status_.lidar.seen = true;
        if (scan_assembler_.AddPacket(payload, info.receive_time)) {
            const velodyne::Scan& scan = scan_assembler_.completed();
            scan_fresh_ = true;
            ++status_.scans;
            if (scan.full_revolution()) ++status_.full_revolutions;
            status_.last_scan_points = scan.size();
            DigestScan(scan, &status_.digest);
        }
    }
    for (int i = 0; i < 16; ++i) {
        if (hal_->lidar_position->Receive(datagram_, Duration(0), &info) != hal::IoStatus::kOk) break;
        if (recorder_) {
            Recorded(recorder_->RecordLidar(
                std::span<const std::uint8_t>(datagram_.data(), info.size),
                static_cast<std::uint16_t>(config_.lidar.position_port), info.receive_time));
        }
        ++status_.lidar_position.messages;
        status_.lidar_position.bytes += info.size;
        status_.lidar_position.last_message = info.receive_time;
        status_.lidar_position.seen = true;
    }
}

void Rover::CameraGrab(std::size_t index, MonotonicTime now) {
    (void)now;
    hal::CameraFrame& frame = frames_[index];
    const hal::IoStatus s = hal_->cameras[index]->Grab(&frame, Duration(0));
    StreamHealth& h = status_.cameras[index];
    if (s == hal::IoStatus::kOk) {
        frame_fresh_[index] = true;
        ++h.messages;
        h.bytes += frame.pixels.size();
        h.last_message = frame.time;
        h.seen = true;
        // A decimated frame is left out on purpose, not a fault.
        if (recorder_ && !recorder_->RecordCameraFrame(static_cast<int>(index), frame) &&
            recorder_->camera_state() != drivers::recording::StreamState::kRecording) {
            ++status_.recording_faults;
        }
    } else if (s == hal::IoStatus::kError || s == hal::IoStatus::kClosed) {
        ++h.io_errors;
    }
}

const drivers::velodyne::Scan* Rover::TakeScan() {
    if (!scan_fresh_) return nullptr;
    scan_fresh_ = false;
    return &scan_assembler_.completed();
}

const hal::CameraFrame* Rover::TakeFrame(std::size_t index) {
    if (index >= frames_.size() || !frame_fresh_[index]) return nullptr;
    frame_fresh_[index] = false;
    return &frames_[index];
}

void Rover::Health(MonotonicTime now) {
    (void)now;
    if (stop_requested_.load(std::memory_order_relaxed)) hal_->executor->RequestStop();
}

void Rover::StatusReport(MonotonicTime now) {
    (void)now;
    log_->Log(hal::LogLevel::kInfo, "status",
              "lidar %" PRIu64 " pkts %" PRIu64 " scans (%zu pts), imu %" PRIu64
              " samples, wheels %" PRIu64 " odometry msgs, cams %" PRIu64 "/%" PRIu64 "/%" PRIu64
              " frames, faults: %s",
              status_.lidar.messages, status_.scans, status_.last_scan_points, status_.imu_samples,
              status_.odometry_messages, status_.cameras[0].messages, status_.cameras[1].messages,
              status_.cameras[2].messages, DescribeFaults(status_.faults).c_str());
}

void Rover::CommandZeroVelocity(MonotonicTime now) {
    // Zero set-points now, not at the next control run: the watchdog runs in
    // the control group, so the frames leave within this control period.
    const std::size_t wheels = motors_.WheelCount();
    for (std::size_t w = 0; w < wheels; ++w) motors_.SetWheelVelocity(w, 0.0, now);
    motors_.Update(now);
    hal::CanFrame frame;
    while (motors_.PopFrame(&frame)) {
        if (SendCan(frame, now) != hal::IoStatus::kOk) break;
    }
    ++status_.zero_velocity_commands;
}

hal::IoStatus Rover::SendCan(const hal::CanFrame& frame, MonotonicTime now) {
    const hal::IoStatus s = hal_->motors->Send(frame);
    if (recorder_ && s == hal::IoStatus::kOk) {
        hal::CanFrame sent = frame;
        sent.time = now;
        Recorded(recorder_->RecordCan(sent, true));
    }
    return s;
}

hal::IoStatus Rover::WriteImu(std::span<const std::uint8_t> bytes, MonotonicTime now) {
    const hal::IoStatus s = hal_->imu->Write(bytes);
    if (recorder_ && s == hal::IoStatus::kOk) Recorded(recorder_->RecordImu(bytes, now, true));
    return s;
}

void Rover::SetFault(Fault fault, bool active, const char* what) {
    const auto bit = static_cast<std::uint32_t>(fault);
    const bool was = (status_.faults & bit) != 0;
    if (active == was) return;
    if (active) {
        status_.faults |= bit;
        status_.faults_ever |= bit;
        log_->Log(hal::LogLevel::kWarning, "watchdog", "%s: wheels stopped", what);
    } else {
        status_.faults &= ~bit;
        log_->Log(hal::LogLevel::kInfo, "watchdog", "%s cleared", what);
    }
}

}  // namespace forager::mission
