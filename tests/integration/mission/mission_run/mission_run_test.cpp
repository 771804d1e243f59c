// A whole mission as `forager run` flies it on the simulator: start-up,
// exploration along the replanned coverage path, return home, report. The
// tiny world (16 m x 16 m) keeps it inside the test budget; cameras are off,
// so this checks mapping, planning, driving and the mission logic, not
// detection (the perception tests and the demo cover that).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

#include "tests/integration/mission/forager_process.hpp"

namespace {

using Result = forager::testing::ForagerResult;
using forager::testing::RunForager;
using forager::testing::ReadWholeFile;

// The number after "key": in the report (flat keys only).
double Number(const std::string& json, const std::string& key) {
    const std::regex re("\"" + key + "\": (-?[0-9.eE+-]+)");
    std::smatch m;
    if (!std::regex_search(json, m, re)) return std::nan("");
    return std::stod(m[1]);
}

std::string Text(const std::string& json, const std::string& key) {
    const std::regex re("\"" + key + "\": \"([^\"]*)\"");
    std::smatch m;
    if (!std::regex_search(json, m, re)) return "";
    return m[1];
}

TEST(MissionRun, TinyWorldIsCoveredAndTheRoverComesHome) {
    const auto dir = std::filesystem::temp_directory_path() / "forager-mission-tiny";
    std::filesystem::remove_all(dir);
    const Result r = RunForager(std::string("run --config ") + FORAGER_SOURCE_DIR +
                                "/config/rover.yaml --hal sim --world tiny --no-cameras "
                                "--quiet --out " + dir.string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const std::string report = ReadWholeFile(dir / "report.json");
    ASSERT_FALSE(report.empty()) << r.output;

    EXPECT_EQ(Text(report, "final_state"), "done") << report;
    EXPECT_EQ(Text(report, "return_reason"), "area covered");
    EXPECT_LT(Number(report, "home_distance_m"), 1.0) << "the rover ends within 1 m of its start";
    EXPECT_GE(Number(report, "coverage_pct"), 75.0) << "the footprint passed over the field";
    EXPECT_LT(Number(report, "ate_mean_m"), 0.6) << "SPC-SLAM kept the pose";
    EXPECT_EQ(Number(report, "deadline_misses"), 0.0);
    EXPECT_EQ(Number(report, "samples_placed"), 1.0);
    EXPECT_LT(Number(report, "mission_s"), 600.0);

    for (const char* file : {"report.html", "map.png", "drivability.pgm", "drivability.yaml",
                             "path.geojson", "trajectory_estimate.tum", "trajectory_truth.tum",
                             "posegraph.g2o", "detections.csv", "timing.txt"}) {
        EXPECT_TRUE(std::filesystem::exists(dir / file)) << file;
    }
    EXPECT_NE(ReadWholeFile(dir / "report.html").find("Mission events"), std::string::npos);
    EXPECT_EQ(ReadWholeFile(dir / "drivability.pgm").rfind("P5", 0), 0u);
}

}  // namespace
