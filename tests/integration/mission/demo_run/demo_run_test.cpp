// The `demo` world flown to the end as `make demo` flies it: the full sensor
// set (lidar, IMU, motors and three cameras at 15 fps through the real
// drivers), detection, approach and collection of every sample, return home.
// This is the one test that exercises the whole rover with perception in the
// loop; it takes minutes of wall time (the folder's timeout_s allows it).
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include "tests/integration/mission/forager_process.hpp"

namespace {

using forager::testing::ReadWholeFile;
using forager::testing::ReportNumber;
using forager::testing::ReportText;
using forager::testing::RunForager;

TEST(DemoRun, EverySampleIsFoundAndTheRoverComesHome) {
    const std::filesystem::path models =
        std::filesystem::path(FORAGER_SOURCE_DIR) / "config" / "models";
    if (!std::filesystem::exists(models / "presence.yaml")) {
        GTEST_SKIP() << "no detector models in " << models << " (forager train-detector)";
    }
    const auto dir = std::filesystem::temp_directory_path() / "forager-mission-demo";
    std::filesystem::remove_all(dir);
    const auto r = RunForager(std::string("run --config ") + FORAGER_SOURCE_DIR +
                              "/config/rover.yaml --hal sim --world demo --no-record --quiet "
                              "--out " + dir.string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const std::string report = ReadWholeFile(dir / "report.json");
    ASSERT_FALSE(report.empty()) << r.output;

    EXPECT_EQ(ReportText(report, "final_state"), "done") << report;
    EXPECT_EQ(ReportNumber(report, "samples_placed"), 3.0);
    EXPECT_EQ(ReportNumber(report, "samples_found"), ReportNumber(report, "samples_placed"))
        << "every demo sample detected, approached and collected";
    EXPECT_GE(ReportNumber(report, "coverage_pct"), 95.0) << "the cameras passed over the field";
    EXPECT_LT(ReportNumber(report, "home_distance_m"), 1.0) << "the rover ends within 1 m of its start";
    EXPECT_LT(ReportNumber(report, "ate_mean_m"), 0.6) << "SPC-SLAM kept the pose";
    // The mission's own stop at the end is the one fault allowed: no sensor
    // time-out, bus-off or motor fault on the way.
    const std::string faults = ReportText(report, "faults_ever");
    EXPECT_TRUE(faults == "none" || faults == "stop requested") << faults;
    // Deadline misses are measured in thread CPU time, which a loaded shared
    // machine inflates (one 88 ms detection frame under a parallel ctest made
    // five); they are a performance figure, so the benchmark records them
    // (bench-mission.json demo.deadline_misses) and this test only shows them.
    std::printf("demo: %.0f deadline misses, %.1f s wall\n", ReportNumber(report, "deadline_misses"),
                ReportNumber(report, "wall_s"));
}

}  // namespace
