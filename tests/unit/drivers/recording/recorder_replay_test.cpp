// Recorder + ReplaySource: synthetic streams of every kind recorded, replayed
// and decoded again give identical messages at identical times; the files are
// what other tools read (pcap with Unix times, candump); a recording cut in
// the middle replays up to the cut and says so; an unclosed recording keeps
// what was flushed; budget, decimation and bad input are counted, not thrown.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "drivers/can_log/candump.hpp"
#include "drivers/recording/recorder.hpp"
#include "drivers/recording/replay_source.hpp"
#include "hal/sim/virtual_clock.hpp"
#include "tests/unit/drivers/recording/synthetic_streams.hpp"

namespace forager::drivers::recording {
namespace {

namespace fs = std::filesystem;
using recording_test::DecodedPacket;
using recording_test::ImuOut;

constexpr std::int64_t kUnixOffsetNs = 1'700'000'000'123'456'789;  // rounds to ...457'000

// What the drivers made of the streams, live or replayed.
struct Decoded {
    std::vector<DecodedPacket> lidar;
    std::vector<std::pair<MonotonicTime, std::vector<std::uint8_t>>> position;
    std::vector<ImuOut> imu;
    std::vector<std::uint8_t> imu_sent;
    std::vector<std::pair<hal::CanEvent, bool>> can;
    std::vector<std::pair<int, hal::CameraFrame>> frames;
};

// Feeds a recorder and the live decoders with the same synthetic streams:
// 20 lidar packets + 2 position packets, 10 IMU records in uneven reads plus
// a command, CAN frames of every kind plus an error frame, and camera frames
// of every pixel format.
class Session {
  public:
    explicit Session(Recorder* recorder) : recorder_(recorder) {}

    void Lidar(MonotonicTime t) {
        const auto p = recording_test::LidarPacket(&builder_);
        EXPECT_TRUE(recorder_->RecordLidar(p, velodyne::kDataPort, t));
        live.lidar.push_back(recording_test::DecodeLidar(&decoder_, p, t));
    }
    void Position(MonotonicTime t, std::uint32_t us) {
        const auto p = recording_test::PositionPacket(us);
        EXPECT_TRUE(recorder_->RecordLidar(p, velodyne::kPositionPort, t));
        live.position.push_back({t, {p.begin(), p.end()}});
    }
    void Imu(std::span<const std::uint8_t> bytes, MonotonicTime t) {
        EXPECT_TRUE(recorder_->RecordImu(bytes, t));
        recording_test::FeedImu(&parser_, bytes, t, &live.imu);
    }
    void ImuSent(std::span<const std::uint8_t> bytes, MonotonicTime t) {
        EXPECT_TRUE(recorder_->RecordImu(bytes, t, true));
        live.imu_sent.insert(live.imu_sent.end(), bytes.begin(), bytes.end());
    }
    void Can(const hal::CanFrame& f, bool sent = false) {
        EXPECT_TRUE(recorder_->RecordCan(f, sent));
        hal::CanEvent e;
        e.frame = f;
        live.can.push_back({e, sent});
    }
    void CanError(const hal::CanError& err) {
        hal::CanEvent e;
        e.kind = hal::CanEvent::Kind::kError;
        e.error = err;
        EXPECT_TRUE(recorder_->RecordCanEvent(e));
        live.can.push_back({e, false});
    }
    void Camera(int id, const hal::CameraFrame& f) {
        EXPECT_TRUE(recorder_->RecordCameraFrame(id, f));
        live.frames.push_back({id, f});
    }

    // The whole synthetic run, starting at `t0`, times on whole microseconds.
    void Run(MonotonicTime t0) {
        const std::vector<std::uint8_t> stop = {0xFA, 0x75, 0xB4};
        ImuSent(stop, t0);
        for (int i = 0; i < 20; ++i) {
            const MonotonicTime t = t0 + std::chrono::microseconds(553 * i + 100);
            Lidar(t);
            if (i % 10 == 5) Position(t + std::chrono::microseconds(1), 1000u * i);
        }
        // IMU: TV-M1, then C2 records in reads of 13 bytes, like a USB serial port.
        std::vector<std::uint8_t> stream = recording_test::TvM1();
        for (std::uint32_t k = 1; k < 10; ++k) {
            const auto r =
                recording_test::Gx3C2(0.01f * static_cast<float>(k), -0.02f, -1.0f,
                                      0.001f * static_cast<float>(k), 0.0f, -0.5f, 62500 + 625 * k);
            stream.insert(stream.end(), r.begin(), r.end());
        }
        for (std::size_t off = 0, k = 0; off < stream.size(); off += 13, ++k) {
            const std::size_t n = std::min<std::size_t>(13, stream.size() - off);
            Imu(std::span<const std::uint8_t>(stream).subspan(off, n),
                t0 + std::chrono::microseconds(1000 * k + 7));
        }
        // CAN: standard, extended, remote, empty, sent command, error frame.
        using recording_test::Frame;
        Can(Frame(0x02D, false, {0, 0, 0, 0x40, 0, 0, 0, 0}, t0 + std::chrono::microseconds(50)));
        Can(Frame(0x1ABCDEF0 & 0x1FFFFFFF, true, {1, 2, 3}, t0 + std::chrono::microseconds(2050)));
        hal::CanFrame rtr = Frame(0x069, false, {}, t0 + std::chrono::microseconds(3050), true);
        rtr.length = 8;
        Can(rtr);
        Can(Frame(0x7FF, false, {}, t0 + std::chrono::microseconds(4050)));
        Can(Frame(0x00D, false, {0x00, 0x00, 0x80, 0x3F, 0, 0, 0, 0},
                  t0 + std::chrono::microseconds(5050)),
            true);
        hal::CanError err;
        err.classes = hal::kCanErrController | hal::kCanErrCounters;
        err.detail = {0, 0x04, 0, 0, 0, 0, 97, 12};
        err.tx_error_count = 97;
        err.rx_error_count = 12;
        err.time = t0 + std::chrono::microseconds(6050);
        CanError(err);
        // Cameras: each format once or twice, one with padded rows.
        const MonotonicTime tc = t0 + std::chrono::microseconds(1500);
        Camera(0, recording_test::MakeFrame(hal::PixelFormat::kBayerRG8, 64, 48, 0, tc, 1));
        Camera(1, recording_test::MakeFrame(hal::PixelFormat::kMono8, 32, 24, 0, tc, 2, 8));
        Camera(2, recording_test::MakeFrame(hal::PixelFormat::kYuv422, 32, 24, 5,
                                            tc + std::chrono::microseconds(10), 3));
        Camera(0, recording_test::MakeFrame(hal::PixelFormat::kBayerRG8, 64, 48, 1,
                                            tc + std::chrono::microseconds(66'667), 4));
        Camera(1, recording_test::MakeFrame(hal::PixelFormat::kRgb8, 16, 8, 1,
                                            tc + std::chrono::microseconds(66'668), 5));
        Camera(2, recording_test::MakeFrame(hal::PixelFormat::kBgr8, 16, 8, 6,
                                            tc + std::chrono::microseconds(66'669), 6, 3));
    }

    Decoded live;

  private:
    Recorder* recorder_;
    velodyne::PacketBuilder builder_;
    velodyne::PacketDecoder decoder_;
    microstrain::Parser parser_ = recording_test::MakeImuParser();
};

RecorderConfig ConfigFor(const fs::path& folder) {
    RecorderConfig c;
    c.folder = folder.string();
    c.unix_offset_ns = kUnixOffsetNs;
    c.camera_names = {"front", "left", "right"};
    return c;
}

// Replays `folder` through fresh decoders; events in the order they come.
Decoded Replay(const fs::path& folder, ReplayReport* report = nullptr,
               std::vector<ReplayEvent>* order = nullptr) {
    ReplaySource source;
    const hal::Status s = source.Open(folder.string());
    EXPECT_TRUE(s.ok()) << s.message();
    Decoded d;
    velodyne::PacketDecoder decoder;
    microstrain::Parser parser = recording_test::MakeImuParser();
    ReplayEvent e;
    while (source.Next(&e)) {
        if (order != nullptr) order->push_back(e);
        switch (e.kind) {
            case ReplayKind::kLidar:
                if (e.port == velodyne::kDataPort) {
                    d.lidar.push_back(recording_test::DecodeLidar(&decoder, e.bytes, e.time));
                } else {
                    d.position.push_back({e.time, {e.bytes.begin(), e.bytes.end()}});
                }
                break;
            case ReplayKind::kImu:
                if (e.sent) {
                    d.imu_sent.insert(d.imu_sent.end(), e.bytes.begin(), e.bytes.end());
                } else {
                    recording_test::FeedImu(&parser, e.bytes, e.time, &d.imu);
                }
                break;
            case ReplayKind::kCan:
                d.can.push_back({e.can, e.sent});
                break;
            case ReplayKind::kCamera:
                d.frames.push_back({e.camera_id, *e.camera_frame});
                break;
        }
    }
    if (report != nullptr) *report = source.report();
    return d;
}

bool SameCan(const hal::CanEvent& a, const hal::CanEvent& b) {
    if (a.kind != b.kind) return false;
    if (a.kind == hal::CanEvent::Kind::kFrame)
        return a.frame == b.frame && a.frame.time == b.frame.time;
    return a.error.classes == b.error.classes && a.error.detail == b.error.detail &&
           a.error.tx_error_count == b.error.tx_error_count &&
           a.error.rx_error_count == b.error.rx_error_count && a.error.time == b.error.time;
}

// Frames of one camera in recorded order (the replay interleaves cameras by time).
std::vector<hal::CameraFrame> FramesOf(const Decoded& d, int id) {
    std::vector<hal::CameraFrame> out;
    for (const auto& [camera, f] : d.frames) {
        if (camera == id) out.push_back(f);
    }
    return out;
}

void ExpectSameMessages(const Decoded& live, const Decoded& replayed) {
    ASSERT_EQ(replayed.lidar.size(), live.lidar.size());
    for (std::size_t i = 0; i < live.lidar.size(); ++i) {
        EXPECT_FALSE(live.lidar[i].points.empty());
        EXPECT_TRUE(recording_test::SamePoints(live.lidar[i], replayed.lidar[i])) << "packet " << i;
    }
    EXPECT_EQ(replayed.position, live.position);
    ASSERT_EQ(replayed.imu.size(), live.imu.size());
    EXPECT_EQ(live.imu.size(), 10u);
    for (std::size_t i = 0; i < live.imu.size(); ++i) EXPECT_EQ(replayed.imu[i], live.imu[i]) << i;
    EXPECT_EQ(replayed.imu_sent, live.imu_sent);
    ASSERT_EQ(replayed.can.size(), live.can.size());
    for (std::size_t i = 0; i < live.can.size(); ++i) {
        EXPECT_TRUE(SameCan(replayed.can[i].first, live.can[i].first)) << "CAN event " << i;
        EXPECT_EQ(replayed.can[i].second, live.can[i].second) << "CAN direction " << i;
    }
    ASSERT_EQ(replayed.frames.size(), live.frames.size());
    for (int id = 0; id < 3; ++id) {
        const auto a = FramesOf(live, id);
        const auto b = FramesOf(replayed, id);
        ASSERT_EQ(a.size(), b.size());
        for (std::size_t i = 0; i < a.size(); ++i) {
            EXPECT_TRUE(recording_test::SameFrame(a[i], b[i])) << "camera " << id << " frame " << i;
        }
    }
}

TEST(RecorderReplay, ReplayGivesTheSameDecodedMessagesAtTheSameTimes) {
    // Given a recording of every stream kind
    const fs::path folder = recording_test::ScratchFolder();
    Recorder recorder;
    ASSERT_TRUE(recorder.Open(ConfigFor(folder)).ok());
    Session session(&recorder);
    session.Run(TimeFromSeconds(1000.0));
    EXPECT_EQ(recorder.state(), RecorderState::kRecording);
    ASSERT_TRUE(recorder.Close().ok());
    EXPECT_EQ(recorder.lidar_counters().records, 22u);
    EXPECT_EQ(recorder.can_counters().records, 6u);
    EXPECT_EQ(recorder.camera_counters().records, 6u);
    EXPECT_EQ(recorder.lidar_counters().errors + recorder.imu_counters().errors +
                  recorder.can_counters().errors + recorder.camera_counters().errors,
              0u);
    // When it is replayed through fresh decoders
    ReplayReport report;
    std::vector<ReplayEvent> order;
    const Decoded replayed = Replay(folder, &report, &order);
    // Then every decoded message is the same, with the same time
    ExpectSameMessages(session.live, replayed);
    EXPECT_TRUE(report.complete);
    EXPECT_FALSE(report.Damaged());
    EXPECT_EQ(report.lidar.events, 22u);
    EXPECT_EQ(report.camera.events, 6u);
    EXPECT_EQ(report.out_of_order, 0u);
    // and the events come in time order across streams
    for (std::size_t i = 1; i < order.size(); ++i) EXPECT_LE(order[i - 1].time, order[i].time);
}

TEST(RecorderReplay, FilesAreReadableByTheFormatsOwnReaders) {
    const fs::path folder = recording_test::ScratchFolder();
    Recorder recorder;
    ASSERT_TRUE(recorder.Open(ConfigFor(folder)).ok());
    Session session(&recorder);
    session.Run(TimeFromSeconds(1000.0));
    ASSERT_TRUE(recorder.Close().ok());
    // pcap: Unix times = monotonic + the offset rounded to the microsecond
    velodyne::PcapReader pcap;
    ASSERT_TRUE(pcap.Open((folder / kLidarFile).string()).ok());
    velodyne::UdpRecord r;
    ASSERT_EQ(pcap.Next(&r), velodyne::ReadStatus::kRecord);
    EXPECT_EQ(r.time_ns, 1000'000'100'000 + 1'700'000'000'123'457'000);
    EXPECT_EQ(r.destination_port, velodyne::kDataPort);
    EXPECT_EQ(r.payload.size(), velodyne::kDataPacketBytes);
    // candump: can-utils lines with Unix times, R / T for received / sent
    std::ifstream log(folder / kCanFile);
    std::string first;
    std::getline(log, first);
    EXPECT_EQ(first, "(1700001000.123507) can0 02D#0000004000000000 R");
    log.seekg(0);
    can_log::CandumpReader reader(log);
    can_log::CandumpRecord rec;
    int frames = 0;
    while (reader.Next(&rec)) ++frames;
    EXPECT_EQ(frames, 6);
    EXPECT_EQ(reader.counters().malformed, 0u);
    EXPECT_EQ(reader.counters().error_frames, 1u);
    // camera: PNGs an image viewer opens, and the index
    std::ifstream index(folder / kCameraIndexFile);
    std::string header;
    std::string line;
    std::getline(index, header);
    std::getline(index, line);
    EXPECT_EQ(header, kCameraIndexHeader);
    EXPECT_EQ(line, "cam0/00000000.png,0,0,1000001500000,BayerRG8,0.001,0");
    EXPECT_TRUE(fs::exists(folder / "camera" / "cam1" / "00000001.png"));
    // manifest
    std::ifstream manifest(folder / kManifestFile);
    const std::string text((std::istreambuf_iterator<char>(manifest)), {});
    EXPECT_NE(text.find("unix_offset_ns = 1700000000123457000"), std::string::npos);
    EXPECT_NE(text.find("complete = true"), std::string::npos);
    EXPECT_NE(text.find("camera.2.name = right"), std::string::npos);
}

TEST(RecorderReplay, TimesOffTheMicrosecondGridAreTruncatedOnlyInPcapAndCandump) {
    const fs::path folder = recording_test::ScratchFolder();
    Recorder recorder;
    ASSERT_TRUE(recorder.Open(ConfigFor(folder)).ok());
    const MonotonicTime t = TimeFromNanoseconds(5'000'000'123'999);
    velodyne::PacketBuilder builder;
    ASSERT_TRUE(recorder.RecordLidar(recording_test::LidarPacket(&builder), 2368, t));
    ASSERT_TRUE(recorder.RecordImu(recording_test::TvM1(), t));
    ASSERT_TRUE(recorder.RecordCan(recording_test::Frame(0x10, false, {1}, t)));
    ASSERT_TRUE(recorder.RecordCameraFrame(
        0, recording_test::MakeFrame(hal::PixelFormat::kMono8, 4, 4, 0, t, 1)));
    ASSERT_TRUE(recorder.Close().ok());
    ReplaySource source;
    ASSERT_TRUE(source.Open(folder.string()).ok());
    ReplayEvent e;
    const MonotonicTime truncated = TimeFromNanoseconds(5'000'000'123'000);
    int n = 0;
    while (source.Next(&e)) {
        ++n;
        const bool microseconds = e.kind == ReplayKind::kLidar || e.kind == ReplayKind::kCan;
        EXPECT_EQ(e.time, microseconds ? truncated : t) << ToString(e.kind);
    }
    EXPECT_EQ(n, 4);
}

TEST(RecorderReplay, ReplayOnAVirtualClockDeliversEachEventAtItsTime) {
    const fs::path folder = recording_test::ScratchFolder();
    {
        Recorder recorder;
        ASSERT_TRUE(recorder.Open(ConfigFor(folder)).ok());
        Session session(&recorder);
        session.Run(TimeFromSeconds(1000.0));
    }  // the destructor closes
    ReplaySource source;
    ASSERT_TRUE(source.Open(folder.string()).ok());
    hal::VirtualClock clock(TimeFromSeconds(999.0));
    MonotonicTime last{};
    const std::uint64_t n = ReplayOnClock(source, clock, [&](const ReplayEvent& e) {
        EXPECT_EQ(clock.Now(), e.time);
        last = e.time;
    });
    EXPECT_EQ(n, 22u + 24u + 1u + 6u + 6u);  // lidar, IMU reads + command, CAN, camera
    EXPECT_EQ(clock.Now(), last);
    EXPECT_GT(n, 0u);
}

TEST(RecorderReplay, NextUntilHandsOutOnlyWhatIsDue) {
    const fs::path folder = recording_test::ScratchFolder();
    {
        Recorder recorder;
        ASSERT_TRUE(recorder.Open(ConfigFor(folder)).ok());
        Session session(&recorder);
        session.Run(TimeFromSeconds(1000.0));
    }
    ReplaySource source;
    ASSERT_TRUE(source.Open(folder.string()).ok());
    ReplayEvent e;
    const MonotonicTime until = TimeFromSeconds(1000.0) + std::chrono::microseconds(2000);
    int due = 0;
    while (source.NextUntil(until, &e)) {
        EXPECT_LE(e.time, until);
        ++due;
    }
    EXPECT_GT(due, 3);
    ASSERT_TRUE(source.PeekTime().has_value());
    EXPECT_GT(*source.PeekTime(), until);
}

// Cuts `path` to `fraction` of its size.
void Cut(const fs::path& path, double fraction) {
    const auto size = fs::file_size(path);
    fs::resize_file(path, static_cast<std::uintmax_t>(static_cast<double>(size) * fraction));
}

TEST(RecorderReplay, ARecordingCutInTheMiddleReplaysUpToTheCutAndSaysSo) {
    // Given a recording whose files were each cut in the middle of a record
    const fs::path folder = recording_test::ScratchFolder();
    Recorder recorder;
    ASSERT_TRUE(recorder.Open(ConfigFor(folder)).ok());
    Session session(&recorder);
    session.Run(TimeFromSeconds(1000.0));
    ASSERT_TRUE(recorder.Close().ok());
    Cut(folder / kLidarFile, 0.5);
    Cut(folder / kImuFile, 0.5);
    Cut(folder / kCanFile, 0.5);
    Cut(folder / kCameraIndexFile, 0.6);
    // When it is replayed
    ReplayReport report;
    const Decoded replayed = Replay(folder, &report);
    // Then each stream plays a non-empty prefix of what was recorded
    const Decoded& live = session.live;
    ASSERT_GT(replayed.lidar.size(), 0u);
    ASSERT_LT(replayed.lidar.size(), live.lidar.size());
    for (std::size_t i = 0; i < replayed.lidar.size(); ++i) {
        EXPECT_TRUE(recording_test::SamePoints(live.lidar[i], replayed.lidar[i]));
    }
    ASSERT_GT(replayed.imu.size(), 0u);
    ASSERT_LT(replayed.imu.size(), live.imu.size());
    for (std::size_t i = 0; i < replayed.imu.size(); ++i) EXPECT_EQ(replayed.imu[i], live.imu[i]);
    ASSERT_GT(replayed.can.size(), 0u);
    ASSERT_LT(replayed.can.size(), live.can.size());
    for (std::size_t i = 0; i < replayed.can.size(); ++i) {
        EXPECT_TRUE(SameCan(replayed.can[i].first, live.can[i].first));
    }
    ASSERT_GT(replayed.frames.size(), 0u);
    ASSERT_LT(replayed.frames.size(), live.frames.size());
    // and the report names every cut
    EXPECT_TRUE(report.Damaged());
    EXPECT_TRUE(report.lidar.truncated) << report.lidar.detail;
    EXPECT_TRUE(report.imu.truncated) << report.imu.detail;
    EXPECT_TRUE(report.can.truncated) << report.can.detail;
    EXPECT_TRUE(report.camera.truncated) << report.camera.detail;
    EXPECT_FALSE(report.lidar.detail.empty());
}

TEST(RecorderReplay, AnUnclosedRecordingKeepsWhatWasFlushed) {
    // Given a recorder that flushed and then "crashed" (its files copied while open)
    const fs::path folder = recording_test::ScratchFolder();
    const fs::path copy = recording_test::ScratchFolder("-copy");
    Recorder recorder;
    ASSERT_TRUE(recorder.Open(ConfigFor(folder)).ok());
    Session session(&recorder);
    session.Run(TimeFromSeconds(1000.0));
    recorder.Flush();
    fs::copy(folder, copy, fs::copy_options::recursive | fs::copy_options::overwrite_existing);
    // When the copy is replayed
    ReplayReport report;
    const Decoded replayed = Replay(copy, &report);
    // Then the flushed streams are all there, and the manifest says the run did not close
    EXPECT_FALSE(report.complete);
    EXPECT_EQ(replayed.imu, session.live.imu);
    EXPECT_EQ(replayed.can.size(), session.live.can.size());
    EXPECT_EQ(replayed.frames.size(), session.live.frames.size());
    // (pcap is flushed by libpcap's stdio buffer: whole records, a few may be missing)
    EXPECT_LE(replayed.lidar.size(), session.live.lidar.size());
    for (std::size_t i = 0; i < replayed.lidar.size(); ++i) {
        EXPECT_TRUE(recording_test::SamePoints(session.live.lidar[i], replayed.lidar[i]));
    }
    ASSERT_TRUE(recorder.Close().ok());
}

TEST(RecorderReplay, PeriodicFlushUsesRecordTime) {
    const fs::path folder = recording_test::ScratchFolder();
    RecorderConfig config = ConfigFor(folder);
    config.flush_period_s = 0.5;
    config.stream_buffer_bytes = 1 << 20;  // nothing would reach the file without a flush
    Recorder recorder;
    ASSERT_TRUE(recorder.Open(config).ok());
    const std::vector<std::uint8_t> tv = recording_test::TvM1();
    ASSERT_TRUE(recorder.RecordImu(tv, TimeFromSeconds(1.0)));
    ASSERT_TRUE(recorder.RecordImu(tv, TimeFromSeconds(1.2)));
    EXPECT_EQ(fs::file_size(folder / kImuFile), 32u);  // still buffered
    ASSERT_TRUE(recorder.RecordImu(tv, TimeFromSeconds(1.6)));
    EXPECT_EQ(fs::file_size(folder / kImuFile), 32u + 3 * (16 + 31));
    ASSERT_TRUE(recorder.Close().ok());
}

TEST(RecorderReplay, ByteBudgetStopsStreamsWithoutThrowing) {
    const fs::path folder = recording_test::ScratchFolder();
    RecorderConfig config = ConfigFor(folder);
    config.max_bytes = 20'000;
    Recorder recorder;
    ASSERT_TRUE(recorder.Open(config).ok());
    velodyne::PacketBuilder builder;
    int written = 0;
    for (int i = 0; i < 40; ++i) {
        if (recorder.RecordLidar(recording_test::LidarPacket(&builder), 2368,
                                 TimeFromSeconds(1.0 + 0.001 * i))) {
            ++written;
        }
    }
    EXPECT_GT(written, 5);
    EXPECT_LT(written, 40);
    EXPECT_EQ(recorder.lidar_state(), StreamState::kFull);
    EXPECT_EQ(recorder.state(), RecorderState::kDegraded);
    EXPECT_EQ(recorder.lidar_counters().dropped, static_cast<std::uint64_t>(40 - written));
    EXPECT_LE(recorder.total_bytes(), 20'000u);
    ASSERT_TRUE(recorder.Close().ok());
    ReplayReport report;
    EXPECT_EQ(Replay(folder, &report).lidar.size(), static_cast<std::size_t>(written));
    EXPECT_FALSE(report.Damaged());
}

TEST(RecorderReplay, DecimatedCamerasTakeTurns) {
    // Given three cameras grabbing in lockstep, one frame in 15 of each kept,
    const fs::path folder = recording_test::ScratchFolder();
    RecorderConfig config = ConfigFor(folder);
    config.camera_decimation = 15;
    Recorder recorder;
    ASSERT_TRUE(recorder.Open(config).ok());
    int written = 0;
    for (std::uint64_t i = 0; i < 30; ++i) {
        int written_now = 0;
        for (int camera = 0; camera < 3; ++camera) {
            if (recorder.RecordCameraFrame(
                    camera, recording_test::MakeFrame(
                                hal::PixelFormat::kBayerRG8, 8, 8, i,
                                TimeFromSeconds(1.0 + 0.066 * static_cast<double>(i)),
                                static_cast<std::uint32_t>(i)))) {
                ++written_now;
            }
        }
        // then no two of them encode a PNG in the same period,
        EXPECT_LE(written_now, 1) << "frame " << i;
        written += written_now;
    }
    // and each still keeps one frame in 15.
    EXPECT_EQ(written, 6);
    ASSERT_TRUE(recorder.Close().ok());
    EXPECT_EQ(Replay(folder).frames.size(), 6u);
}

TEST(RecorderReplay, CameraDecimationAndBadInputAreCounted) {
    const fs::path folder = recording_test::ScratchFolder();
    RecorderConfig config = ConfigFor(folder);
    config.camera_decimation = 3;
    Recorder recorder;
    ASSERT_TRUE(recorder.Open(config).ok());
    int written = 0;
    for (std::uint64_t i = 0; i < 9; ++i) {
        if (recorder.RecordCameraFrame(
                0, recording_test::MakeFrame(hal::PixelFormat::kBayerRG8, 8, 8, i,
                                             TimeFromSeconds(1.0 + 0.066 * static_cast<double>(i)),
                                             static_cast<std::uint32_t>(i)))) {
            ++written;
        }
    }
    EXPECT_EQ(written, 3);
    EXPECT_EQ(recorder.camera_counters().decimated, 6u);
    // hostile input: short buffer, bad id, oversize payload, bad CAN frame
    hal::CameraFrame bad = recording_test::MakeFrame(hal::PixelFormat::kMono8, 8, 8, 0, {}, 1);
    bad.pixels.resize(3);
    EXPECT_FALSE(recorder.RecordCameraFrame(0, bad));
    EXPECT_FALSE(recorder.RecordCameraFrame(
        99, recording_test::MakeFrame(hal::PixelFormat::kMono8, 8, 8, 0, {}, 1)));
    EXPECT_FALSE(recorder.RecordLidar(std::vector<std::uint8_t>(70'000), 2368, {}));
    EXPECT_FALSE(recorder.RecordImu({}, {}));
    hal::CanFrame too_long;
    too_long.length = 9;
    EXPECT_FALSE(recorder.RecordCan(too_long));
    hal::CanFrame bad_id;
    bad_id.id = 0x800;
    EXPECT_FALSE(recorder.RecordCan(bad_id));
    EXPECT_EQ(recorder.camera_counters().dropped, 2u);
    EXPECT_EQ(recorder.can_counters().dropped, 2u);
    // bad input does not stop a stream
    EXPECT_EQ(recorder.state(), RecorderState::kRecording);
    ASSERT_TRUE(recorder.Close().ok());
    EXPECT_EQ(Replay(folder).frames.size(), 3u);
}

TEST(RecorderReplay, AWriteFailureStopsOnlyThatStream) {
    // Given a camera folder that cannot be created (a file is in its way)
    const fs::path folder = recording_test::ScratchFolder();
    Recorder recorder;
    ASSERT_TRUE(recorder.Open(ConfigFor(folder)).ok());
    std::ofstream(folder / "camera" / "cam0") << "in the way";
    // When frames and IMU bytes are recorded
    EXPECT_FALSE(recorder.RecordCameraFrame(
        0, recording_test::MakeFrame(hal::PixelFormat::kMono8, 8, 8, 0, {}, 1)));
    EXPECT_FALSE(recorder.RecordCameraFrame(
        0, recording_test::MakeFrame(hal::PixelFormat::kMono8, 8, 8, 1, {}, 1)));
    EXPECT_TRUE(recorder.RecordImu(recording_test::TvM1(), TimeFromSeconds(1.0)));
    // Then the camera stream failed, with its reason, and the rest records on
    EXPECT_EQ(recorder.camera_state(), StreamState::kFailed);
    EXPECT_EQ(recorder.camera_counters().errors, 1u);
    EXPECT_EQ(recorder.camera_counters().dropped, 2u);
    EXPECT_FALSE(recorder.camera_error().empty());
    EXPECT_EQ(recorder.imu_state(), StreamState::kRecording);
    EXPECT_EQ(recorder.state(), RecorderState::kDegraded);
    const hal::Status closed = recorder.Close();
    EXPECT_FALSE(closed.ok());
    EXPECT_NE(closed.message().find("camera"), std::string::npos);
    EXPECT_EQ(Replay(folder).imu.size(), 1u);
}

TEST(RecorderReplay, OpenFailsCleanlyAndReplayNeedsAManifest) {
    Recorder recorder;
    RecorderConfig c;
    EXPECT_FALSE(recorder.Open(c).ok());  // no folder
    c.folder = "/proc/forager-cannot-create";
    EXPECT_FALSE(recorder.Open(c).ok());
    const fs::path folder = recording_test::ScratchFolder();
    c = ConfigFor(folder);
    c.can_interface = "a name with spaces";
    EXPECT_FALSE(recorder.Open(c).ok());
    EXPECT_EQ(recorder.state(), RecorderState::kClosed);
    EXPECT_FALSE(recorder.RecordImu(recording_test::TvM1(), {}));

    ReplaySource source;
    EXPECT_FALSE(source.Open(folder.string()).ok());
    std::ofstream(folder / kManifestFile)
        << "format = forager-recording\nversion = 1\nimu = imu.bin\n"
           "lidar = ../../etc/velodyne.pcap\n";
    ASSERT_TRUE(source.Open(folder.string()).ok());
    ReplayEvent e;
    EXPECT_FALSE(source.Next(&e));
    EXPECT_FALSE(source.report().imu.present);   // listed but missing
    EXPECT_TRUE(source.report().lidar.corrupt);  // unsafe path refused
}

TEST(RecorderReplay, DisabledStreamsAreNotWrittenNorReplayed) {
    const fs::path folder = recording_test::ScratchFolder();
    RecorderConfig c = ConfigFor(folder);
    c.record_lidar = false;
    c.record_cameras = false;
    Recorder recorder;
    ASSERT_TRUE(recorder.Open(c).ok());
    velodyne::PacketBuilder builder;
    EXPECT_FALSE(recorder.RecordLidar(recording_test::LidarPacket(&builder), 2368, {}));
    EXPECT_TRUE(recorder.RecordImu(recording_test::TvM1(), {}));
    EXPECT_EQ(recorder.lidar_state(), StreamState::kOff);
    EXPECT_EQ(recorder.state(), RecorderState::kRecording);
    ASSERT_TRUE(recorder.Close().ok());
    EXPECT_FALSE(fs::exists(folder / kLidarFile));
    ReplayReport report;
    const Decoded d = Replay(folder, &report);
    EXPECT_FALSE(report.lidar.present);
    EXPECT_TRUE(report.imu.present);
    EXPECT_EQ(d.imu.size(), 1u);
}

TEST(RecorderReplay, DamagedLinesAndImagesAreSkippedAndCounted) {
    // Given a recording with a garbled CAN line, a garbled index line and a lost image
    const fs::path folder = recording_test::ScratchFolder();
    Recorder recorder;
    ASSERT_TRUE(recorder.Open(ConfigFor(folder)).ok());
    Session session(&recorder);
    session.Run(TimeFromSeconds(1000.0));
    ASSERT_TRUE(recorder.Close().ok());
    {
        std::ifstream in(folder / kCanFile);
        std::string text((std::istreambuf_iterator<char>(in)), {});
        const std::size_t second = text.find('\n') + 1;
        text.insert(second, "(17000x1000.1) can0 zz#\n# a comment\n\n");
        std::ofstream(folder / kCanFile, std::ios::trunc) << text;
    }
    {
        std::ofstream index(folder / kCameraIndexFile, std::ios::app);
        index << "cam0/99999999.png,0,7,1000002000000,Mono8\n";  // fields missing
    }
    fs::remove(folder / "camera" / "cam1" / "00000001.png");
    // When it is replayed
    ReplayReport report;
    const Decoded replayed = Replay(folder, &report);
    // Then everything else plays, and the report counts what was passed over
    EXPECT_EQ(replayed.can.size(), session.live.can.size());
    EXPECT_EQ(report.can.skipped, 1u);
    EXPECT_NE(report.can.detail.find("malformed"), std::string::npos) << report.can.detail;
    EXPECT_EQ(replayed.frames.size(), session.live.frames.size() - 1);
    EXPECT_EQ(report.camera.skipped, 2u);
    EXPECT_FALSE(report.Damaged());
    EXPECT_EQ(replayed.imu, session.live.imu);
}

TEST(RecorderReplay, CameraFramesRecordedOutOfTimeOrderReplayInTimeOrder) {
    // Given three cameras whose frames reach the recorder late and interleaved
    const fs::path folder = recording_test::ScratchFolder();
    Recorder recorder;
    ASSERT_TRUE(recorder.Open(ConfigFor(folder)).ok());
    const MonotonicTime t0 = TimeFromSeconds(10.0);
    const std::vector<std::pair<int, int>> arrivals = {{0, 2}, {1, 0}, {2, 1}, {0, 0},
                                                       {1, 3}, {2, 4}, {0, 5}};
    for (const auto& [camera, slot] : arrivals) {
        ASSERT_TRUE(recorder.RecordCameraFrame(
            camera, recording_test::MakeFrame(hal::PixelFormat::kMono8, 4, 4,
                                              static_cast<std::uint64_t>(slot),
                                              t0 + std::chrono::milliseconds(10 * slot), 1)));
    }
    ASSERT_TRUE(recorder.Close().ok());
    // When replayed
    ReplayReport report;
    std::vector<ReplayEvent> order;
    const Decoded replayed = Replay(folder, &report, &order);
    // Then the frames come sorted by time
    ASSERT_EQ(order.size(), arrivals.size());
    for (std::size_t i = 1; i < order.size(); ++i) EXPECT_LE(order[i - 1].time, order[i].time);
    EXPECT_EQ(report.out_of_order, 0u);
    ASSERT_EQ(replayed.frames.size(), arrivals.size());
    EXPECT_EQ(replayed.frames.front().second.sequence, 0u);
    EXPECT_EQ(replayed.frames.front().first, 1);
}

}  // namespace
}  // namespace forager::drivers::recording
