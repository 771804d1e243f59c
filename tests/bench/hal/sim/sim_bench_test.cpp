// Simulator benchmark (issue 4), written to bench-sim.json:
// - lidar_revolution_ms_median: one HDL-32E revolution (~181 packets, ~69,500
//   rays) ray-cast and encoded, in the cluttered nsrrc world, rover at its
//   start. Measured as the thread's CPU time: the work of one core, not the
//   wall time other processes on a shared machine add (both are printed).
// - camera_frame_ms_median: one 640 x 480 Bayer frame of the front camera
//   (hal/sim/camera renderer) in the demo world: the CPU time of all the
//   process's threads (the rows are rendered on OpenCV's pool), so it is the
//   frame's whole CPU cost; the calling thread's share and the wall time are printed.
// - realtime_factor_demo: simulated seconds per wall second of the demo world
//   with its full sensor set — lidar (data and position packets), IMU streaming
//   C8 at 100 Hz, four ODrive nodes, three cameras at 15 fps grabbed by the
//   rover side — while the rover drives a fixed curve at 50 Hz commands. The
//   factor without the cameras is printed too.

#include <gtest/gtest.h>
#include <time.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <vector>

#include "hal/sim/camera/camera_renderer.hpp"
#include "hal/sim/sim_hal.hpp"
#include "hal/sim/world/lidar_sim.hpp"
#include "hal/sim/world/ray_caster.hpp"
#include "hal/sim/world/sim_world.hpp"
#include "tests/bench/bench_json.hpp"

namespace forager::hal::sim {
namespace {

std::string WorldFile(const std::string& name) {
    return std::string(FORAGER_SOURCE_DIR) + "/config/worlds/" + name + ".yaml";
}

double ThreadCpuMs() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

// CPU time of every thread of the process: the renderer splits a frame's
// rows over OpenCV's pool, so the calling thread's time alone undercounts.
double ProcessCpuMs() {
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

double WallMs() {
    return std::chrono::duration<double, std::milli>(
               std::chrono::steady_clock::now().time_since_epoch())
        .count();
}

Eigen::Isometry3d StartPose(const World& world) {
    const Pose2 start = world.start_pose();
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = RotationFromRpy(0.0, 0.0, start.yaw_rad);
    pose.translation() =
        Eigen::Vector3d(start.x_m, start.y_m, world.HeightAt(start.x_m, start.y_m));
    return pose;
}

double LidarRevolutionMs(const std::string& world_name, int revolutions) {
    const World world = GenerateWorld(LoadWorldConfig(WorldFile(world_name)));
    const RayCaster caster(world);
    const Hdl32eSim lidar(&caster, LidarParams{}, 1, MonotonicTime{});
    const Eigen::Isometry3d pose = StartPose(world);
    const Hdl32eSim::PoseAt pose_at = [&](MonotonicTime) { return pose; };
    std::array<std::uint8_t, kHdl32eDataPacketBytes> packet{};
    const auto per_rev = static_cast<std::uint64_t>(std::ceil(lidar.PacketsPerRevolution()));
    std::vector<double> cpu, wall;
    std::uint64_t index = 0;
    unsigned returns = 0;
    for (int r = 0; r < revolutions; ++r) {
        const double c0 = ThreadCpuMs(), w0 = WallMs();
        for (std::uint64_t k = 0; k < per_rev; ++k) {
            lidar.BuildDataPacket(index++, pose_at, packet);
            returns += packet[4] != 0 || packet[5] != 0;
        }
        cpu.push_back(ThreadCpuMs() - c0);
        wall.push_back(WallMs() - w0);
    }
    std::printf(
        "lidar %s: %llu packets/rev (%llu rays), cpu median %.2f ms (p90 %.2f), "
        "wall median %.2f ms (%u)\n",
        world_name.c_str(), static_cast<unsigned long long>(per_rev),
        static_cast<unsigned long long>(per_rev * 384), bench::Median(cpu),
        bench::Percentile(cpu, 0.9), bench::Median(wall), returns);
    return bench::Median(cpu);
}

double CameraFrameMs(int frames) {
    const World world = GenerateWorld(LoadWorldConfig(WorldFile("demo")));
    auto scene = std::make_shared<const CameraScene>(world);
    CameraRenderer renderer(scene, SimCameraSpec{});
    CameraFrame frame;
    frame.width = 640;
    frame.height = 480;
    frame.format = PixelFormat::kBayerRG8;
    frame.stride = 640;
    frame.pixels.resize(640 * 480);
    frame.exposure_s = 0.004;
    Eigen::Isometry3d pose = StartPose(world);
    std::vector<double> cpu, thread_cpu, wall;
    for (int k = -3; k < frames; ++k) {  // the first few warm the caches and the pool
        frame.time = MonotonicTime{} + std::chrono::milliseconds(66 * (k + 3));
        pose.translation().x() += 0.05;  // the rover creeps forward
        const double c0 = ProcessCpuMs(), t0 = ThreadCpuMs(), w0 = WallMs();
        EXPECT_TRUE(renderer.Render(pose, &frame));
        if (k < 0) continue;
        cpu.push_back(ProcessCpuMs() - c0);
        thread_cpu.push_back(ThreadCpuMs() - t0);
        wall.push_back(WallMs() - w0);
    }
    std::printf(
        "camera 640x480 BayerRG8: cpu (all threads) median %.2f ms (p90 %.2f), calling thread "
        "%.2f ms, wall median %.2f ms\n",
        bench::Median(cpu), bench::Percentile(cpu, 0.9), bench::Median(thread_cpu),
        bench::Median(wall));
    return bench::Median(cpu);
}

CanFrame Frame(std::uint8_t node, std::uint8_t cmd, std::initializer_list<std::uint8_t> data) {
    CanFrame f;
    f.id = static_cast<std::uint32_t>(node) << 5 | cmd;
    f.length = static_cast<std::uint8_t>(data.size());
    std::copy(data.begin(), data.end(), f.data.begin());
    return f;
}

double RealtimeFactorDemo(double sim_seconds, bool cameras) {
    SimHal sim = MakeSimHal({});
    SimWorld world(GenerateWorld(LoadWorldConfig(WorldFile("demo"))), {}, sim.world);
    Hal& hal = sim.hal;
    // Three cameras as config/rover.yaml mounts them, rendered from the true pose.
    auto scene = std::make_shared<const CameraScene>(world.world());
    std::vector<std::unique_ptr<CameraRenderer>> renderers;
    const char* names[3] = {"sim:front", "sim:left", "sim:right"};
    const double yaws[3] = {0.0, 0.785398163397, -0.785398163397};
    for (int c = 0; c < (cameras ? 3 : 0); ++c) {
        SimCameraSpec spec;
        spec.device = names[c];
        spec.mount = {0.3, 0.0, 0.9, 0.0, 0.6, yaws[c]};
        renderers.push_back(std::make_unique<CameraRenderer>(scene, spec));
        CameraRenderer* renderer = renderers.back().get();
        sim.world.cameras->Register(names[c], [renderer, &world](CameraFrame* f) {
            renderer->Render(world.TruthAt(f->time).WorldFromBase(), f);
        });
    }
    std::vector<CameraFrame> frames(3);
    for (int c = 0; c < (cameras ? 3 : 0); ++c) {
        CameraConfig config;
        config.device = names[c];
        EXPECT_TRUE(hal.cameras[static_cast<std::size_t>(c)]->Configure(config).ok());
        EXPECT_TRUE(hal.cameras[static_cast<std::size_t>(c)]->Start().ok());
    }
    UdpConfig data;
    data.port = 2368;
    UdpConfig position;
    position.port = 8308;
    EXPECT_TRUE(hal.lidar_data->Open(data).ok());
    EXPECT_TRUE(hal.lidar_position->Open(position).ok());
    SerialConfig serial;
    serial.device = "/dev/ttyUSB0";
    EXPECT_TRUE(hal.imu->Open(serial).ok());
    EXPECT_TRUE(hal.motors->Open(CanConfig{}).ok());
    const std::uint8_t start_stream[] = {0xC4, 0xC1, 0x29, 0xC8};
    hal.imu->Write(start_stream);
    for (std::uint8_t node = 0; node < 4; ++node) {
        hal.motors->Send(Frame(node, 0x0B, {2, 0, 0, 0, 2, 0, 0, 0}));
        hal.motors->Send(Frame(node, 0x07, {8, 0, 0, 0}));
    }
    std::vector<std::uint8_t> buffer(1500);
    std::uint64_t packets = 0, imu_bytes = 0, can_frames = 0, images = 0;
    const double c0 = ProcessCpuMs(), w0 = WallMs();
    const int steps = static_cast<int>(sim_seconds / 0.01);
    for (int step = 0; step < steps; ++step) {
        sim.world.clock->Advance(std::chrono::milliseconds(10));
        DatagramInfo info;
        while (hal.lidar_data->Receive(buffer, Duration(0), &info) == IoStatus::kOk) ++packets;
        while (hal.lidar_position->Receive(buffer, Duration(0), &info) == IoStatus::kOk) {
        }
        for (;;) {
            const SerialRead r = hal.imu->Read(buffer, Duration(0));
            if (r.status != IoStatus::kOk) break;
            imu_bytes += r.bytes;
        }
        CanEvent event;
        while (hal.motors->Receive(&event, Duration(0)) == IoStatus::kOk) ++can_frames;
        for (int c = 0; c < (cameras ? 3 : 0); ++c) {
            if (hal.cameras[static_cast<std::size_t>(c)]->Grab(&frames[static_cast<std::size_t>(c)],
                                                               Duration(0)) == IoStatus::kOk) {
                ++images;
            }
        }
        if (step % 2 == 0) {  // 50 Hz wheel commands: a gentle left curve at ~0.8 m/s
            for (std::uint8_t node = 0; node < 4; ++node) {
                CanFrame f = Frame(node, 0x0D, {0, 0, 0, 0, 0, 0, 0, 0});
                const float rev_s = node < 2 ? 11.0f : 14.0f;
                std::memcpy(f.data.data(), &rev_s, 4);
                hal.motors->Send(f);
            }
        }
    }
    const double cpu_s = (ProcessCpuMs() - c0) * 1e-3, wall_s = (WallMs() - w0) * 1e-3;
    std::printf(
        "demo %s: %.1f s simulated in %.2f s wall (%.2f s cpu): %llu lidar "
        "packets, %llu IMU bytes, %llu CAN frames, %llu images; rover moved %.1f m\n",
        cameras ? "full sensor set" : "without cameras", sim_seconds, wall_s, cpu_s,
        static_cast<unsigned long long>(packets), static_cast<unsigned long long>(imu_bytes),
        static_cast<unsigned long long>(can_frames), static_cast<unsigned long long>(images),
        world.Truth().odometer_m);
    std::printf("realtime factor: %.2f (wall), %.2f (simulated s per s of CPU, all threads)\n",
                sim_seconds / wall_s, sim_seconds / cpu_s);
    EXPECT_GT(world.Truth().odometer_m, 5.0);
    if (cameras) {
        EXPECT_GT(images, static_cast<std::uint64_t>(3 * 15 * sim_seconds * 0.9));
    }
    return sim_seconds / wall_s;
}

TEST(SimBench, LidarCameraAndRealtimeFactor) {
    LidarRevolutionMs("demo", 20);
    const double lidar_ms = LidarRevolutionMs("nsrrc", 30);
    const double camera_ms = CameraFrameMs(20);
    RealtimeFactorDemo(20.0, false);  // printed for comparison: lidar, IMU and motors only
    const double factor = RealtimeFactorDemo(20.0, true);
    bench::BenchJson json("sim");
    json.Set("lidar_revolution_ms_median", lidar_ms);
    json.Set("camera_frame_ms_median", camera_ms);
    json.Set("realtime_factor_demo", factor);
    json.Write();
}

}  // namespace
}  // namespace forager::hal::sim
