// RegisterWorldCameras: the three rover cameras as SimCamera sources that
// render the world at each frame's time, through the sim HAL's camera.

#include <gtest/gtest.h>

#include <algorithm>
#include <memory>

#include "hal/sim/camera/world_cameras.hpp"
#include "hal/sim/sim_camera.hpp"
#include "hal/sim/virtual_clock.hpp"
#include "tests/unit/hal/sim_camera/sim_camera_test_support.hpp"

namespace forager::hal::sim {
namespace {

using namespace testing;

std::vector<SimCameraSpec> RoverCameras() {
    std::vector<SimCameraSpec> cameras(3);
    cameras[0].device = "sim:front";
    cameras[1].device = "sim:left";
    cameras[1].mount.yaw_rad = 0.785398163397;
    cameras[2].device = "sim:right";
    cameras[2].mount.yaw_rad = -0.785398163397;
    return cameras;
}

CameraConfig Config(const std::string& device) {
    CameraConfig c;
    c.device = device;
    c.exposure_s = 0.003;
    return c;
}

TEST(WorldCameras, TheThreeCamerasStreamViewsOfTheWorld) {
    // Given a world with a ball 3.1 m ahead of where the rover will be at 0.4 s
    World world = GenerateWorld(FlatConfig());
    const std::uint32_t ball = world.AddSample(SampleClass::kBall, 23.0, 20.0, 0.0);
    world.Finalize();
    SimCameraSources sources;
    VirtualClock clock;
    std::vector<std::pair<std::string, FrameTruth>> truths;
    WorldCameraOptions options;
    options.truth_sink = [&](const std::string& device, const CameraFrame&, const FrameTruth& truth) {
        truths.emplace_back(device, truth);
    };
    // The rover drives along +x at 1 m/s from x = 19.5.
    auto pose_at = [](MonotonicTime t) { return BasePose(19.5 + ToSeconds(t), 20.0, 0.0); };
    ASSERT_TRUE(RegisterWorldCameras(world, RoverCameras(), pose_at, &sources, options));
    EXPECT_EQ(sources.Names(), (std::vector<std::string>{"sim:front", "sim:left", "sim:right"}));

    // When the front camera streams and frame 6, exposed at 0.4 s, is grabbed (it
    // is read out by 7/15 s)
    SimCamera front(&sources, &clock);
    ASSERT_TRUE(front.Configure(Config("sim:front")));
    ASSERT_TRUE(front.Start());
    clock.AdvanceTo(TimeFromSeconds(7.0 / 15.0 + 1e-3));
    CameraFrame frame;
    frame.pixels.reserve(640 * 480);
    ASSERT_EQ(front.Grab(&frame, Duration(0)), IoStatus::kOk);

    // Then it is a raw Bayer view in which the ball shows up, as the truth says
    EXPECT_EQ(frame.format, PixelFormat::kBayerRG8);
    EXPECT_NEAR(ToSeconds(frame.time), 0.4, 1e-6);
    ASSERT_EQ(truths.size(), 1u);
    EXPECT_EQ(truths[0].first, "sim:front");
    ASSERT_EQ(truths[0].second.objects.size(), 1u);
    EXPECT_EQ(truths[0].second.objects[0].object, ball);
    EXPECT_EQ(truths[0].second.time, frame.time);
    // (the camera, 0.3 m ahead of the base at x = 19.9 and 0.9 m up, sees it 2.8 m ahead)
    EXPECT_NEAR(truths[0].second.objects[0].range_m, std::hypot(2.8, 0.9 - 0.0335), 0.02);

    // and the side cameras, turned 45 degrees, do not see it
    for (const char* side : {"sim:left", "sim:right"}) {
        SimCamera camera(&sources, &clock);
        ASSERT_TRUE(camera.Configure(Config(side)));
        ASSERT_TRUE(camera.Start());
        clock.Advance(FromSeconds(0.1));
        CameraFrame f;
        ASSERT_EQ(camera.Grab(&f, Duration(0)), IoStatus::kOk);
        EXPECT_EQ(truths.back().first, side);
        EXPECT_TRUE(truths.back().second.objects.empty());
    }
}

TEST(WorldCameras, AFrameRenderedAheadIsTheBytesOfOneRenderedAtTheGrab) {
    // Given the rover driving past a ball, its front camera streaming
    World world = GenerateWorld(FlatConfig());
    world.AddSample(SampleClass::kBall, 23.0, 20.0, 0.0);
    world.Finalize();
    auto pose_at = [](MonotonicTime t) { return BasePose(19.5 + ToSeconds(t), 20.0, 0.0); };
    SimCameraSources sources;
    ASSERT_TRUE(RegisterWorldCameras(world, RoverCameras(), pose_at, &sources));
    VirtualClock clock;
    SimCamera front(&sources, &clock);
    ASSERT_TRUE(front.Configure(Config("sim:front")));
    ASSERT_TRUE(front.Start());

    // When frames 0 to 6 are grabbed on time (1 to 6 were rendered ahead)
    CameraFrame frame;
    for (std::uint64_t k = 1; k <= 7; ++k) {
        clock.AdvanceTo(front.FrameTime(k));
        ASSERT_EQ(front.Grab(&frame, Duration(0)), IoStatus::kOk);
    }
    EXPECT_EQ(front.frames_rendered_ahead(), 6u);

    // Then frame 6 is the bytes a renderer of the same world gives at its time
    auto scene = std::make_shared<const CameraScene>(world);
    CameraRenderer renderer(scene, RoverCameras()[0]);
    CameraFrame expected = frame;
    std::fill(expected.pixels.begin(), expected.pixels.end(), std::uint8_t{0});
    ASSERT_TRUE(renderer.Render(pose_at(frame.time), &expected));
    EXPECT_EQ(frame.sequence, 6u);
    EXPECT_TRUE(frame.pixels == expected.pixels);
}

TEST(WorldCameras, ASampleCollectedWhileTheNextFrameRendersIsGoneFromIt) {
    // Given the front camera showing a ball (frame 6, exposed at 0.4 s)
    World world = GenerateWorld(FlatConfig());
    const std::uint32_t ball = world.AddSample(SampleClass::kBall, 23.0, 20.0, 0.0);
    world.Finalize();
    std::vector<FrameTruth> truths;
    std::shared_ptr<CameraScene> scene;
    WorldCameraOptions options;
    options.truth_sink = [&](const std::string&, const CameraFrame&, const FrameTruth& truth) {
        truths.push_back(truth);
    };
    options.scene_out = &scene;
    auto pose_at = [](MonotonicTime t) { return BasePose(19.5 + ToSeconds(t), 20.0, 0.0); };
    SimCameraSources sources;
    ASSERT_TRUE(RegisterWorldCameras(world, RoverCameras(), pose_at, &sources, options));
    VirtualClock clock;
    SimCamera front(&sources, &clock);
    ASSERT_TRUE(front.Configure(Config("sim:front")));
    ASSERT_TRUE(front.Start());
    clock.AdvanceTo(front.FrameTime(7));
    CameraFrame frame;
    ASSERT_EQ(front.Grab(&frame, Duration(0)), IoStatus::kOk);
    ASSERT_EQ(truths.size(), 1u);
    ASSERT_EQ(truths[0].objects.size(), 1u);

    // When the collector picks the ball up while frame 7 renders ahead
    scene->SetObjectHidden(ball, true);
    clock.AdvanceTo(front.FrameTime(8));
    ASSERT_EQ(front.Grab(&frame, Duration(0)), IoStatus::kOk);

    // Then frame 7 shows the world without it, as a rendering at the grab would
    EXPECT_EQ(frame.sequence, 7u);
    ASSERT_EQ(truths.size(), 2u);
    EXPECT_TRUE(truths[1].objects.empty());
    EXPECT_EQ(truths[1].time, frame.time);
}

TEST(WorldCameras, BadCameraListsAreRefusedAndNothingIsRegistered) {
    const World world = GenerateWorld(FlatConfig());
    SimCameraSources sources;
    auto pose_at = [](MonotonicTime) { return BasePose(20.0, 20.0, 0.0); };
    std::vector<SimCameraSpec> twice = RoverCameras();
    twice[2].device = "sim:front";
    const Status dup = RegisterWorldCameras(world, twice, pose_at, &sources);
    EXPECT_FALSE(dup);
    EXPECT_NE(dup.message().find("sim:front"), std::string::npos);
    std::vector<SimCameraSpec> flat = RoverCameras();
    flat[1].focal_length_px = 0.0;
    EXPECT_FALSE(RegisterWorldCameras(world, flat, pose_at, &sources));
    std::vector<SimCameraSpec> unnamed = RoverCameras();
    unnamed[0].device.clear();
    EXPECT_FALSE(RegisterWorldCameras(world, unnamed, pose_at, &sources));
    EXPECT_FALSE(RegisterWorldCameras(world, RoverCameras(), nullptr, &sources));
    EXPECT_FALSE(RegisterWorldCameras(world, RoverCameras(), pose_at, nullptr));
    EXPECT_TRUE(sources.Names().empty());
}

}  // namespace
}  // namespace forager::hal::sim
