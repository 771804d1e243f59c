// The replay backend hands recorded events to the HAL devices at their
// recorded times on virtual time, swallows what the rover sends, and gives
// camera frames out when the sim camera would have.
#include "mission/replay_hal.hpp"

#include <gtest/gtest.h>

#include <array>
#include <filesystem>
#include <vector>

#include "drivers/recording/recorder.hpp"
#include "hal/sim/virtual_clock.hpp"

namespace forager::mission {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

MonotonicTime Ms(double ms) { return MonotonicTime(Duration(static_cast<std::int64_t>(ms * 1e6))); }

fs::path FreshFolder(const std::string& name) {
    const fs::path dir = fs::temp_directory_path() / ("forager-replay-hal-" + name);
    fs::remove_all(dir);
    return dir;
}

hal::VirtualClock& Clock(ReplayHal& replay) {
    return *static_cast<hal::VirtualClock*>(replay.hal().clock.get());
}

// The sim camera's exposure time of frame k at 15 Hz from time 0.
MonotonicTime FrameTime(std::uint64_t k) {
    return MonotonicTime(Duration(std::llround(static_cast<double>(k) * 1e9 / 15.0)));
}

hal::CameraFrame Frame(std::uint64_t k) {
    hal::CameraFrame f;
    f.width = 4;
    f.height = 2;
    f.stride = 4;
    f.format = hal::PixelFormat::kMono8;
    f.pixels.assign(8, static_cast<std::uint8_t>(10 + k));
    f.time = FrameTime(k);
    f.sequence = k;
    f.exposure_s = 0.004;
    return f;
}

class ReplayHalTest : public ::testing::Test {
  protected:
    void Record(const fs::path& folder) {
        drivers::recording::Recorder recorder;
        drivers::recording::RecorderConfig rc;
        rc.folder = folder.string();
        rc.camera_names = {"front"};
        rc.extra[kScheduleStartKey] = "0";
        rc.extra[kScheduleEndKey] = "50000000";
        ASSERT_TRUE(recorder.Open(rc).ok());
        // Payloads of the HDL-32E's sizes (data 1206 bytes, position 512).
        const std::vector<std::uint8_t> data(1206, 0xAB), position(512, 0x11);
        const std::array<std::uint8_t, 3> imu = {1, 2, 3};
        const std::array<std::uint8_t, 1> command = {9};
        EXPECT_TRUE(recorder.RecordLidar(data, 2368, Ms(5)));
        EXPECT_TRUE(recorder.RecordLidar(position, 8308, Ms(6)));
        EXPECT_TRUE(recorder.RecordImu(imu, Ms(12)));
        EXPECT_TRUE(recorder.RecordImu(command, Ms(13), true));
        hal::CanFrame frame;
        frame.id = 0x21;
        frame.length = 2;
        frame.data[0] = 7;
        frame.time = Ms(15);
        EXPECT_TRUE(recorder.RecordCan(frame));
        frame.id = 0x2D;
        frame.time = Ms(16);
        EXPECT_TRUE(recorder.RecordCan(frame, true));
        for (std::uint64_t k = 0; k < 3; ++k) EXPECT_TRUE(recorder.RecordCameraFrame(0, Frame(k)));
        ASSERT_TRUE(recorder.Close().ok());
    }

    std::unique_ptr<ReplayHal> OpenReplay(const fs::path& folder) {
        hal::Status s;
        auto replay = ReplayHal::Open(folder.string(), {}, &s);
        EXPECT_TRUE(s.ok()) << s.message();
        return replay;
    }
};

TEST_F(ReplayHalTest, DevicesDeliverTheRecordedEventsAtTheirTimes) {
    const fs::path folder = FreshFolder("devices");
    Record(folder);
    auto replay = OpenReplay(folder);
    ASSERT_TRUE(replay);
    hal::Hal& h = replay->hal();
    ASSERT_EQ(replay->recorded_duration(), std::optional<Duration>(50ms));
    hal::UdpConfig udp;
    udp.port = 2368;
    ASSERT_TRUE(h.lidar_data->Open(udp).ok());
    udp.port = 8308;
    ASSERT_TRUE(h.lidar_position->Open(udp).ok());
    ASSERT_TRUE(h.imu->Open({"/dev/ttyUSB0", 115200, true}).ok());
    ASSERT_TRUE(h.motors->Open({"can0", false}).ok());

    std::vector<std::uint8_t> buffer(1500);
    hal::DatagramInfo info;
    Clock(*replay).AdvanceTo(Ms(4));
    EXPECT_EQ(h.lidar_data->Receive(buffer, 0ms, &info), hal::IoStatus::kTimeout)
        << "nothing before its time";

    Clock(*replay).AdvanceTo(Ms(10));
    ASSERT_EQ(h.lidar_data->Receive(buffer, 0ms, &info), hal::IoStatus::kOk)
        << replay->report().lidar.detail;
    EXPECT_EQ(info.size, 1206u);
    EXPECT_EQ(info.receive_time, Ms(5));
    EXPECT_EQ(buffer[0], 0xAB);
    ASSERT_EQ(h.lidar_position->Receive(buffer, 0ms, &info), hal::IoStatus::kOk);
    EXPECT_EQ(info.size, 512u);
    EXPECT_EQ(h.imu->Read(buffer, 0ms).status, hal::IoStatus::kTimeout);

    Clock(*replay).AdvanceTo(Ms(20));
    const hal::SerialRead read = h.imu->Read(buffer, 0ms);
    ASSERT_EQ(read.status, hal::IoStatus::kOk);
    EXPECT_EQ(read.bytes, 3u) << "the rover's own recorded command is not played back";
    EXPECT_EQ(read.time, Ms(12));
    hal::CanEvent event;
    ASSERT_EQ(h.motors->Receive(&event, 0ms), hal::IoStatus::kOk);
    EXPECT_EQ(event.frame.id, 0x21u);
    EXPECT_EQ(event.frame.time, Ms(15));
    EXPECT_EQ(h.motors->Receive(&event, 0ms), hal::IoStatus::kTimeout)
        << "the recorded sent frame is the rover's output, not input";

    // What the rover sends is taken and counted.
    hal::CanFrame command;
    command.id = 0x2D;
    EXPECT_EQ(h.motors->Send(command), hal::IoStatus::kOk);
    const std::array<std::uint8_t, 2> bytes = {0xC4, 0xC1};
    EXPECT_EQ(h.imu->Write(bytes), hal::IoStatus::kOk);
    Clock(*replay).AdvanceTo(Ms(30));
    EXPECT_EQ(replay->counters().rover_can_frames, 1u);
    EXPECT_EQ(replay->counters().rover_imu_bytes, 2u);
    EXPECT_EQ(replay->counters().recorded_sent, 2u);
    EXPECT_EQ(replay->counters().lidar_packets, 2u);
    EXPECT_EQ(replay->counters().undelivered, 0u);
}

TEST_F(ReplayHalTest, CameraFramesComeOutWhenTheSimCameraWouldHaveReadThemOut) {
    const fs::path folder = FreshFolder("camera");
    Record(folder);
    auto replay = OpenReplay(folder);
    ASSERT_TRUE(replay);
    ASSERT_EQ(replay->camera_names(), std::vector<std::string>{"front"});
    hal::Hal& h = replay->hal();
    ASSERT_EQ(h.cameras.size(), 1u);
    hal::CameraConfig cc;
    cc.frame_rate_hz = 15.0;
    ASSERT_TRUE(h.cameras[0]->Configure(cc).ok());
    ASSERT_TRUE(h.cameras[0]->Start().ok());

    hal::CameraFrame frame;
    Clock(*replay).AdvanceTo(Ms(60));
    EXPECT_EQ(h.cameras[0]->Grab(&frame, 0ms), hal::IoStatus::kTimeout)
        << "frame 0 is read out until 66.7 ms";
    Clock(*replay).AdvanceTo(FrameTime(1));
    ASSERT_EQ(h.cameras[0]->Grab(&frame, 0ms), hal::IoStatus::kOk);
    EXPECT_EQ(frame.sequence, 0u);
    EXPECT_EQ(frame.time, FrameTime(0));
    EXPECT_EQ(frame.pixels, std::vector<std::uint8_t>(8, 10));
    EXPECT_EQ(h.cameras[0]->Grab(&frame, 0ms), hal::IoStatus::kTimeout) << "each frame once";

    // A late grab gets the newest frame; the one passed over counts as dropped.
    Clock(*replay).AdvanceTo(Ms(250));
    ASSERT_EQ(h.cameras[0]->Grab(&frame, 0ms), hal::IoStatus::kOk);
    EXPECT_EQ(frame.sequence, 2u);
    EXPECT_EQ(frame.pixels, std::vector<std::uint8_t>(8, 12));
    EXPECT_EQ(h.cameras[0]->Counters().dropped, 1u);
    EXPECT_EQ(replay->counters().camera_frames, 3u);
}

TEST_F(ReplayHalTest, AFolderWithoutAManifestDoesNotOpen) {
    const fs::path folder = FreshFolder("empty");
    fs::create_directories(folder);
    hal::Status s;
    EXPECT_EQ(ReplayHal::Open(folder.string(), {}, &s), nullptr);
    EXPECT_FALSE(s.ok());
    EXPECT_NE(s.message().find("recording"), std::string::npos) << s.message();
}

}  // namespace
}  // namespace forager::mission
