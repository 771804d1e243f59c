#include "hal/sim/sim_camera.hpp"

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <thread>
#include <utility>

#include "hal/sim/sim_work.hpp"

namespace forager::hal {

void SimCameraSources::Register(const std::string& name, SimFrameSource source) {
    SimCameraSource& entry = sources_[name];
    entry = SimCameraSource{};
    entry.render = std::move(source);
}

void SimCameraSources::Register(const std::string& name, SimPipelinedSource source) {
    SimCameraSource& entry = sources_[name];
    entry = SimCameraSource{};
    entry.pipelined = std::move(source);
}

const SimCameraSource* SimCameraSources::Find(const std::string& name) const {
    auto it = sources_.find(name);
    return it == sources_.end() ? nullptr : &it->second;
}

std::vector<std::string> SimCameraSources::Names() const {
    std::vector<std::string> names;
    names.reserve(sources_.size());
    for (const auto& [name, source] : sources_) names.push_back(name);
    return names;
}

// One thread that runs one rendering at a time for its camera.
class SimCamera::Worker {
public:
    Worker() : thread_([this] { Loop(); }) {}
    ~Worker() {
        Wait();
        {
            const std::lock_guard<std::mutex> lock(mutex_);
            stopping_ = true;
        }
        wake_.notify_one();
        thread_.join();
    }
    Worker(const Worker&) = delete;
    Worker& operator=(const Worker&) = delete;

    // Starts `job`; the previous one must have been waited for.
    void Run(std::function<void()> job) {
        {
            const std::lock_guard<std::mutex> lock(mutex_);
            job_ = std::move(job);
            busy_ = true;
        }
        wake_.notify_one();
    }
    // Returns when the last job started has finished; what it wrote is then visible.
    void Wait() {
        std::unique_lock<std::mutex> lock(mutex_);
        finished_.wait(lock, [this] { return !busy_; });
    }

private:
    void Loop() {
        std::unique_lock<std::mutex> lock(mutex_);
        for (;;) {
            wake_.wait(lock, [this] { return stopping_ || static_cast<bool>(job_); });
            if (!job_) return;
            std::function<void()> job = std::move(job_);
            job_ = nullptr;
            lock.unlock();
            job();
            lock.lock();
            busy_ = false;
            finished_.notify_all();
        }
    }

    std::mutex mutex_;
    std::condition_variable wake_;
    std::condition_variable finished_;
    std::function<void()> job_;
    bool busy_ = false;
    bool stopping_ = false;
    std::thread thread_;  // last: it starts once the rest is built
};

SimCamera::SimCamera(const SimCameraSources* sources, const Clock* clock)
    : sources_(sources), clock_(clock) {}

SimCamera::~SimCamera() {
    worker_.reset();  // finishes its rendering before ahead_ goes
}

void SimCamera::DiscardAhead() {
    if (!ahead_pending_) return;
    worker_->Wait();
    ahead_pending_ = false;
    ++ahead_discarded_;
}

void SimCamera::Stop() {
    DiscardAhead();
    streaming_ = false;
}

Status SimCamera::Configure(const CameraConfig& config) {
    if (streaming_)
        return Status::Error("sim camera " + config_.device + ": Stop before Configure");
    const SimCameraSource* source = sources_->Find(config.device);
    if (source == nullptr) {
        return Status::Error("no sim camera named '" + config.device + "'");
    }
    if (source->is_pipelined() &&
        (!source->pipelined.prepare || !source->pipelined.state_version)) {
        return Status::Error("sim camera " + config.device +
                             ": a pipelined source needs prepare and state_version");
    }
    if (config.width <= 0 || config.height <= 0) {
        return Status::Error("sim camera " + config.device + ": width and height must be > 0");
    }
    if (!(config.frame_rate_hz > 0.0) || !std::isfinite(config.frame_rate_hz)) {
        return Status::Error("sim camera " + config.device + ": frame_rate_hz must be > 0");
    }
    if (!(config.exposure_s > 0.0) || !std::isfinite(config.exposure_s) ||
        !std::isfinite(config.gain_db)) {
        return Status::Error("sim camera " + config.device +
                             ": exposure_s must be > 0 and gain_db finite");
    }
    config_ = config;
    source_ = source;
    configured_ = true;
    settings_head_ = 0;
    settings_count_ = 1;
    settings_[0] = Setting{MonotonicTime::min(),
                           std::min(config.exposure_s, 1.0 / config.frame_rate_hz), config.gain_db};
    return Status::Ok();
}

Status SimCamera::Start() {
    if (!configured_) return Status::Error("sim camera: Start before a successful Configure");
    if (streaming_) return Status::Ok();
    DiscardAhead();
    streaming_ = true;
    start_ = clock_->Now();
    next_frame_ = 0;
    return Status::Ok();
}

MonotonicTime SimCamera::FrameTime(std::uint64_t k) const {
    const double offset_ns = static_cast<double>(k) * 1e9 / config_.frame_rate_hz;
    return start_ + Duration(std::llround(offset_ns));
}

std::int64_t SimCamera::LatestStarted(MonotonicTime now) const {
    if (now < start_) return -1;
    const double elapsed_ns = static_cast<double>((now - start_).count());
    auto k = static_cast<std::int64_t>(std::floor(elapsed_ns * config_.frame_rate_hz * 1e-9));
    // The estimate can be one off where rounding meets a frame boundary.
    while (FrameTime(static_cast<std::uint64_t>(k + 1)) <= now) ++k;
    while (k > 0 && FrameTime(static_cast<std::uint64_t>(k)) > now) --k;
    return k;
}

const SimCamera::Setting& SimCamera::SettingAt(MonotonicTime t) const {
    // Newest setting made at or before t; the oldest kept one if all are newer.
    for (std::size_t i = settings_count_; i > 0; --i) {
        const Setting& s = settings_[(settings_head_ + i - 1) % kSettingHistory];
        if (s.since <= t) return s;
    }
    return settings_[settings_head_];
}

void SimCamera::Stamp(std::uint64_t k, CameraFrame* frame) const {
    const Setting& setting = SettingAt(FrameTime(k));
    frame->width = config_.width;
    frame->height = config_.height;
    frame->format = config_.format;
    frame->stride = static_cast<std::size_t>(config_.width) * BytesPerPixel(config_.format);
    const std::size_t bytes = frame->stride * static_cast<std::size_t>(config_.height);
    if (frame->pixels.size() != bytes) frame->pixels.resize(bytes);
    frame->time = FrameTime(k);
    frame->sequence = k;
    frame->exposure_s = setting.exposure_s;
    frame->gain_db = setting.gain_db;
}

IoStatus SimCamera::Grab(CameraFrame* frame, Duration /*timeout*/) {
    if (!streaming_) return IoStatus::kClosed;
    const std::int64_t newest = LatestStarted(clock_->Now()) - 1;
    if (newest < 0 || static_cast<std::uint64_t>(newest) < next_frame_) {
        ++counters_.timeouts;
        return IoStatus::kTimeout;
    }
    const auto k = static_cast<std::uint64_t>(newest);
    counters_.dropped += k - next_frame_;
    next_frame_ = k + 1;
    Stamp(k, frame);
    ++counters_.frames;

    const ScopedSimWork rendering;  // the camera's work, not the grabbing task's
    if (!source_->is_pipelined()) {
        source_->render(frame);
        return IoStatus::kOk;
    }
    const SimPipelinedSource& source = source_->pipelined;
    bool taken = false;
    if (ahead_pending_) {
        worker_->Wait();
        ahead_pending_ = false;
        // Rendered as this frame is now stamped and under the world state of
        // now: the bytes a rendering here would give.
        if (ahead_.sequence == k && ahead_.exposure_s == frame->exposure_s &&
            ahead_.gain_db == frame->gain_db && ahead_version_ == source.state_version()) {
            // A copy, not a swap: the caller's buffer stays where it is.
            std::copy(ahead_.pixels.begin(), ahead_.pixels.end(), frame->pixels.begin());
            taken = true;
            ++rendered_ahead_;
        } else {
            ++ahead_discarded_;
        }
    }
    if (!taken) source.prepare(*frame)(frame);
    if (source.deliver) source.deliver(*frame);

    // Frame k became available when frame k+1's exposure began, so what
    // frame k+1 shows is already known.
    Stamp(k + 1, &ahead_);
    SimFrameRendering next = source.prepare(ahead_);
    if (!worker_) worker_ = std::make_unique<Worker>();
    ahead_pending_ = true;
    worker_->Run([this, next = std::move(next)] { ahead_version_ = next(&ahead_); });
    return IoStatus::kOk;
}

Status SimCamera::SetExposure(double exposure_s, double gain_db) {
    if (!(exposure_s > 0.0) || !std::isfinite(exposure_s) || !std::isfinite(gain_db)) {
        return Status::Error("sim camera " + config_.device +
                             ": exposure must be > 0 s and gain finite");
    }
    const Setting setting{clock_->Now(), std::min(exposure_s, 1.0 / config_.frame_rate_hz),
                          gain_db};
    Setting& newest = settings_[(settings_head_ + settings_count_ - 1) % kSettingHistory];
    if (settings_count_ > 0 && newest.since == setting.since) {
        newest = setting;  // a second call at the same time replaces the first
    } else if (settings_count_ < kSettingHistory) {
        settings_[(settings_head_ + settings_count_) % kSettingHistory] = setting;
        ++settings_count_;
    } else {
        settings_[settings_head_] = setting;
        settings_head_ = (settings_head_ + 1) % kSettingHistory;
    }
    return Status::Ok();
}

}  // namespace forager::hal
