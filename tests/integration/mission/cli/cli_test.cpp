// The `forager` executable as a user meets it: help, usage errors, a bad
// configuration refused before any device is touched, and a sim run that
// prints its timing table and writes its run folder.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "tests/integration/mission/forager_process.hpp"

namespace {

using Result = forager::testing::ForagerResult;
using forager::testing::RunForager;

std::filesystem::path TempDir(const std::string& name) {
    return forager::testing::FreshTempDir("cli", name);
}

const std::string kConfig = std::string("--config ") + FORAGER_SOURCE_DIR + "/config/rover.yaml";

TEST(ForagerCli, HelpListsTheSubcommands) {
    const Result r = RunForager("--help");
    EXPECT_EQ(r.exit_code, 0);
    EXPECT_NE(r.output.find("run"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("config"), std::string::npos) << r.output;
    EXPECT_EQ(RunForager("run --help").exit_code, 0);
}

TEST(ForagerCli, BadArgumentsGiveUsageAndExitCode2) {
    Result r = RunForager("");
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_NE(r.output.find("usage:"), std::string::npos);
    r = RunForager("fly-to-the-moon");
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_NE(r.output.find("unknown command"), std::string::npos);
    r = RunForager("run --speed 3");
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_NE(r.output.find("unknown option '--speed'"), std::string::npos) << r.output;
    r = RunForager("run --duration-s soon");
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_NE(r.output.find("not a number"), std::string::npos) << r.output;
}

TEST(ForagerCli, ConfigurationErrorNamesFileLineAndKeyAndTouchesNoDevice) {
    const auto dir = TempDir("badconfig");
    const auto path = dir / "rover.yaml";
    {
        std::ifstream in(std::string(FORAGER_SOURCE_DIR) + "/config/rover.yaml");
        std::ofstream out(path);
        out << in.rdbuf() << "\nmotors:\n  wheel_radius_m: -1\n";
    }
    // Even with the linux backend selected, nothing is opened: the error
    // comes first, and the run folder is never created.
    const auto run_dir = dir / "run";
    const Result r = RunForager("run --hal linux --config " + path.string() + " --out " + run_dir.string());
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find(path.string() + ":"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("motors"), std::string::npos) << r.output;
    EXPECT_FALSE(std::filesystem::exists(run_dir));
}

TEST(ForagerCli, UnknownKeyInConfigurationIsRefused) {
    const auto dir = TempDir("unknownkey");
    const auto path = dir / "rover.yaml";
    std::ofstream(path) << "lidar:\n  data_prot: 2368\n";
    const Result r = RunForager("config --config " + path.string());
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_NE(r.output.find(path.string() + ":2: key 'lidar.data_prot': unknown key"),
              std::string::npos)
        << r.output;
}

TEST(ForagerCli, SimRunPrintsTheTimingTableAndWritesTheRunFolder) {
    const auto dir = TempDir("simrun");
    const Result r = RunForager("run --hal sim " + kConfig + " --duration-s 5 --quiet --out " + dir.string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find("Task timing (virtual time, 5.0 s scheduled"), std::string::npos)
        << r.output;
    EXPECT_NE(r.output.find("imu_read"), std::string::npos);
    EXPECT_NE(r.output.find("lidar_packets"), std::string::npos);
    EXPECT_TRUE(std::filesystem::exists(dir / "timing.json"));
    EXPECT_TRUE(std::filesystem::exists(dir / "config.yaml"));
    std::ifstream timing(dir / "timing.json");
    const std::string json((std::istreambuf_iterator<char>(timing)), std::istreambuf_iterator<char>());
    // 5 s of the 10 ms group: 500 runs of imu_read.
    EXPECT_NE(json.find("\"name\":\"imu_read\",\"group\":\"fast\",\"period_ms\":10,\"budget_ms\":1,\"runs\":500"),
              std::string::npos)
        << json;
}

}  // namespace
