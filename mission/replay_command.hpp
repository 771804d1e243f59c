#pragma once
#include <string>
#include <vector>

namespace forager::mission {

// `forager replay RUN [-o DIR] [--quiet]`: runs the same stack (Rover +
// Autonomy, with RUN/config.yaml) on the raw recording RUN/recording through
// the replay backend (mission/replay_hal.hpp) and writes a new run folder
// with the same report files. Scored against RUN/trajectory_truth.tum when
// RUN has it. Exit 0 when the replay ran (a damaged recording plays up to the
// damage, and the report says so), 1 when the recording cannot be opened or
// the stack fails, 2 on usage or configuration errors.
int ReplayCommand(const std::vector<std::string>& args);
std::string ReplayHelp();

}  // namespace forager::mission
