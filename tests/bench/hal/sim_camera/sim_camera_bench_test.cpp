// Camera renderer speed: one 640 x 480 BayerRG8 frame of the front camera
// (config/rover.yaml mount) in the demo world, with ground truth, as the sim
// camera source renders it. The rover drives a loop through the field at
// 1 m/s and 15 fps, so the views mix grass close up, patches, trees,
// samples and the horizon at the field's edge.
// Writes bench-sim-camera.json: camera_frame_ms_median (CPU time per frame of
// all the process's threads, since the renderer splits the rows over
// OpenCV's pool; on a shared machine the wall time mostly measures the
// neighbours). The calling thread's share and the wall time are printed.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <ctime>
#include <numbers>
#include <vector>

#include "hal/sim/camera/camera_renderer.hpp"
#include "hal/sim/world/world.hpp"
#include "hal/sim/world/world_config.hpp"
#include "tests/bench/bench_json.hpp"

namespace forager::hal::sim {
namespace {

double CpuMs(clockid_t clock) {
    timespec t{};
    clock_gettime(clock, &t);
    return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) * 1e-6;
}

TEST(SimCameraBench, FrontCameraFrameInTheDemoWorld) {
    const World world =
        GenerateWorld(LoadWorldConfig(std::string(FORAGER_SOURCE_DIR) + "/config/worlds/demo.yaml"));
    auto scene = std::make_shared<const CameraScene>(world);
    CameraRenderer renderer(scene, SimCameraSpec{});
    CameraFrame frame;
    frame.width = 640;
    frame.height = 480;
    frame.format = PixelFormat::kBayerRG8;
    frame.stride = 640;
    frame.pixels.assign(640 * 480, 0);
    frame.exposure_s = 0.004;
    FrameTruth truth;
    // A circle of 12 m radius round the field's middle, a lap per 75 s.
    const Eigen::Vector2d centre = world.boundary().Centroid();
    const int frames = 150;
    std::vector<double> cpu_ms, thread_ms, wall_ms;
    std::size_t objects_seen = 0;
    for (int k = -5; k < frames; ++k) {  // the first few warm the caches
        const double t = k / 15.0;
        const double a = t / 12.0;
        const double x = centre.x() + 12.0 * std::cos(a), y = centre.y() + 12.0 * std::sin(a);
        Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
        base.linear() = RotationFromRpy(0.0, 0.0, a + 0.5 * std::numbers::pi);
        base.translation() = Eigen::Vector3d(x, y, world.HeightAt(x, y));
        frame.time = TimeFromSeconds(t + 1.0);
        const double c0 = CpuMs(CLOCK_PROCESS_CPUTIME_ID), t0 = CpuMs(CLOCK_THREAD_CPUTIME_ID);
        const auto w0 = std::chrono::steady_clock::now();
        ASSERT_TRUE(renderer.Render(base, &frame, &truth));
        const auto w1 = std::chrono::steady_clock::now();
        const double c1 = CpuMs(CLOCK_PROCESS_CPUTIME_ID), t1 = CpuMs(CLOCK_THREAD_CPUTIME_ID);
        if (k < 0) continue;
        cpu_ms.push_back(c1 - c0);
        thread_ms.push_back(t1 - t0);
        wall_ms.push_back(std::chrono::duration<double, std::milli>(w1 - w0).count());
        objects_seen += truth.objects.size();
    }
    const double median = bench::Median(cpu_ms);
    std::printf("camera 640x480 BayerRG8, %d frames: cpu (all threads) median %.2f ms (p10 %.2f, "
                "p90 %.2f), calling thread %.2f ms, wall median %.2f ms; %.1f samples/confusers "
                "in view per frame\n",
                frames, median, bench::Percentile(cpu_ms, 0.1), bench::Percentile(cpu_ms, 0.9),
                bench::Median(thread_ms), bench::Median(wall_ms),
                static_cast<double>(objects_seen) / frames);
    bench::BenchJson json("sim-camera");
    json.Set("camera_frame_ms_median", median);
    json.Write();
    EXPECT_GT(median, 0.0);
}

}  // namespace
}  // namespace forager::hal::sim
