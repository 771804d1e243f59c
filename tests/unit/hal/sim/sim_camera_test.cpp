// SimCamera: frame rate on virtual time, drops when the grabber is late,
// sequence numbers, exposure/gain on the frame, rendering by the world, and
// rendering ahead on the camera's worker thread for a pipelined source.
#include "hal/sim/sim_camera.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <thread>
#include <vector>

#include "hal/sim/virtual_clock.hpp"

namespace forager::hal {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;

CameraConfig Front() {
    CameraConfig config;
    config.device = "sim:front";
    config.width = 8;
    config.height = 4;
    config.format = PixelFormat::kBayerRG8;
    config.frame_rate_hz = 15.0;
    config.exposure_s = 0.004;
    config.gain_db = 0.0;
    return config;
}

class SimCameraTest : public ::testing::Test {
protected:
    void SetUp() override {
        // The world renders each frame's sequence number into its first pixel
        // and remembers when it was asked.
        sources_.Register("sim:front", [this](CameraFrame* frame) {
            frame->pixels[0] = static_cast<std::uint8_t>(frame->sequence);
            rendered_at_.push_back(frame->time);
        });
        ASSERT_TRUE(camera_.Configure(Front()).ok());
    }

    VirtualClock clock_;
    SimCameraSources sources_;
    SimCamera camera_{&sources_, &clock_};
    CameraFrame frame_;
    std::vector<MonotonicTime> rendered_at_;
};

TEST_F(SimCameraTest, OneSecondAtFifteenFramesPerSecondGivesFifteenFrames) {
    // Given a camera started at 0 and grabbed every 10 ms for one second
    ASSERT_TRUE(camera_.Start().ok());
    std::vector<std::uint64_t> sequences;
    for (int ms = 0; ms <= 1000; ms += 10) {
        clock_.AdvanceTo(MonotonicTime(milliseconds(ms)));
        while (camera_.Grab(&frame_, milliseconds(100)) == IoStatus::kOk) {
            sequences.push_back(frame_.sequence);
            EXPECT_EQ(frame_.time, camera_.FrameTime(frame_.sequence));
            EXPECT_LE(frame_.time + milliseconds(66), clock_.Now());
        }
    }
    // Then 15 frames came, numbered 0..14, none dropped
    ASSERT_EQ(sequences.size(), 15u);
    for (std::uint64_t k = 0; k < 15; ++k) EXPECT_EQ(sequences[k], k);
    EXPECT_EQ(camera_.Counters().frames, 15u);
    EXPECT_EQ(camera_.Counters().dropped, 0u);
    EXPECT_GT(camera_.Counters().timeouts, 0u);
}

TEST_F(SimCameraTest, AFrameIsAvailableOnePeriodAfterItsExposureStarts) {
    ASSERT_TRUE(camera_.Start().ok());
    EXPECT_EQ(camera_.Grab(&frame_, milliseconds(0)), IoStatus::kTimeout);
    clock_.AdvanceTo(camera_.FrameTime(1) - Duration(1));
    EXPECT_EQ(camera_.Grab(&frame_, milliseconds(0)), IoStatus::kTimeout);
    clock_.AdvanceTo(camera_.FrameTime(1));
    ASSERT_EQ(camera_.Grab(&frame_, milliseconds(0)), IoStatus::kOk);
    EXPECT_EQ(frame_.sequence, 0u);
    EXPECT_EQ(frame_.time, MonotonicTime{});
    EXPECT_EQ(camera_.Grab(&frame_, milliseconds(0)), IoStatus::kTimeout);
}

TEST_F(SimCameraTest, GrabbingLateReturnsTheNewestFrameAndCountsTheSkippedOnes) {
    // Given a camera left alone for one second
    ASSERT_TRUE(camera_.Start().ok());
    clock_.AdvanceTo(MonotonicTime(seconds(1)));

    // When grabbed once
    ASSERT_EQ(camera_.Grab(&frame_, milliseconds(0)), IoStatus::kOk);

    // Then it is the newest frame (14), the 14 older ones count as dropped,
    // and only the returned frame was rendered
    EXPECT_EQ(frame_.sequence, 14u);
    EXPECT_EQ(frame_.pixels[0], 14);
    EXPECT_EQ(camera_.Counters().dropped, 14u);
    EXPECT_EQ(rendered_at_, std::vector<MonotonicTime>{camera_.FrameTime(14)});
    EXPECT_EQ(camera_.Grab(&frame_, milliseconds(0)), IoStatus::kTimeout);

    // When it keeps up again, then the sequence continues without gaps
    clock_.AdvanceTo(camera_.FrameTime(16));
    ASSERT_EQ(camera_.Grab(&frame_, milliseconds(0)), IoStatus::kOk);
    EXPECT_EQ(frame_.sequence, 15u);
    EXPECT_EQ(camera_.Counters().dropped, 14u);
}

TEST_F(SimCameraTest, FramesCarryGeometryAndTheBufferIsReused) {
    ASSERT_TRUE(camera_.Start().ok());
    clock_.AdvanceTo(camera_.FrameTime(1));
    ASSERT_EQ(camera_.Grab(&frame_, milliseconds(0)), IoStatus::kOk);
    EXPECT_EQ(frame_.width, 8);
    EXPECT_EQ(frame_.height, 4);
    EXPECT_EQ(frame_.stride, 8u);
    EXPECT_EQ(frame_.format, PixelFormat::kBayerRG8);
    ASSERT_EQ(frame_.pixels.size(), 32u);
    const std::uint8_t* buffer = frame_.pixels.data();
    clock_.AdvanceTo(camera_.FrameTime(2));
    ASSERT_EQ(camera_.Grab(&frame_, milliseconds(0)), IoStatus::kOk);
    EXPECT_EQ(frame_.pixels.data(), buffer);
}

TEST_F(SimCameraTest, ExposureChangesApplyToFramesExposedAfterThem) {
    // Given a streaming camera; frame 2 starts exposing at FrameTime(2)
    ASSERT_TRUE(camera_.Start().ok());
    clock_.AdvanceTo(camera_.FrameTime(2) - milliseconds(1));
    // When auto-exposure asks for 10 ms at 6 dB just before frame 2 starts
    ASSERT_TRUE(camera_.SetExposure(0.010, 6.0).ok());

    // Then frame 1 (already exposing) keeps the old values, frame 2 has the new
    clock_.AdvanceTo(camera_.FrameTime(2));
    ASSERT_EQ(camera_.Grab(&frame_, milliseconds(0)), IoStatus::kOk);
    EXPECT_EQ(frame_.sequence, 1u);
    EXPECT_DOUBLE_EQ(frame_.exposure_s, 0.004);
    EXPECT_DOUBLE_EQ(frame_.gain_db, 0.0);
    clock_.AdvanceTo(camera_.FrameTime(3));
    ASSERT_EQ(camera_.Grab(&frame_, milliseconds(0)), IoStatus::kOk);
    EXPECT_EQ(frame_.sequence, 2u);
    EXPECT_DOUBLE_EQ(frame_.exposure_s, 0.010);
    EXPECT_DOUBLE_EQ(frame_.gain_db, 6.0);

    // And an exposure longer than the frame period is clamped to it
    ASSERT_TRUE(camera_.SetExposure(1.0, 6.0).ok());
    clock_.AdvanceTo(camera_.FrameTime(5));
    ASSERT_EQ(camera_.Grab(&frame_, milliseconds(0)), IoStatus::kOk);
    EXPECT_DOUBLE_EQ(frame_.exposure_s, 1.0 / 15.0);
    EXPECT_FALSE(camera_.SetExposure(-1.0, 0.0).ok());
}

TEST_F(SimCameraTest, SequenceRestartsAtStartAndStoppedCameraReportsClosed) {
    EXPECT_EQ(camera_.Grab(&frame_, milliseconds(0)), IoStatus::kClosed);
    ASSERT_TRUE(camera_.Start().ok());
    clock_.AdvanceTo(MonotonicTime(seconds(1)));
    camera_.Stop();
    EXPECT_EQ(camera_.Grab(&frame_, milliseconds(0)), IoStatus::kClosed);
    ASSERT_TRUE(camera_.Start().ok());
    clock_.Advance(milliseconds(100));
    ASSERT_EQ(camera_.Grab(&frame_, milliseconds(0)), IoStatus::kOk);
    EXPECT_EQ(frame_.sequence, 0u);
    EXPECT_EQ(frame_.time, MonotonicTime(seconds(1)));
}

TEST_F(SimCameraTest, ConfigureFailsForAnUnknownCameraOrBadSettings) {
    SimCamera camera(&sources_, &clock_);
    CameraConfig config = Front();
    config.device = "sim:rear";
    const Status unknown = camera.Configure(config);
    EXPECT_FALSE(unknown.ok());
    EXPECT_NE(unknown.message().find("sim:rear"), std::string::npos) << unknown.message();
    EXPECT_FALSE(camera.Start().ok());
    config = Front();
    config.frame_rate_hz = 0.0;
    EXPECT_FALSE(camera.Configure(config).ok());
    config = Front();
    config.width = 0;
    EXPECT_FALSE(camera.Configure(config).ok());
    ASSERT_TRUE(camera_.Start().ok());
    EXPECT_FALSE(camera_.Configure(Front()).ok());  // streaming: stop first
}

TEST_F(SimCameraTest, TheSameGrabPatternGivesTheSameFrames) {
    auto run = [] {
        VirtualClock clock;
        SimCameraSources sources;
        sources.Register("sim:front", [](CameraFrame* frame) {
            const auto t = frame->time.time_since_epoch().count();
            for (std::size_t i = 0; i < frame->pixels.size(); ++i) {
                frame->pixels[i] = static_cast<std::uint8_t>((t >> 20) + i);
            }
        });
        SimCamera camera(&sources, &clock);
        camera.Configure(Front());
        camera.Start();
        CameraFrame frame;
        std::vector<std::int64_t> trace;
        for (int step = 0; step < 60; ++step) {
            clock.Advance(milliseconds(step % 9 * 17));
            if (step % 11 == 0) camera.SetExposure(0.001 * step + 0.001, step % 4);
            if (camera.Grab(&frame, milliseconds(0)) != IoStatus::kOk) continue;
            trace.push_back(static_cast<std::int64_t>(frame.sequence));
            trace.push_back(frame.time.time_since_epoch().count());
            trace.push_back(static_cast<std::int64_t>(frame.exposure_s * 1e6));
            trace.insert(trace.end(), frame.pixels.begin(), frame.pixels.end());
        }
        trace.push_back(static_cast<std::int64_t>(camera.Counters().dropped));
        return trace;
    };
    EXPECT_EQ(run(), run());
}

// A frame's bytes from its stamp and a world state, as a world renderer
// makes them: a pure function.
void Paint(CameraFrame* frame, std::uint64_t state) {
    const auto t = static_cast<std::uint64_t>(frame->time.time_since_epoch().count());
    const auto exposure_us = static_cast<std::uint64_t>(frame->exposure_s * 1e6);
    const auto gain = static_cast<std::uint64_t>(frame->gain_db);
    for (std::size_t i = 0; i < frame->pixels.size(); ++i) {
        frame->pixels[i] = static_cast<std::uint8_t>((t >> 20) + 7 * exposure_us + 31 * gain +
                                                     101 * state + i);
    }
}

// A grab pattern with late grabs, exposure changes on frame boundaries and
// world changes between grabs; the trace of every frame returned.
std::vector<std::int64_t> GrabPattern(SimCameraSources* sources, VirtualClock* clock,
                                      std::atomic<std::uint64_t>* state, SimCamera* camera) {
    (void)sources;
    camera->Configure(Front());
    camera->Start();
    CameraFrame frame;
    std::vector<std::int64_t> trace;
    auto grab = [&] {
        if (camera->Grab(&frame, milliseconds(0)) != IoStatus::kOk) return;
        trace.push_back(static_cast<std::int64_t>(frame.sequence));
        trace.push_back(frame.time.time_since_epoch().count());
        trace.push_back(static_cast<std::int64_t>(frame.exposure_s * 1e6));
        trace.insert(trace.end(), frame.pixels.begin(), frame.pixels.end());
    };
    for (int step = 0; step < 90; ++step) {
        clock->Advance(milliseconds(step % 9 * 17));
        if (step % 5 == 0) {
            // A grab at a frame's exposure start, then an exposure change at
            // the same time (as an auto-exposure step after the grab would
            // make): it applies to that frame, which is rendering ahead already.
            const auto next = static_cast<std::uint64_t>(std::floor(ToSeconds(clock->Now()) * 15.0)) + 1;
            clock->AdvanceTo(camera->FrameTime(next));
            grab();
            camera->SetExposure(0.001 * (step % 7) + 0.001, (step / 10) % 4);
        }
        if (step % 7 == 3) state->fetch_add(1);
        grab();
    }
    trace.push_back(static_cast<std::int64_t>(camera->Counters().dropped));
    trace.push_back(static_cast<std::int64_t>(camera->Counters().frames));
    return trace;
}

SimPipelinedSource PaintingSource(std::atomic<std::uint64_t>* state) {
    SimPipelinedSource source;
    source.prepare = [state](const CameraFrame&) {
        return SimFrameRendering([state](CameraFrame* frame) {
            const std::uint64_t now = state->load();
            Paint(frame, now);
            return now;
        });
    };
    source.state_version = [state] { return state->load(); };
    return source;
}

TEST(SimCameraPipelined, RenderingAheadGivesTheFramesRenderingAtTheGrabGives) {
    // Given the same world rendered by a plain source (at the grab) and by a
    // pipelined one (ahead, on the camera's worker)
    std::atomic<std::uint64_t> plain_state{0};
    std::atomic<std::uint64_t> pipelined_state{0};
    VirtualClock plain_clock;
    VirtualClock pipelined_clock;
    SimCameraSources plain;
    plain.Register("sim:front", [&plain_state](CameraFrame* frame) { Paint(frame, plain_state); });
    SimCameraSources pipelined;
    pipelined.Register("sim:front", PaintingSource(&pipelined_state));
    SimCamera plain_camera(&plain, &plain_clock);
    SimCamera pipelined_camera(&pipelined, &pipelined_clock);

    // When both are grabbed in the same pattern
    const auto expected = GrabPattern(&plain, &plain_clock, &plain_state, &plain_camera);
    const auto got = GrabPattern(&pipelined, &pipelined_clock, &pipelined_state, &pipelined_camera);

    // Then every frame is the same bytes, stamps and counts
    EXPECT_EQ(got, expected);
    // and the pattern took frames rendered ahead and rendered others again
    EXPECT_GE(pipelined_camera.frames_rendered_ahead(), 15u);
    EXPECT_GT(pipelined_camera.renderings_discarded(), 5u);
    EXPECT_EQ(plain_camera.frames_rendered_ahead(), 0u);
}

TEST(SimCameraPipelined, TheNextFrameIsRenderedOnTheWorkerWhileTheGrabberWorks) {
    // Given a pipelined source that notes the thread each rendering ran on
    std::vector<std::thread::id> render_threads;
    std::vector<std::thread::id> prepare_threads;
    SimCameraSources sources;
    SimPipelinedSource source;
    source.prepare = [&](const CameraFrame&) {
        prepare_threads.push_back(std::this_thread::get_id());
        return SimFrameRendering([&render_threads](CameraFrame* frame) {
            render_threads.push_back(std::this_thread::get_id());
            frame->pixels[0] = static_cast<std::uint8_t>(frame->sequence);
            return std::uint64_t{0};
        });
    };
    source.state_version = [] { return std::uint64_t{0}; };
    std::vector<std::uint64_t> delivered;
    source.deliver = [&](const CameraFrame& frame) { delivered.push_back(frame.sequence); };
    sources.Register("sim:front", source);
    VirtualClock clock;
    SimCamera camera(&sources, &clock);
    ASSERT_TRUE(camera.Configure(Front()).ok());
    ASSERT_TRUE(camera.Start().ok());

    // When three frames are grabbed on time
    CameraFrame frame;
    std::vector<std::uint8_t> first_pixels;
    for (int i = 1; i <= 3; ++i) {
        clock.AdvanceTo(camera.FrameTime(static_cast<std::uint64_t>(i)));
        ASSERT_EQ(camera.Grab(&frame, milliseconds(0)), IoStatus::kOk);
        EXPECT_EQ(frame.sequence, static_cast<std::uint64_t>(i - 1));
        EXPECT_EQ(frame.pixels[0], static_cast<std::uint8_t>(i - 1));
    }

    // Then the first was rendered at the grab and the next two ahead, on
    // another thread; the world was read on the grabbing thread only
    EXPECT_EQ(camera.frames_rendered_ahead(), 2u);
    camera.Stop();
    ASSERT_EQ(render_threads.size(), 4u);  // the fourth, rendered ahead, is discarded at Stop
    EXPECT_EQ(render_threads[0], std::this_thread::get_id());
    EXPECT_NE(render_threads[1], std::this_thread::get_id());
    for (const auto& id : prepare_threads) EXPECT_EQ(id, std::this_thread::get_id());
    // and each returned frame was delivered once, in order
    EXPECT_EQ(delivered, (std::vector<std::uint64_t>{0, 1, 2}));
    EXPECT_EQ(camera.renderings_discarded(), 1u);
}

TEST(SimCameraPipelined, AFrameRenderedAheadIsNotReturnedAfterARestart) {
    std::atomic<std::uint64_t> state{0};
    SimCameraSources sources;
    sources.Register("sim:front", PaintingSource(&state));
    VirtualClock clock;
    SimCamera camera(&sources, &clock);
    ASSERT_TRUE(camera.Configure(Front()).ok());
    ASSERT_TRUE(camera.Start().ok());
    clock.Advance(milliseconds(70));
    CameraFrame frame;
    ASSERT_EQ(camera.Grab(&frame, milliseconds(0)), IoStatus::kOk);

    // When the camera is restarted later, frame 0 is exposed anew
    camera.Stop();
    clock.Advance(seconds(3));
    ASSERT_TRUE(camera.Start().ok());
    clock.Advance(milliseconds(70));
    ASSERT_EQ(camera.Grab(&frame, milliseconds(0)), IoStatus::kOk);
    CameraFrame expected = frame;
    Paint(&expected, 0);
    EXPECT_EQ(frame.sequence, 0u);
    EXPECT_EQ(frame.pixels, expected.pixels);
    EXPECT_EQ(camera.frames_rendered_ahead(), 0u);
}

TEST(SimCameraPipelined, ASourceWithoutPrepareIsRefused) {
    SimCameraSources sources;
    sources.Register("sim:front", SimPipelinedSource{});
    VirtualClock clock;
    SimCamera camera(&sources, &clock);
    const Status s = camera.Configure(Front());
    EXPECT_FALSE(s.ok());
    EXPECT_NE(s.message().find("sim:front"), std::string::npos);
}

}  // namespace
}  // namespace forager::hal
