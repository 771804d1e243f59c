#pragma once
// Writes one benchmark result file: build/<preset>/bench/bench-<name>.json,
// one flat JSON object of numbers plus "machine" and "git_commit" strings.
// Keys are exactly the names the issues give (dotted where they say so).

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <sys/utsname.h>
#include <thread>
#include <vector>

#include "mission/build_info.hpp"

namespace forager::bench {

inline std::string MachineDescription() {
    std::string cpu = "unknown cpu";
    std::ifstream info("/proc/cpuinfo");
    for (std::string line; std::getline(info, line);) {
        if (line.rfind("model name", 0) == 0) {
            const auto colon = line.find(':');
            if (colon != std::string::npos) cpu = line.substr(colon + 2);
            break;
        }
    }
    utsname u{};
    uname(&u);
    std::ostringstream out;
    out << cpu << ", " << std::thread::hardware_concurrency() << " cores, " << u.sysname << " "
        << u.release << " " << u.machine;
    return out.str();
}

// The commit the benchmark binary was built from (stamped at every build, "-dirty" with local
// changes): what was measured, whatever the checkout says now.
inline std::string GitCommit() { return forager::mission::BuildCommit(); }

// Median of a sample (copies; benchmarks are not hot paths).
inline double Median(std::vector<double> values) {
    if (values.empty()) return std::nan("");
    std::sort(values.begin(), values.end());
    const std::size_t n = values.size();
    return n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

inline double Percentile(std::vector<double> values, double q) {
    if (values.empty()) return std::nan("");
    std::sort(values.begin(), values.end());
    const double pos = q * static_cast<double>(values.size() - 1);
    const auto lo = static_cast<std::size_t>(std::floor(pos));
    const auto hi = std::min(lo + 1, values.size() - 1);
    return values[lo] + (values[hi] - values[lo]) * (pos - static_cast<double>(lo));
}

class BenchJson {
public:
    explicit BenchJson(std::string name) : name_(std::move(name)) {}
    void Set(const std::string& key, double value) { values_[key] = value; }

    // The folder: $FORAGER_BENCH_DIR, else <binary dir>/bench.
    static std::filesystem::path Folder() {
        if (const char* env = std::getenv("FORAGER_BENCH_DIR"); env && *env) return env;
#ifdef FORAGER_BINARY_DIR
        return std::filesystem::path(FORAGER_BINARY_DIR) / "bench";
#else
        return "bench";
#endif
    }

    // Writes the file and returns its path; values that are not finite become null.
    std::filesystem::path Write() const { return WriteValues(values_); }

    // For a file several benchmark processes contribute to (ctest runs each test in its own
    // process): keeps the numeric keys already in the file that this object does not set,
    // overwrites the rest. Keys of a stale earlier run stay until a run sets them again.
    std::filesystem::path Merge() const {
        std::map<std::string, double> merged = ReadValues(Folder() / ("bench-" + name_ + ".json"));
        for (const auto& [key, value] : values_) merged[key] = value;
        return WriteValues(merged);
    }

private:
    // Reads back a file this class wrote (one "key": value per line); other lines are skipped.
    static std::map<std::string, double> ReadValues(const std::filesystem::path& path) {
        std::map<std::string, double> values;
        std::ifstream in(path);
        for (std::string line; std::getline(in, line);) {
            const auto open = line.find('"');
            const auto close = open == std::string::npos ? open : line.find("\": ", open + 1);
            if (close == std::string::npos) continue;
            const std::string key = line.substr(open + 1, close - open - 1);
            if (key == "machine" || key == "git_commit") continue;
            std::string number = line.substr(close + 3);
            if (!number.empty() && number.back() == ',') number.pop_back();
            if (number == "null") {
                values[key] = std::nan("");
                continue;
            }
            char* end = nullptr;
            const double value = std::strtod(number.c_str(), &end);
            if (end != number.c_str()) values[key] = value;
        }
        return values;
    }

    std::filesystem::path WriteValues(const std::map<std::string, double>& values) const {
        const auto folder = Folder();
        std::filesystem::create_directories(folder);
        const auto path = folder / ("bench-" + name_ + ".json");
        std::ofstream out(path);
        out << "{\n  \"machine\": \"" << Escape(MachineDescription()) << "\",\n  \"git_commit\": \""
            << Escape(GitCommit()) << "\"";
        char number[64];
        for (const auto& [key, value] : values) {
            if (std::isfinite(value)) {
                std::snprintf(number, sizeof number, "%.9g", value);
            } else {
                std::snprintf(number, sizeof number, "null");
            }
            out << ",\n  \"" << Escape(key) << "\": " << number;
        }
        out << "\n}\n";
        std::printf("wrote %s\n", path.c_str());
        return path;
    }

    static std::string Escape(const std::string& s) {
        std::string out;
        for (char c : s) {
            if (c == '"' || c == '\\') out += '\\';
            if (static_cast<unsigned char>(c) >= 0x20) out += c;
        }
        return out;
    }
    std::string name_;
    std::map<std::string, double> values_;
};

}  // namespace forager::bench
