#pragma once
// Simulated frame-grabbing camera on virtual time. Grabbed from one thread;
// a pipelined source renders on the camera's own worker thread besides.
//
// World side (SimCameraSources): for each camera name (the CameraConfig::device
// the rover configures, e.g. "sim:front"), a function that renders the scene
// into a frame. Rover side (SimCamera, a hal::Camera): streams at the
// configured frame rate on the clock.
//
// Timing: after Start() at time s, frame k (k = 0, 1, ...) is exposed from
// t_k = s + k / frame_rate_hz and, as the sensor is read out during the next
// frame period, is available from t_{k+1}. So one second at 15 fps makes 15
// frames available. Grab returns the newest available frame not yet returned,
// rendered at t_k; every newer-than-returned frame it passes over (the grabber
// was late) is counted in `dropped`. CameraFrame::sequence is k, counting every
// frame period since Start, so gaps show the drops. Grab never waits: kTimeout
// at once means no new frame is due yet on virtual time (the `timeout`
// argument is unused; timeouts are counted); kClosed when not streaming.
// A plain source renders only the frames returned.
//
// Exposure and gain: SetExposure applies to frames whose exposure starts at or
// after the call; a frame records the values in effect at its t_k. Exposure is
// clamped to the frame period.
//
// Frame buffer: Grab sizes frame->pixels to stride * height (stride = width x
// bytes per pixel) and fills the geometry, format, time, sequence, exposure
// and gain before calling the source, which writes the pixels only. A buffer
// reused across grabs is allocated once.
//
// Rendering ahead: with a pipelined source (SimPipelinedSource), Grab, after
// returning frame k, starts rendering frame k+1 on the camera's worker thread:
// its exposure has already begun, so what it shows is known. The next Grab
// takes it when it is the frame due and was rendered with the settings and
// the world state (state_version) the frame has then; otherwise it renders
// again at the grab. A frame is the same bytes either way, so a run does not
// depend on which way it went; the rendering of the world's cameras overlaps
// the rover's tasks on a spare core.
//
// Ownership: the SimCameraSources and the clock must outlive every SimCamera
// made on them. A plain source is called from Grab, on the caller's thread.

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "hal/camera.hpp"
#include "hal/clock.hpp"

namespace forager::hal {

// Renders the scene at frame->time into frame->pixels (already sized; all
// other fields set). Should be a pure function of the frame and world state,
// so runs are deterministic.
using SimFrameSource = std::function<void(CameraFrame* frame)>;

// The rendering of one stamped frame, runnable on any thread: it reads only
// what its prepare step captured and state that changes only with the
// source's state_version, writes only frame->pixels, and returns the
// state_version it rendered under.
using SimFrameRendering = std::function<std::uint64_t(CameraFrame* frame)>;

// A source in steps, so that its rendering can run ahead of the grab.
struct SimPipelinedSource {
    // Grabbing thread: captures the simulator state the stamped frame needs
    // (the rover's pose at frame.time) and returns the frame's rendering.
    std::function<SimFrameRendering(const CameraFrame& stamped)> prepare;
    // Grabbing thread, once per returned frame, in order, after its
    // rendering (its ground truth to a recorder). May be empty.
    std::function<void(const CameraFrame& frame)> deliver;
    // Grabbing thread: changes whenever state a rendering reads changes (a
    // sample picked up and hidden).
    std::function<std::uint64_t()> state_version;
};

// One registered camera: a plain source, or a pipelined one.
struct SimCameraSource {
    SimFrameSource render;  // empty for a pipelined source
    SimPipelinedSource pipelined;
    bool is_pipelined() const { return !render; }
};

class SimCameraSources {
public:
    // Registers or replaces the source of camera `name`.
    void Register(const std::string& name, SimFrameSource source);
    // The same for a source that may render ahead; prepare and state_version
    // must be set.
    void Register(const std::string& name, SimPipelinedSource source);
    // Null when `name` has no source. Stays valid across later Register calls.
    const SimCameraSource* Find(const std::string& name) const;
    std::vector<std::string> Names() const;

private:
    std::map<std::string, SimCameraSource> sources_;
};

class SimCamera final : public Camera {
public:
    SimCamera(const SimCameraSources* sources, const Clock* clock);
    ~SimCamera() override;
    SimCamera(const SimCamera&) = delete;
    SimCamera& operator=(const SimCamera&) = delete;

    // Fails, naming the device, when no source is registered for
    // config.device, when the geometry or rate is not positive, or while
    // streaming (Stop first).
    Status Configure(const CameraConfig& config) override;
    // Starts streaming at clock->Now(); sequence numbers start again at 0.
    Status Start() override;
    void Stop() override;
    IoStatus Grab(CameraFrame* frame, Duration timeout) override;
    // Fails for a non-positive or non-finite exposure or a non-finite gain.
    Status SetExposure(double exposure_s, double gain_db) override;
    CameraCounters Counters() const override { return counters_; }

    bool IsStreaming() const { return streaming_; }
    // Exposure start of frame k since Start.
    MonotonicTime FrameTime(std::uint64_t k) const;
    // Frames returned that were rendered ahead on the worker thread, and
    // those rendered ahead but done again at the grab (settings or world
    // state changed) or never taken (the grabber was late).
    std::uint64_t frames_rendered_ahead() const { return rendered_ahead_; }
    std::uint64_t renderings_discarded() const { return ahead_discarded_; }

private:
    class Worker;
    // Stamps `frame` as frame k: geometry, format, time, sequence, settings;
    // sizes its pixels.
    void Stamp(std::uint64_t k, CameraFrame* frame) const;
    // Waits for a rendering ahead to finish and forgets it.
    void DiscardAhead();

    struct Setting {
        MonotonicTime since{};
        double exposure_s = 0.0;
        double gain_db = 0.0;
    };
    static constexpr std::size_t kSettingHistory = 8;
    // The newest frame index whose exposure started at or before `now`, or -1.
    std::int64_t LatestStarted(MonotonicTime now) const;
    const Setting& SettingAt(MonotonicTime t) const;

    const SimCameraSources* sources_;
    const Clock* clock_;
    const SimCameraSource* source_ = nullptr;
    CameraConfig config_;
    bool configured_ = false;
    bool streaming_ = false;
    MonotonicTime start_{};
    std::uint64_t next_frame_ = 0;  // the oldest frame not yet returned or dropped
    // Ring of the latest exposure settings, oldest first from settings_head_.
    std::array<Setting, kSettingHistory> settings_{};
    std::size_t settings_head_ = 0;
    std::size_t settings_count_ = 0;
    CameraCounters counters_;
    // Rendering ahead (pipelined sources only).
    std::unique_ptr<Worker> worker_;  // started at the first rendering ahead
    CameraFrame ahead_;               // the frame being or last rendered ahead
    bool ahead_pending_ = false;      // ahead_ holds a rendering not yet taken or discarded
    std::uint64_t ahead_version_ = 0;  // the state_version ahead_ was rendered under
    std::uint64_t rendered_ahead_ = 0;
    std::uint64_t ahead_discarded_ = 0;
};

}  // namespace forager::hal
