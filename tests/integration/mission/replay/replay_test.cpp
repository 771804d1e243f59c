// `forager run` records every raw stream into the run folder and `forager
// replay` plays the recording through the same drivers and autonomy: the
// decoded messages must come out the same, and so must the estimate.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "tests/integration/mission/forager_process.hpp"

namespace {

namespace fs = std::filesystem;

using forager::testing::ForagerResult;
using forager::testing::FreshTempDir;
using forager::testing::ReadTum;
using forager::testing::ReadWholeFile;
using forager::testing::RunForager;

// The object after "key": (braces balanced; the report has no braces in strings).
std::string Section(const std::string& json, const std::string& key) {
    const std::size_t at = json.find("\"" + key + "\": {");
    if (at == std::string::npos) return "";
    const std::size_t open = json.find('{', at);
    int depth = 0;
    for (std::size_t i = open; i < json.size(); ++i) {
        if (json[i] == '{') ++depth;
        if (json[i] == '}' && --depth == 0) return json.substr(open, i - open + 1);
    }
    return "";
}

// A flat value after "key": (number, true/false, or a string's text).
std::string Value(const std::string& json, const std::string& key) {
    const std::regex re("\"" + key + "\": (\"([^\"]*)\"|[-0-9.eE+]+|true|false)");
    std::smatch m;
    if (!std::regex_search(json, m, re)) return "";
    return m[2].matched ? m[2].str() : m[1].str();
}

double Number(const std::string& json, const std::string& key) {
    const std::string v = Value(json, key);
    return v.empty() ? std::nan("") : std::stod(v);
}

std::string Config() { return std::string(FORAGER_SOURCE_DIR) + "/config/rover.yaml"; }

// Streams the rover decoded, as both runs report them.
void ExpectSameDecodedMessages(const std::string& recorded, const std::string& replayed) {
    const std::string a = Section(recorded, "streams");
    const std::string b = Section(replayed, "streams");
    ASSERT_FALSE(a.empty()) << recorded;
    ASSERT_FALSE(b.empty()) << replayed;
    for (const char* key : {"lidar_packets", "lidar_position_packets", "scans", "full_revolutions",
                            "lidar_points", "lidar_digest", "imu_bytes", "imu_samples",
                            "imu_digest", "can_frames", "odometry_messages", "odometry_digest"}) {
        EXPECT_EQ(Value(a, key), Value(b, key))
            << key << "\nrecorded: " << a << "\nreplayed: " << b;
    }
}

class ReplayTest : public ::testing::Test {
  protected:
    // One recorded run of the tiny world, shared by the tests that replay it.
    static void SetUpTestSuite() {
        // Per process: ctest runs this suite's tests in parallel processes,
        // each recording its own run.
        run_dir_ = new fs::path(
            FreshTempDir("replay", "recorded-" + std::to_string(::getpid())) / "run");
        result_ = new ForagerResult(RunForager("run --config " + Config() +
                                               " --hal sim --world tiny --no-cameras --quiet "
                                               "--duration-s 6 --out " +
                                               run_dir_->string()));
    }
    static void TearDownTestSuite() {
        std::error_code ignored;
        fs::remove_all(run_dir_->parent_path(), ignored);
        delete run_dir_;
        delete result_;
    }
    void SetUp() override { ASSERT_EQ(result_->exit_code, 0) << result_->output; }

    static fs::path* run_dir_;
    static ForagerResult* result_;
};
fs::path* ReplayTest::run_dir_ = nullptr;
ForagerResult* ReplayTest::result_ = nullptr;

TEST_F(ReplayTest, RunWritesTheRawRecordingAndReportsIt) {
    const fs::path rec = *run_dir_ / "recording";
    for (const char* file : {"recording.txt", "velodyne.pcap", "imu.bin", "can.log"}) {
        EXPECT_TRUE(fs::exists(rec / file)) << file;
    }
    EXPECT_TRUE(fs::exists(*run_dir_ / "config.yaml"));
    const std::string report = ReadWholeFile(*run_dir_ / "report.json");
    const std::string recording = Section(report, "recording");
    ASSERT_FALSE(recording.empty()) << report;
    EXPECT_EQ(Value(recording, "recorded"), "true");
    EXPECT_EQ(Value(recording, "faults"), "0");
    const std::string streams = Section(report, "streams");
    // 6 s of HDL-32E data at 10 Hz: every packet read is in the pcap.
    EXPECT_EQ(Number(Section(recording, "lidar"), "records"),
              Number(streams, "lidar_packets") + Number(streams, "lidar_position_packets"));
    EXPECT_GE(Number(streams, "full_revolutions"), 50.0);
    EXPECT_GE(Number(streams, "imu_samples"), 400.0);
    EXPECT_GT(Number(streams, "odometry_messages"), 0.0);
    EXPECT_NE(ReadWholeFile(rec / "recording.txt").find("complete = true"), std::string::npos);
}

TEST_F(ReplayTest, ReplayDecodesTheSameMessagesAndEstimatesTheSameTrajectory) {
    const fs::path out = FreshTempDir("replay", "replayed") / "run";
    const ForagerResult r =
        RunForager("replay " + run_dir_->string() + " -o " + out.string() + " --quiet");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const std::string recorded = ReadWholeFile(*run_dir_ / "report.json");
    const std::string replayed = ReadWholeFile(out / "report.json");
    ExpectSameDecodedMessages(recorded, replayed);

    const std::string replay = Section(replayed, "replay");
    EXPECT_EQ(Value(replay, "damaged"), "false") << replay;
    EXPECT_EQ(Value(replay, "undelivered"), "0") << replay;
    EXPECT_EQ(Value(replay, "localisation_scored"), "true") << replay;
    EXPECT_GT(Number(Section(replay, "rover_output"), "can_frames"), 0.0)
        << "the rover's motor commands are accepted";

    // Same bytes at the same times: the same estimate, pose for pose, up to
    // numerical noise. The noise is the time stamps' only: pcap and candump
    // keep whole microseconds, so lidar and CAN receive times come back up to
    // 1 us early (with sim times on whole microseconds the replayed file is
    // byte for byte the recorded one). Measured: 1.4e-6 m and 2e-8 in qz on one path of the
    // tiny world (5.92 m pitch); 7.3e-5 in qz on another (6.51 m pitch), where a registration
    // took the microsecond a little differently. A replay that parts from the run is off by
    // centimetres and hundredths of a radian.
    const auto a = ReadTum(*run_dir_ / "trajectory_estimate.tum");
    const auto b = ReadTum(out / "trajectory_estimate.tum");
    ASSERT_GE(a.size(), 50u);
    ASSERT_EQ(a.size(), b.size());
    double worst_m = 0.0;
    double worst_q = 0.0;
    for (std::size_t i = 0; i < a.size(); ++i) {
        EXPECT_NEAR(a[i].t_s, b[i].t_s, 1.5e-6) << "revolution " << i;
        worst_m = std::max(worst_m, std::hypot(a[i].x_m - b[i].x_m, a[i].y_m - b[i].y_m));
        worst_q = std::max(worst_q, std::abs(a[i].qz - b[i].qz));
    }
    EXPECT_LT(worst_m, 1e-4) << "replayed estimate differs from the recorded one";
    EXPECT_LT(worst_q, 2e-4) << "worst position difference " << worst_m << " m";
    // Scored against the recorded truth: the same error as the recorded run.
    EXPECT_NEAR(Number(replayed, "ate_mean_m"), Number(recorded, "ate_mean_m"), 1e-3);
    for (const char* file : {"report.html", "map.png", "drivability.pgm", "path.geojson",
                             "posegraph.g2o", "timing.txt", "config.yaml"}) {
        EXPECT_TRUE(fs::exists(out / file)) << file;
    }
    EXPECT_FALSE(fs::exists(out / "recording")) << "a replay does not record again";
}

TEST_F(ReplayTest, TruncatedPcapReplaysUpToTheDamageAndSaysSo) {
    const fs::path damaged = FreshTempDir("replay", "damaged") / "run";
    fs::create_directories(damaged);
    fs::copy(*run_dir_ / "recording", damaged / "recording", fs::copy_options::recursive);
    fs::copy_file(*run_dir_ / "config.yaml", damaged / "config.yaml");
    const fs::path pcap = damaged / "recording" / "velodyne.pcap";
    const auto size = fs::file_size(pcap);
    // Cut inside a record near the middle (records are 1248 + 16 + 42 bytes).
    fs::resize_file(pcap, size / 2 + 7);

    const fs::path out = FreshTempDir("replay", "damaged-out") / "run";
    const ForagerResult r =
        RunForager("replay " + damaged.string() + " -o " + out.string() + " --quiet");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find("lidar stream truncated"), std::string::npos) << r.output;
    const std::string report = ReadWholeFile(out / "report.json");
    const std::string replay = Section(report, "replay");
    EXPECT_EQ(Value(replay, "damaged"), "true") << replay;
    EXPECT_EQ(Value(Section(replay, "lidar"), "truncated"), "true") << replay;
    EXPECT_EQ(Value(replay, "localisation_scored"), "false") << "no truth file was copied";

    const std::string recorded = Section(ReadWholeFile(*run_dir_ / "report.json"), "streams");
    const std::string replayed = Section(report, "streams");
    const double played = Number(Section(replay, "lidar"), "events");
    EXPECT_GT(played, 0.3 * Number(recorded, "lidar_packets"));
    EXPECT_LT(played, 0.7 * Number(recorded, "lidar_packets"));
    EXPECT_EQ(Number(replayed, "lidar_packets") + Number(replayed, "lidar_position_packets"),
              played)
        << "every packet before the cut reached the rover";
    EXPECT_NE(Value(report, "faults_ever").find("lidar time-out"), std::string::npos)
        << "the rover noticed the lidar stopping";
    // The other streams play to their end.
    EXPECT_EQ(Value(recorded, "imu_samples"), Value(replayed, "imu_samples"));
}

TEST(Replay, NoRecordLeavesTheRecordingOut) {
    const fs::path out = FreshTempDir("replay", "no-record") / "run";
    const ForagerResult r = RunForager("run --config " + Config() +
                                       " --hal sim --world tiny --no-cameras --quiet --no-record "
                                       "--duration-s 1 --out " +
                                       out.string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_FALSE(fs::exists(out / "recording"));
    EXPECT_TRUE(Section(ReadWholeFile(out / "report.json"), "recording").empty());
    const ForagerResult replay = RunForager("replay " + out.string() + " --quiet");
    EXPECT_EQ(replay.exit_code, 1) << replay.output;
    EXPECT_NE(replay.output.find("no raw recording"), std::string::npos) << replay.output;
}

TEST(Replay, CameraFramesAtADecimationReplayThroughTheCameras) {
    const fs::path dir = FreshTempDir("replay", "cameras");
    const fs::path run = dir / "run";
    const ForagerResult r = RunForager("run --config " + Config() +
                                       " --hal sim --world tiny --quiet --duration-s 1 "
                                       "--set recording.camera_decimation=4 --out " +
                                       run.string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const std::string recorded = ReadWholeFile(run / "report.json");
    const std::string camera = Section(Section(recorded, "recording"), "camera");
    const double records = Number(camera, "records");
    const double decimated = Number(camera, "decimated");
    ASSERT_GT(records, 0.0) << camera;
    // One frame in four of each of the three cameras.
    EXPECT_NEAR(decimated / (records + decimated), 0.75, 0.1) << camera;
    EXPECT_TRUE(fs::exists(run / "recording" / "camera" / "index.csv"));
    EXPECT_TRUE(fs::exists(run / "recording" / "camera" / "cam0"));

    const fs::path out = dir / "replayed";
    const ForagerResult p =
        RunForager("replay " + run.string() + " -o " + out.string() + " --quiet");
    ASSERT_EQ(p.exit_code, 0) << p.output;
    const std::string replayed = ReadWholeFile(out / "report.json");
    ExpectSameDecodedMessages(recorded, replayed);
    // Every recorded frame reaches the rover through its camera, once.
    const std::string frames =
        Value(Section(Section(replayed, "replay"), "delivered"), "camera_frames");
    EXPECT_EQ(std::stod(frames), records);
    const std::regex list("\"camera_frames\": \\[([0-9]+), ([0-9]+), ([0-9]+)\\]");
    std::smatch m;
    const std::string streams = Section(replayed, "streams");
    ASSERT_TRUE(std::regex_search(streams, m, list)) << streams;
    EXPECT_EQ(std::stod(m[1]) + std::stod(m[2]) + std::stod(m[3]), records);
}

}  // namespace
