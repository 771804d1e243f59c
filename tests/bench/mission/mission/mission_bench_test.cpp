// bench-mission.json: whole missions as `forager run` flies them on the
// simulator, cameras on, every sensor through the real drivers on the
// virtual clock, scored against ground truth by the run report.
//   demo.*   the `make demo` world: all samples, coverage, home, wall time
//   nsrrc.*  the challenge world: 80,000 m2, 10 samples, 2 hours simulated
// Keys per world: samples_found, samples_placed, coverage_pct (camera
// footprint), coverage_pitch_disc_pct, mission_s, wall_s, ate_mean_m,
// ate_max_m, home_distance_m, deadline_misses, path_length_m.
// FORAGER_BENCH_MISSION_WORLDS (comma-separated) picks the worlds; the
// nsrrc run takes the better part of an hour of wall time on 2 cores.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <regex>
#include <sstream>
#include <string>

#include "tests/bench/bench_json.hpp"
#include "tests/integration/mission/forager_process.hpp"

namespace {

namespace fs = std::filesystem;
using forager::testing::ReadWholeFile;
using forager::testing::ReportNumber;
using forager::testing::RunForager;


bool Wanted(const std::string& world) {
    const char* env = std::getenv("FORAGER_BENCH_MISSION_WORLDS");
    if (env == nullptr || *env == '\0') return true;
    std::stringstream list(env);
    for (std::string item; std::getline(list, item, ',');) {
        if (item == world) return true;
    }
    return false;
}

void RunMission(const std::string& world) {
    if (!Wanted(world)) GTEST_SKIP() << world << " not in FORAGER_BENCH_MISSION_WORLDS";
    const fs::path run = forager::bench::BenchJson::Folder() / ("mission-" + world);
    fs::remove_all(run);
    const auto result = RunForager(std::string("run --config ") + FORAGER_SOURCE_DIR +
                                   "/config/rover.yaml --world " + world + " --quiet --out " +
                                   run.string());
    ASSERT_EQ(result.exit_code, 0) << result.output;
    const std::string report = ReadWholeFile(run / "report.json");
    ASSERT_FALSE(report.empty()) << "no report.json in " << run;

    forager::bench::BenchJson json("mission");
    for (const char* key : {"samples_found", "samples_placed", "coverage_pct",
                            "coverage_pitch_disc_pct", "mission_s", "wall_s", "ate_mean_m",
                            "ate_max_m", "home_distance_m", "deadline_misses", "path_length_m"}) {
        json.Set(world + "." + key, ReportNumber(report, key));
    }
    std::printf("%s: wrote %s (run folder %s)\n%s", world.c_str(), json.Merge().c_str(),
                run.c_str(), result.output.c_str());
}

TEST(MissionBench, Demo) { RunMission("demo"); }

TEST(MissionBench, Nsrrc) { RunMission("nsrrc"); }

}  // namespace
