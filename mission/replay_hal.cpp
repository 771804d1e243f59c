#include "mission/replay_hal.hpp"

#include <cmath>
#include <utility>

namespace forager::mission {

namespace rec = drivers::recording;

hal::Status ReplayCamera::Configure(const hal::CameraConfig& config) {
    if (!(config.frame_rate_hz > 0.0) || !std::isfinite(config.frame_rate_hz)) {
        return hal::Status::Error("replay camera " + config.device +
                                  ": frame rate must be positive");
    }
    rate_hz_ = config.frame_rate_hz;
    period_ = FromSeconds(1.0 / config.frame_rate_hz);
    return hal::Status::Ok();
}

MonotonicTime ReplayCamera::SimFrameTime(std::uint64_t k) const {
    return start_ + Duration(std::llround(static_cast<double>(k) * 1e9 / rate_hz_));
}

MonotonicTime ReplayCamera::AvailableAt(const hal::CameraFrame& frame) const {
    if (frame.time == SimFrameTime(frame.sequence)) return SimFrameTime(frame.sequence + 1);
    return frame.time + period_;
}

hal::Status ReplayCamera::Start() {
    streaming_ = true;
    start_ = clock_->Now();
    return hal::Status::Ok();
}

hal::Status ReplayCamera::SetExposure(double exposure_s, double gain_db) {
    // The recorded frames carry the exposure and gain they were taken with.
    if (!(exposure_s > 0.0) || !std::isfinite(exposure_s) || !std::isfinite(gain_db)) {
        return hal::Status::Error("replay camera: exposure must be positive and gain finite");
    }
    return hal::Status::Ok();
}

void ReplayCamera::Push(const hal::CameraFrame& frame) {
    if (count_ == kSlots) {
        head_ = (head_ + 1) % kSlots;
        --count_;
        ++counters_.dropped;
    }
    hal::CameraFrame& slot = slots_[(head_ + count_) % kSlots];
    slot.pixels.assign(frame.pixels.begin(), frame.pixels.end());
    slot.width = frame.width;
    slot.height = frame.height;
    slot.stride = frame.stride;
    slot.format = frame.format;
    slot.time = frame.time;
    slot.sequence = frame.sequence;
    slot.exposure_s = frame.exposure_s;
    slot.gain_db = frame.gain_db;
    ++count_;
}

hal::IoStatus ReplayCamera::Grab(hal::CameraFrame* frame, Duration timeout) {
    (void)timeout;  // virtual time: nothing to wait for
    if (!streaming_) return hal::IoStatus::kClosed;
    const MonotonicTime now = clock_->Now();
    std::size_t available = 0;
    while (available < count_ && AvailableAt(slots_[(head_ + available) % kSlots]) <= now) {
        ++available;
    }
    if (available == 0) {
        ++counters_.timeouts;
        return hal::IoStatus::kTimeout;
    }
    counters_.dropped += available - 1;
    hal::CameraFrame& newest = slots_[(head_ + available - 1) % kSlots];
    // Swap the buffers: the caller's old one is reused by the next Push.
    std::swap(frame->pixels, newest.pixels);
    frame->width = newest.width;
    frame->height = newest.height;
    frame->stride = newest.stride;
    frame->format = newest.format;
    frame->time = newest.time;
    frame->sequence = newest.sequence;
    frame->exposure_s = newest.exposure_s;
    frame->gain_db = newest.gain_db;
    head_ = (head_ + available) % kSlots;
    count_ -= available;
    ++counters_.frames;
    return hal::IoStatus::kOk;
}

std::unique_ptr<ReplayHal> ReplayHal::Open(const std::string& folder,
                                           const ReplayHalOptions& options, hal::Status* status) {
    std::unique_ptr<ReplayHal> r(new ReplayHal());
    r->options_ = options;
    if (hal::Status s = r->source_.Open(folder); !s.ok()) {
        *status = hal::Status::Error("recording " + folder + ": " + s.message());
        return nullptr;
    }
    const rec::Manifest& m = r->source_.manifest();
    if (m.values.count(kScheduleStartKey)) {
        r->start_ = MonotonicTime(Duration(m.GetInt(kScheduleStartKey)));
    } else if (const auto first = r->source_.PeekTime()) {
        r->start_ = *first;  // not a forager run's recording: start with its first event
    }
    if (m.values.count(kScheduleEndKey) && m.values.count(kScheduleStartKey)) {
        const Duration span(m.GetInt(kScheduleEndKey) - m.GetInt(kScheduleStartKey));
        if (span > Duration(0)) r->recorded_duration_ = span;
    }
    if (m.values.count("camera_index")) {
        for (int i = 0; i < rec::kMaxCameras; ++i) {
            const std::string name = m.Get("camera." + std::to_string(i) + ".name");
            if (name.empty()) break;
            r->camera_names_.push_back(name);
        }
    }

    hal::SimHalOptions sim;
    sim.start_time = r->start_;
    sim.imu_device = options.imu_device;
    sim.can_interface = options.can_interface;
    sim.camera_count = 0;
    r->sim_ = hal::MakeSimHal(sim);
    for (std::size_t i = 0; i < r->camera_names_.size(); ++i) {
        auto camera = std::make_unique<ReplayCamera>(r->sim_.world.clock);
        r->cameras_.push_back(camera.get());
        r->sim_.hal.cameras.push_back(std::move(camera));
    }
    ReplayHal* self = r.get();
    r->sim_.world.clock->AddListener([self](MonotonicTime from, MonotonicTime to) {
        (void)from;
        self->OnAdvance(to);
    });
    *status = hal::Status::Ok();
    return r;
}

ReplayHal::~ReplayHal() { source_.Close(); }

void ReplayHal::Deliver(const rec::ReplayEvent& e) {
    hal::SimWorldPorts& world = sim_.world;
    switch (e.kind) {
        case rec::ReplayKind::kLidar: {
            const hal::Ipv4Endpoint source{options_.lidar_source_address, e.port};
            if (world.network->Deliver(source, e.port, e.bytes, e.time)) {
                ++counters_.lidar_packets;
            } else {
                ++counters_.undelivered;
            }
            break;
        }
        case rec::ReplayKind::kImu:
            if (e.sent) {
                ++counters_.recorded_sent;
            } else if (world.imu->WriteToHost(e.bytes, e.time) == e.bytes.size()) {
                ++counters_.imu_chunks;
            } else {
                ++counters_.undelivered;
            }
            break;
        case rec::ReplayKind::kCan:
            if (e.sent) {
                ++counters_.recorded_sent;
            } else if (e.can.kind == hal::CanEvent::Kind::kError) {
                world.motors->InjectError(e.can.error, e.time);
                ++counters_.can_errors;
            } else if (world.motors->SendToRover(e.can.frame, e.time)) {
                ++counters_.can_frames;
            } else {
                ++counters_.undelivered;
            }
            break;
        case rec::ReplayKind::kCamera:
            if (e.camera_id >= 0 && static_cast<std::size_t>(e.camera_id) < cameras_.size() &&
                e.camera_frame != nullptr) {
                cameras_[static_cast<std::size_t>(e.camera_id)]->Push(*e.camera_frame);
                ++counters_.camera_frames;
            } else {
                ++counters_.undelivered;
            }
            break;
    }
}

void ReplayHal::OnAdvance(MonotonicTime to) {
    rec::ReplayEvent event;
    while (source_.NextUntil(to, &event)) Deliver(event);
    // The rover's output goes nowhere: count it so the queues never fill.
    hal::CanFrame frame;
    while (sim_.world.motors->TakeFromRover(&frame)) ++counters_.rover_can_frames;
    for (std::size_t n = sim_.world.imu->ReadFromHost(sent_scratch_); n > 0;
         n = sim_.world.imu->ReadFromHost(sent_scratch_)) {
        counters_.rover_imu_bytes += n;
    }
    if (!finished_ && !source_.PeekTime()) {
        finished_ = true;
        stop_at_ = to + options_.tail;
    }
    if (finished_ && !recorded_duration_ && to >= stop_at_) sim_.hal.executor->RequestStop();
}

}  // namespace forager::mission
