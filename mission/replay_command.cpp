#include "mission/replay_command.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "mission/args.hpp"
#include "mission/cli.hpp"
#include "mission/config/config_schema.hpp"
#include "mission/config/rover_config.hpp"
#include "mission/replay_hal.hpp"
#include "mission/run_command.hpp"

namespace forager::mission {

namespace {
namespace fs = std::filesystem;
namespace rec = drivers::recording;

// The recorded run's ground truth from its TUM trajectory: poses only (the
// samples and free space of the world are not in a run folder, so samples
// and coverage are not scored against truth in a replay).
class TumTruth final : public GroundTruthSource {
  public:
    static bool Load(const fs::path& path, TumTruth* out) {
        std::ifstream in(path);
        if (!in) return false;
        std::string line;
        while (std::getline(in, line)) {
            if (line.empty() || line[0] == '#') continue;
            std::istringstream words(line);
            double t, x, y, z, qx, qy, qz, qw;
            if (!(words >> t >> x >> y >> z >> qx >> qy >> qz >> qw)) continue;
            out->poses_.push_back({t, x, y, 2.0 * std::atan2(qz, qw)});
        }
        std::stable_sort(out->poses_.begin(), out->poses_.end(),
                         [](const StampedPose& a, const StampedPose& b) { return a.t_s < b.t_s; });
        return !out->poses_.empty();
    }

    StampedPose PoseAt(MonotonicTime time) const override {
        const double t = ToSeconds(time);
        auto after = std::lower_bound(poses_.begin(), poses_.end(), t,
                                      [](const StampedPose& p, double v) { return p.t_s < v; });
        StampedPose p;
        if (after == poses_.begin()) {
            p = poses_.front();
        } else if (after == poses_.end()) {
            p = poses_.back();
        } else {
            const StampedPose& a = *(after - 1);
            const StampedPose& b = *after;
            const double f = b.t_s > a.t_s ? (t - a.t_s) / (b.t_s - a.t_s) : 0.0;
            p.x_m = a.x_m + f * (b.x_m - a.x_m);
            p.y_m = a.y_m + f * (b.y_m - a.y_m);
            p.yaw_rad = std::remainder(
                a.yaw_rad + f * std::remainder(b.yaw_rad - a.yaw_rad, 2 * M_PI), 2 * M_PI);
        }
        p.t_s = t;
        return p;
    }
    std::vector<TrueSample> Samples() const override { return {}; }
    planning::OccupancyGrid FreeSpace(double resolution_m) const override {
        planning::OccupancyGrid grid;
        grid.resolution_m = resolution_m;
        grid.free = cv::Mat::zeros(1, 1, CV_8UC1);  // nothing to cover: coverage is not scored
        return grid;
    }

  private:
    std::vector<StampedPose> poses_;
};

std::vector<Eigen::Vector2d> ParseBoundary(const std::string& text) {
    std::vector<Eigen::Vector2d> out;
    std::istringstream points(text);
    std::string point;
    while (std::getline(points, point, ';')) {
        double x = 0, y = 0;
        if (std::sscanf(point.c_str(), "%lf,%lf", &x, &y) == 2) out.emplace_back(x, y);
    }
    return out;
}

std::string JsonText(const std::string& s) {
    std::string out = "\"";
    for (char c : s) {
        if (c == '"' || c == '\\') out += '\\';
        out += static_cast<unsigned char>(c) < 0x20 ? ' ' : c;
    }
    return out + "\"";
}

std::string StreamStatusJson(const rec::ReplayStreamStatus& s) {
    std::ostringstream j;
    j << "{\"present\": " << (s.present ? "true" : "false") << ", \"events\": " << s.events
      << ", \"skipped\": " << s.skipped << ", \"truncated\": " << (s.truncated ? "true" : "false")
      << ", \"corrupt\": " << (s.corrupt ? "true" : "false")
      << ", \"detail\": " << JsonText(s.detail) << "}";
    return j.str();
}

}  // namespace

std::string ReplayHelp() {
    return "RUN is a run folder of 'forager run' (its raw recording in RUN/recording and its\n"
           "effective configuration in RUN/config.yaml). The replay feeds the recorded bytes\n"
           "through the same drivers and the same autonomy on virtual time; motor commands\n"
           "go nowhere. Localisation is scored against RUN/trajectory_truth.tum when present.\n"
           "options:\n"
           "  -o, --out DIR         run folder of the replay (default: RUN-replay)\n"
           "  --quiet               no progress lines\n";
}

int ReplayCommand(const std::vector<std::string>& argv) {
    std::vector<std::string> words;
    for (const auto& a : argv) words.push_back(a == "-o" ? "--out" : a);
    fs::path run_in;
    fs::path out;
    bool quiet = false;
    try {
        const Args args(words, {"quiet"}, {"out"});
        if (args.positional().size() != 1) throw UsageError("expected one run folder");
        run_in = args.positional().front();
        quiet = args.Flag("quiet");
        std::string in_text = run_in.string();
        while (in_text.size() > 1 && in_text.back() == '/') in_text.pop_back();
        out = args.Value("out").value_or(in_text + "-replay");
    } catch (const UsageError& e) {
        std::fprintf(stderr, "forager replay: %s\n\nusage: forager replay RUN [-o DIR]\n%s",
                     e.what(), ReplayHelp().c_str());
        return kExitUsage;
    }
    const fs::path recording = run_in / "recording";
    if (!fs::exists(recording / rec::kManifestFile)) {
        std::fprintf(stderr, "forager replay: %s holds no raw recording (%s)\n", run_in.c_str(),
                     (recording / rec::kManifestFile).c_str());
        return kExitFailure;
    }

    RoverConfig config;
    ConfigSchema schema;
    BindRoverConfig(&config, &schema);
    const fs::path config_path = run_in / "config.yaml";
    try {
        schema.ApplyFile(config_path.string());
        schema.ApplyOverrides({"mission.run_dir=" + out.string()});
    } catch (const ConfigError& e) {
        std::fprintf(stderr, "forager replay: configuration error in %s:\n%s\n",
                     config_path.c_str(), e.what());
        return kExitUsage;
    }
    const auto problems = CheckRoverConfig(config);
    if (!problems.empty()) {
        std::fprintf(stderr, "forager replay: configuration error in %s:\n", config_path.c_str());
        for (const auto& p : problems) std::fprintf(stderr, "  %s\n", p.c_str());
        return kExitUsage;
    }
    hal::LogLevel level = hal::LogLevel::kInfo;
    hal::ParseLogLevel(config.logging.level, &level);
    if (quiet && level < hal::LogLevel::kWarning) level = hal::LogLevel::kWarning;

    ReplayHalOptions options;
    options.imu_device = config.imu.device;
    options.can_interface = config.motors.can_interface;
    if (std::uint32_t a = 0; hal::ParseIpv4(config.lidar.sensor_address, &a)) {
        options.lidar_source_address = a;
    }
    hal::Status opened;
    std::unique_ptr<ReplayHal> replay = ReplayHal::Open(recording.string(), options, &opened);
    if (!replay) {
        std::fprintf(stderr, "forager replay: %s\n", opened.message().c_str());
        return kExitFailure;
    }
    hal::Logger log(replay->hal().clock.get(), level);
    log.Log(hal::LogLevel::kInfo, "replay", "%s, configuration %s, %zu cameras", recording.c_str(),
            config_path.c_str(), replay->camera_names().size());

    const rec::Manifest& manifest = replay->manifest();
    TumTruth truth;
    const bool have_truth = TumTruth::Load(run_in / "trajectory_truth.tum", &truth);
    StackRun run;
    run.command = "replay";
    run.config = &config;
    run.config_yaml = schema.DumpYaml();
    run.hal = &replay->hal();
    run.log = &log;
    run.run_dir = out;
    run.record = false;
    run.world = manifest.Get("sim_world");
    run.autonomy.boundary = ParseBoundary(manifest.Get("boundary_m"));
    run.autonomy.expected_samples =
        static_cast<int>(manifest.GetInt("expected_samples", config.mission.expected_samples));
    if (have_truth) run.autonomy.truth = &truth;
    // The recorded run's span; without it the replay stops itself once the
    // recording has played, and this only bounds it.
    run.duration = replay->recorded_duration().value_or(FromSeconds(1e7));
    const std::string recording_text = recording.string();
    run.finish = [&](const Rover&, RunRecord* record) {
        const rec::ReplayReport& r = replay->report();
        const ReplayCounters& c = replay->counters();
        std::ostringstream j;
        j << "{\"recording\": " << JsonText(recording_text)
          << ", \"complete\": " << (r.complete ? "true" : "false")
          << ", \"damaged\": " << (r.Damaged() ? "true" : "false")
          << ", \"out_of_order\": " << r.out_of_order
          << ", \"localisation_scored\": " << (have_truth ? "true" : "false") << ", \"note\": "
          << JsonText(have_truth ? "localisation error against the recorded run's "
                                   "trajectory_truth.tum; samples and coverage are not scored"
                                 : "no trajectory_truth.tum in the recorded run: localisation "
                                   "error, samples and coverage are not scored")
          << ",\n    \"lidar\": " << StreamStatusJson(r.lidar)
          << ",\n    \"imu\": " << StreamStatusJson(r.imu)
          << ",\n    \"can\": " << StreamStatusJson(r.can)
          << ",\n    \"camera\": " << StreamStatusJson(r.camera)
          << ",\n    \"delivered\": {\"lidar_packets\": " << c.lidar_packets
          << ", \"imu_chunks\": " << c.imu_chunks << ", \"can_frames\": " << c.can_frames
          << ", \"can_errors\": " << c.can_errors << ", \"camera_frames\": " << c.camera_frames
          << ", \"undelivered\": " << c.undelivered
          << ", \"recorded_rover_output\": " << c.recorded_sent
          << "},\n    \"rover_output\": {\"can_frames\": " << c.rover_can_frames
          << ", \"imu_bytes\": " << c.rover_imu_bytes << "}}";
        record->extra_json.emplace_back("replay", j.str());
        if (!have_truth) record->truth.clear();
        if (r.Damaged()) {
            auto say = [](const char* name, const rec::ReplayStreamStatus& s) {
                if (s.truncated || s.corrupt) {
                    std::printf("replay: %s stream %s after %llu events: %s\n", name,
                                s.truncated ? "truncated" : "corrupt",
                                static_cast<unsigned long long>(s.events), s.detail.c_str());
                }
            };
            say("lidar", r.lidar);
            say("imu", r.imu);
            say("can", r.can);
            say("camera", r.camera);
        }
        std::printf(
            "replay: %llu lidar packets, %llu IMU chunks, %llu CAN frames, %llu camera "
            "frames delivered; %s\n",
            static_cast<unsigned long long>(c.lidar_packets),
            static_cast<unsigned long long>(c.imu_chunks),
            static_cast<unsigned long long>(c.can_frames),
            static_cast<unsigned long long>(c.camera_frames),
            have_truth ? "scored against the recorded truth trajectory"
                       : "no truth trajectory: localisation error not scored");
    };
    return RunStack(run);
}

}  // namespace forager::mission
