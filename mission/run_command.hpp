#pragma once
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "hal/hal.hpp"
#include "hal/log.hpp"
#include "mission/autonomy.hpp"
#include "mission/config/rover_config.hpp"
#include "mission/rover.hpp"
#include "mission/run_report.hpp"

namespace forager::mission {

// `forager run`: load and check the configuration, build the HAL, open the
// devices, run the static schedule, write the run folder. Exit 0 on a run
// that ended as planned, 1 on a device or runtime fault, 2 on usage or
// configuration errors (reported before any device is touched).
int RunCommand(const std::vector<std::string>& args);
std::string RunHelp();

// What `forager run` and `forager replay` share: the stack (Rover +
// Autonomy) on one HAL for one run, and the run folder it writes (config.yaml,
// the report files, timing, maps; with `record`, the raw recording in
// <run_dir>/recording, drivers/recording/run_files.hpp).
struct StackRun {
    const char* command = "run";  // for messages: "forager <command>: ..."
    const RoverConfig* config = nullptr;
    std::string config_yaml;  // the effective configuration, saved as config.yaml
    hal::Hal* hal = nullptr;
    hal::Logger* log = nullptr;
    std::filesystem::path run_dir;
    AutonomyOptions autonomy;
    std::optional<Duration> duration;  // none: until stopped (virtual clock: sim_duration_s)
    bool record = false;               // config->recording says what and how
    std::string world;                 // report: sim world name, empty on hardware
    // After the run, before the report is written (a replay adds what it played).
    std::function<void(const Rover& rover, RunRecord* record)> finish;
};

// Runs it; returns the exit code. Prints the timing table and a summary.
int RunStack(const StackRun& run);

// The rover's decoded-message counts and digests as a JSON object (report.json "streams").
std::string StreamsJson(const RoverStatus& status);

}  // namespace forager::mission
