#pragma once
// Runs the built `forager` executable (or any command) as a user would from a
// shell, for the integration tests that check command lines, exit codes and
// files. RunForager needs FORAGER_EXECUTABLE, which a test folder's
// tests.cmake defines.
#include <sys/wait.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace forager::testing {

struct ForagerResult {
    int exit_code = -1;  // -1: not started, or ended by a signal
    std::string output;  // stdout and stderr together, in order
};

// `command` through /bin/sh, its stderr merged into the captured stdout.
inline ForagerResult RunShell(const std::string& command) {
    ForagerResult result;
    FILE* pipe = popen((command + " 2>&1").c_str(), "r");
    if (!pipe) return result;
    std::array<char, 4096> buffer{};
    while (std::fgets(buffer.data(), static_cast<int>(buffer.size()), pipe)) {
        result.output += buffer.data();
    }
    const int status = pclose(pipe);
    result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return result;
}

#ifdef FORAGER_EXECUTABLE
inline ForagerResult RunForager(const std::string& arguments) {
    return RunShell(std::string(FORAGER_EXECUTABLE) + " " + arguments);
}
#endif

// An empty folder <tmp>/forager-<suite>-<name>, emptied first so a test never
// sees the files of an earlier run.
inline std::filesystem::path FreshTempDir(const std::string& suite, const std::string& name) {
    const auto dir = std::filesystem::temp_directory_path() / ("forager-" + suite + "-" + name);
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    return dir;
}

inline std::string ReadWholeFile(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream text;
    text << in.rdbuf();
    return text.str();
}

// The number after "key": in a report.json (flat keys; the first match), NaN
// when absent.
inline double ReportNumber(const std::string& json, const std::string& key) {
    const std::regex re("\"" + key + "\": (-?[0-9.eE+-]+)");
    std::smatch m;
    if (!std::regex_search(json, m, re)) return std::nan("");
    return std::stod(m[1]);
}

// The string after "key": in a report.json, empty when absent.
inline std::string ReportText(const std::string& json, const std::string& key) {
    const std::regex re("\"" + key + "\": \"([^\"]*)\"");
    std::smatch m;
    if (!std::regex_search(json, m, re)) return "";
    return m[1];
}

// One pose of a run folder's TUM trajectory (trajectory_estimate.tum, trajectory_truth.tum).
struct TumPose {
    double t_s, x_m, y_m, qz, qw;
};

inline std::vector<TumPose> ReadTum(const std::filesystem::path& path) {
    std::vector<TumPose> poses;
    std::ifstream in(path);
    std::string line;
    while (std::getline(in, line)) {
        std::istringstream w(line);
        TumPose p{};
        double z, qx, qy;
        if (w >> p.t_s >> p.x_m >> p.y_m >> z >> qx >> qy >> p.qz >> p.qw) poses.push_back(p);
    }
    return poses;
}

}  // namespace forager::testing
