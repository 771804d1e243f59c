// A whole mission as `forager run` flies it on the simulator: start-up,
// exploration along the replanned coverage path, return home, report. The
// tiny world (16 m x 16 m) keeps it inside the test budget; cameras are off,
// so this checks mapping, planning, driving and the mission logic, not
// detection (the perception tests and the demo cover that).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <regex>
#include <string>

#include "tests/integration/mission/forager_process.hpp"

namespace {

using Result = forager::testing::ForagerResult;
using forager::testing::RunForager;
using forager::testing::ReadWholeFile;
using forager::testing::ReportNumber;
using forager::testing::ReportText;


TEST(MissionRun, TinyWorldIsCoveredAndTheRoverComesHome) {
    const auto dir = std::filesystem::temp_directory_path() / "forager-mission-tiny";
    std::filesystem::remove_all(dir);
    const Result r = RunForager(std::string("run --config ") + FORAGER_SOURCE_DIR +
                                "/config/rover.yaml --hal sim --world tiny --no-cameras "
                                "--quiet --out " + dir.string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const std::string report = ReadWholeFile(dir / "report.json");
    ASSERT_FALSE(report.empty()) << r.output;

    EXPECT_EQ(ReportText(report, "final_state"), "done") << report;
    EXPECT_EQ(ReportText(report, "return_reason"), "area covered");
    EXPECT_LT(ReportNumber(report, "home_distance_m"), 1.0) << "the rover ends within 1 m of its start";
    EXPECT_GE(ReportNumber(report, "coverage_pct"), 75.0) << "the footprint passed over the field";
    EXPECT_LT(ReportNumber(report, "ate_mean_m"), 0.6) << "SPC-SLAM kept the pose";
    EXPECT_EQ(ReportNumber(report, "samples_placed"), 1.0);
    EXPECT_LT(ReportNumber(report, "mission_s"), 600.0);
    // Deadline misses are thread CPU time against the period, which a loaded
    // shared machine inflates (CI once counted 2 here, none on an idle run);
    // they are a performance figure for bench-mission.json, so the test only
    // shows them.
    std::printf("tiny: %.0f deadline misses\n", ReportNumber(report, "deadline_misses"));

    for (const char* file : {"report.html", "map.png", "drivability.pgm", "drivability.yaml",
                             "path.geojson", "trajectory_estimate.tum", "trajectory_truth.tum",
                             "posegraph.g2o", "detections.csv", "timing.txt"}) {
        EXPECT_TRUE(std::filesystem::exists(dir / file)) << file;
    }
    EXPECT_NE(ReadWholeFile(dir / "report.html").find("Mission events"), std::string::npos);
    // The pose graph checked against the truth: none of its loop edges is wrong here.
    const std::size_t loop_edges = report.find("\"graph_loop_edges\": {\"edges\": ");
    ASSERT_NE(loop_edges, std::string::npos) << report;
    const std::string line = report.substr(loop_edges, report.find('\n', loop_edges) - loop_edges);
    EXPECT_NE(line.find("\"off_truth\": 0}"), std::string::npos) << line;
    EXPECT_EQ(ReadWholeFile(dir / "drivability.pgm").rfind("P5", 0), 0u);
}

// report.json of a mission on low_rocks (below; no cameras) with `options` added, run in its
// own folder under the temporary directory; empty, with a failure recorded, when it fails.
std::string RunLowRocks(const std::string& folder, const std::string& options) {
    const auto dir = std::filesystem::temp_directory_path() / folder;
    std::filesystem::remove_all(dir);
    const Result r = RunForager(std::string("run --config ") + FORAGER_SOURCE_DIR +
                                "/config/rover.yaml --hal sim --world " + FORAGER_SOURCE_DIR +
                                "/tests/integration/mission/mission_run/low_rocks.yaml " +
                                options + "--no-cameras --quiet --out " + dir.string());
    EXPECT_EQ(r.exit_code, 0) << r.output;
    const std::string report = ReadWholeFile(dir / "report.json");
    EXPECT_FALSE(report.empty()) << r.output;
    return report;
}

// Rocks just under the lidar's obstacle threshold stop the rover where the map
// says it can drive. Before the stall watch judged progress against the
// commanded distance, the spinning wheels pushed the map pose back and forth by
// more than the old 0.3 m anchor and the rover stood at the first rock for
// 77 s: 65 % coverage, home missed by 4.7 m.
TEST(MissionRun, RoverStoppedByARockTheMapCannotSeeBacksOffAndDrivesRoundIt) {
    const std::string report = RunLowRocks("forager-mission-low-rocks", "");
    ASSERT_FALSE(report.empty());

    EXPECT_EQ(ReportText(report, "final_state"), "done") << report;
    EXPECT_GE(ReportNumber(report, "stalls"), 1.0) << "the rover ran into a rock";
    EXPECT_GE(ReportNumber(report, "imu_holds"), 1.0) << "and the accelerometer felt it stop";
    EXPECT_GE(ReportNumber(report, "coverage_pct"), 90.0) << "and drove on round it";
    EXPECT_LT(ReportNumber(report, "home_distance_m"), 1.0);
    EXPECT_LT(ReportNumber(report, "ate_mean_m"), 0.6) << "spinning wheels did not drag the pose";
    // Before the held detector judged a lurch free by the rover's own gain and never across a
    // reversal, each back-off was taken for a second hold and lost from the odometry: 1.8 m.
    EXPECT_LT(ReportNumber(report, "ate_max_m"), 0.6) << "and backing off moved the pose back";
    EXPECT_LT(ReportNumber(report, "mission_s"), 150.0);
}

// Seed 5 stops the rover twice at one rock with the rest of its sector beyond it, where no
// detour reaches. Before the sector was planned again round the stall marks, the kept rest of
// it ran the rover into the rock after every back-off: 190 stalls there, until the time ran out.
TEST(MissionRun, ASectorNoDetourGetsPastIsPlannedAgainRoundTheRock) {
    const std::string report =
        RunLowRocks("forager-mission-low-rocks-5", "--seed 5 --duration-s 600 ");
    ASSERT_FALSE(report.empty());

    EXPECT_EQ(ReportText(report, "final_state"), "done") << report;
    EXPECT_LE(ReportNumber(report, "stalls"), 8.0) << "the rover did not keep hitting one rock";
    EXPECT_GE(ReportNumber(report, "coverage_pct"), 90.0);
    EXPECT_LT(ReportNumber(report, "home_distance_m"), 1.0);
    EXPECT_LT(ReportNumber(report, "mission_s"), 250.0);
}

// Time of the first mission event whose reason starts with `reason` (report.json's
// "events"), NaN when there is none.
double EventTime(const std::string& report, const std::string& reason) {
    const std::regex re("\"t_s\": (-?[0-9.eE+-]+), \"from\": \"[^\"]*\", \"to\": \"[^\"]*\", "
                        "\"reason\": \"" + reason);
    std::smatch m;
    if (!std::regex_search(report, m, re)) return std::nan("");
    return std::stod(m[1]);
}

// Distance the true rover drove between two times (trajectory_truth.tum).
double TrueDistance(const std::filesystem::path& tum, double from_s, double to_s) {
    double distance = 0.0;
    const forager::testing::TumPose* last = nullptr;
    const auto poses = forager::testing::ReadTum(tum);
    for (const auto& p : poses) {
        if (p.t_s < from_s || p.t_s > to_s) continue;
        if (last) distance += std::hypot(p.x_m - last->x_m, p.y_m - last->y_m);
        last = &p;
    }
    return distance;
}

// With adaptive cruise the sweeps run up to the 2 m/s limit; a return the clock forces is
// budgeted and driven near it too, not at the 1 m/s cruise speed (at which the whole
// nsrrc mission left its sweeps 400 s before the end of the 2 hours).
TEST(MissionRun, AReturnForcedByTheClockIsDrivenNearTheSpeedLimitAndArrivesInTime) {
    const auto dir = std::filesystem::temp_directory_path() / "forager-mission-budget";
    std::filesystem::remove_all(dir);
    const double budget_s = 200.0;
    const Result r = RunForager(std::string("run --config ") + FORAGER_SOURCE_DIR +
                                "/config/rover.yaml --hal sim --world demo --no-cameras "
                                "--no-record --set mission.time_budget_s=200 --quiet --out " +
                                dir.string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const std::string report = ReadWholeFile(dir / "report.json");
    ASSERT_FALSE(report.empty()) << r.output;

    EXPECT_EQ(ReportText(report, "final_state"), "done") << report;
    EXPECT_EQ(ReportText(report, "return_reason").rfind("time budget", 0), 0u) << report;
    EXPECT_LT(ReportNumber(report, "mission_s"), budget_s) << "home inside the budget";
    EXPECT_LT(ReportNumber(report, "home_distance_m"), 1.0);
    const double left_s = EventTime(report, "time budget");
    const double home_s = EventTime(report, "home");
    ASSERT_TRUE(std::isfinite(left_s) && std::isfinite(home_s)) << report;
    const double way_m = TrueDistance(dir / "trajectory_truth.tum", left_s, home_s);
    EXPECT_GT(way_m, 10.0) << "the return was a real drive";
    // 1.25 m/s here, turns and braking included; 0.80 m/s at the cruise speed
    EXPECT_GT(way_m / (home_s - left_s), 1.1) << "faster than the 1 m/s cruise speed";
}

}  // namespace
