#include "mission/run_command.hpp"

#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <opencv2/core/utility.hpp>

#include "drivers/recording/recorder.hpp"
#include "hal/log.hpp"
#include "mission/args.hpp"
#include "mission/build_info.hpp"
#include "mission/cli.hpp"
#include "mission/config/config_schema.hpp"
#include "mission/config/rover_config.hpp"
#include "mission/hal_factory.hpp"
#include "mission/autonomy.hpp"
#include "mission/rover.hpp"
#include "mission/run_report.hpp"
#include "mission/replay_hal.hpp"
#include "mission/schedule_table.hpp"
#include "mission/sim_truth.hpp"

namespace forager::mission {

namespace {

std::atomic<Rover*> g_signal_target{nullptr};

// Only an atomic store: async-signal-safe. The watchdog task does the rest.
extern "C" void OnStopSignal(int) {
    if (Rover* rover = g_signal_target.load()) rover->RequestStop();
}

struct SignalGuard {
    explicit SignalGuard(Rover* rover) {
        g_signal_target.store(rover);
        std::signal(SIGINT, OnStopSignal);
        std::signal(SIGTERM, OnStopSignal);
    }
    ~SignalGuard() {
        std::signal(SIGINT, SIG_DFL);
        std::signal(SIGTERM, SIG_DFL);
        g_signal_target.store(nullptr);
    }
};

bool WriteText(const std::filesystem::path& path, const std::string& text) {
    std::ofstream out(path);
    out << text;
    return static_cast<bool>(out);
}

std::string Hex(std::uint64_t v) {
    char text[24];
    std::snprintf(text, sizeof text, "\"%016llx\"", static_cast<unsigned long long>(v));
    return text;
}

std::string JsonText(const std::string& s) {
    std::string out = "\"";
    for (char c : s) {
        if (c == '"' || c == '\\') {
            out += '\\';
            out += c;
        } else if (static_cast<unsigned char>(c) < 0x20) {
            out += ' ';
        } else {
            out += c;
        }
    }
    return out + "\"";
}

std::string StreamJson(const drivers::recording::StreamCounters& c,
                       drivers::recording::StreamState state, const std::string& error) {
    std::ostringstream j;
    j << "{\"state\": \"" << drivers::recording::ToString(state) << "\", \"records\": " << c.records
      << ", \"bytes\": " << c.bytes << ", \"errors\": " << c.errors
      << ", \"dropped\": " << c.dropped << ", \"decimated\": " << c.decimated
      << ", \"error\": " << JsonText(error) << "}";
    return j.str();
}

// The boundary as manifest text: "x,y;x,y;..." in metres, exact doubles.
std::string FormatBoundary(const std::vector<Eigen::Vector2d>& boundary) {
    std::string text;
    char point[64];
    for (const Eigen::Vector2d& p : boundary) {
        std::snprintf(point, sizeof point, "%s%.17g,%.17g", text.empty() ? "" : ";", p.x(), p.y());
        text += point;
    }
    return text;
}

// Wall-clock minus monotonic time now (for Unix stamps in pcap and candump).
std::int64_t UnixOffsetNs(const hal::Clock& clock) {
    if (clock.IsVirtual()) return 0;
    const auto wall = std::chrono::system_clock::now().time_since_epoch();
    return std::chrono::duration_cast<std::chrono::nanoseconds>(wall).count() -
           clock.Now().time_since_epoch().count();
}

}  // namespace

std::string StreamsJson(const RoverStatus& st) {
    std::ostringstream j;
    j << "{\"lidar_packets\": " << st.lidar.messages
      << ", \"lidar_position_packets\": " << st.lidar_position.messages
      << ", \"scans\": " << st.scans << ", \"full_revolutions\": " << st.full_revolutions
      << ", \"lidar_points\": " << st.digest.lidar_points
      << ", \"lidar_digest\": " << Hex(st.digest.lidar) << ", \"imu_bytes\": " << st.imu.bytes
      << ", \"imu_samples\": " << st.imu_samples << ", \"imu_digest\": " << Hex(st.digest.imu)
      << ", \"can_frames\": " << st.motors.messages
      << ", \"odometry_messages\": " << st.odometry_messages
      << ", \"odometry_digest\": " << Hex(st.digest.odometry) << ", \"camera_frames\": ["
      << st.cameras[0].messages << ", " << st.cameras[1].messages << ", "
      << st.cameras[2].messages << "]}";
    return j.str();
}

std::string RunHelp() {
    return "options:\n"
           "  --hal sim|linux       device backend (default: hal.backend of the configuration)\n"
           "  --config FILE         configuration (default: config/rover.yaml)\n"
           "  --set KEY=VALUE       override one configuration value (repeatable)\n"
           "  --duration-s S        stop after S seconds of schedule time (sim default:\n"
           "                        mission.sim_duration_s; linux default: until SIGINT)\n"
           "  --world NAME          sim world (config/worlds/NAME.yaml, or a path with a /)\n"
           "  --seed N              sim seed, overrides the world file's\n"
           "  --out DIR             run folder (default: mission.run_dir)\n"
           "  --log-level LEVEL     debug|info|warning|error|off\n"
           "  --quiet               no progress lines (same as --log-level warning)\n"
           "  --no-cameras          sim: render no camera images (no detection; faster)\n"
           "  --no-record           no raw recording (default: every stream into\n"
           "                        <run folder>/recording, as recording.* configures it)\n";
}

int RunCommand(const std::vector<std::string>& argv) {
    RoverConfig config;
    ConfigSchema schema;
    BindRoverConfig(&config, &schema);
    std::optional<double> duration_s;
    std::string config_path;
    bool quiet = false;
    bool no_cameras = false;
    bool no_record = false;
    try {
        const Args args(argv, {"quiet", "no-cameras", "no-record"},
                        {"hal", "config", "set", "duration-s", "world", "seed", "out", "log-level"});
        if (!args.positional().empty()) {
            throw UsageError("unexpected argument '" + args.positional().front() + "'");
        }
        config_path = args.Value("config").value_or(DefaultConfigPath());
        duration_s = args.Number("duration-s", 0.001, 1e7);
        quiet = args.Flag("quiet");
        no_cameras = args.Flag("no-cameras");
        no_record = args.Flag("no-record");
        schema.ApplyFile(config_path);
        std::vector<std::string> overrides = args.Values("set");
        if (auto v = args.Value("hal")) overrides.push_back("hal.backend=" + *v);
        if (auto v = args.Value("world")) overrides.push_back("sim.world=" + *v);
        if (auto v = args.Integer("seed", 0, 1LL << 53)) {
            overrides.push_back("sim.seed=" + std::to_string(*v));
        }
        if (auto v = args.Value("out")) overrides.push_back("mission.run_dir=" + *v);
        if (auto v = args.Value("log-level")) overrides.push_back("logging.level=" + *v);
        schema.ApplyOverrides(overrides);
    } catch (const UsageError& e) {
        std::fprintf(stderr, "forager run: %s\n\nusage: forager run [options]\n%s", e.what(),
                     RunHelp().c_str());
        return kExitUsage;
    } catch (const ConfigError& e) {
        std::fprintf(stderr, "forager run: configuration error:\n%s\n", e.what());
        return kExitUsage;
    }
    const auto problems = CheckRoverConfig(config);
    if (!problems.empty()) {
        std::fprintf(stderr, "forager run: configuration error in %s:\n", config_path.c_str());
        for (const auto& p : problems) std::fprintf(stderr, "  %s\n", p.c_str());
        return kExitUsage;
    }

    hal::LogLevel level = hal::LogLevel::kInfo;
    hal::ParseLogLevel(config.logging.level, &level);
    if (quiet && level < hal::LogLevel::kWarning) level = hal::LogLevel::kWarning;

    std::unique_ptr<Backend> backend;
    try {
        SimBackendOptions sim_options;
        sim_options.render_cameras = !no_cameras;
        backend = config.hal.backend == "linux" ? MakeLinuxBackend(config)
                                                : MakeSimBackend(config, sim_options);
    } catch (const hal::sim::WorldConfigError& e) {
        std::fprintf(stderr, "forager run: world error: %s\n", e.what());
        return kExitUsage;
    }
    hal::Hal* hal = &backend->hal();
    hal::Logger log(hal->clock.get(), level);
    log.Log(hal::LogLevel::kInfo, "run", "backend %s, configuration %s", config.hal.backend.c_str(),
            config_path.c_str());

    StackRun run;
    run.command = "run";
    run.config = &config;
    run.config_yaml = schema.DumpYaml();
    run.hal = hal;
    run.log = &log;
    run.run_dir = config.mission.run_dir;
    run.record = config.recording.enabled && !no_record;
    if (duration_s) run.duration = FromSeconds(*duration_s);
    // Ground truth, on the simulator only, scores the run; the rover never reads it.
    std::unique_ptr<SimTruth> truth;
    run.autonomy.expected_samples = config.mission.expected_samples;
    if (backend->world) {
        truth = std::make_unique<SimTruth>(backend->world.get());
        run.autonomy.truth = truth.get();
        // The challenge hands out the governing boundary before the run.
        run.autonomy.boundary = truth->Boundary();
        // The sample count is the configuration's (the challenge announces 10),
        // never the world's: a world with fewer samples is covered to the end.
        run.world = config.sim.world;
    }
    return RunStack(run);
}

int RunStack(const StackRun& run) {
    // The static schedule owns the cores. OpenCV's own worker pool would run the
    // detection and planning tasks' image work on threads the schedule does not
    // know, pre-empting the rate groups, with CPU time no task's budget sees;
    // sequential, each task's work stays on its own group's thread.
    cv::setNumThreads(0);
    const RoverConfig& config = *run.config;
    hal::Hal* hal = run.hal;
    hal::Logger& log = *run.log;
    const std::filesystem::path& run_dir = run.run_dir;
    std::error_code ec;
    std::filesystem::create_directories(run_dir, ec);
    if (ec) {
        std::fprintf(stderr, "forager %s: cannot create run folder %s: %s\n", run.command,
                     run_dir.c_str(), ec.message().c_str());
        return kExitFailure;
    }
    WriteText(run_dir / "config.yaml", run.config_yaml);

    Rover rover(config, hal, &log);
    Autonomy autonomy(config, run.autonomy, &rover, &log);
    rover.SetListener(&autonomy);
    if (const hal::Status s = autonomy.Open(); !s.ok()) {
        std::fprintf(stderr, "forager %s: %s\n", run.command, s.message().c_str());
        return kExitFailure;
    }

    // The raw recording: a fault is reported, and the rover runs on without it.
    drivers::recording::Recorder recorder;
    std::string recording_open_error;
    bool recording = false;
    if (run.record) {
        drivers::recording::RecorderConfig rc;
        rc.folder = (run_dir / "recording").string();
        rc.record_lidar = config.recording.lidar;
        rc.record_imu = config.recording.imu;
        rc.record_can = config.recording.can;
        rc.record_cameras = config.recording.cameras;
        rc.unix_offset_ns = UnixOffsetNs(*hal->clock);
        rc.can_interface = config.motors.can_interface;
        rc.imu_device = config.imu.device;
        rc.camera_names = rover.CameraNames();
        rc.camera_decimation = config.recording.camera_decimation;
        rc.png_compression = config.recording.png_compression;
        rc.flush_period_s = config.recording.flush_period_s;
        rc.max_bytes = static_cast<std::uint64_t>(config.recording.max_bytes);
        // What a replay needs besides the streams: where the schedule's
        // releases fall, and what the mission was handed before the run.
        rc.extra[kScheduleStartKey] = std::to_string(hal->clock->Now().time_since_epoch().count());
        rc.extra["boundary_m"] = FormatBoundary(run.autonomy.boundary);
        rc.extra["expected_samples"] = std::to_string(run.autonomy.expected_samples);
        if (!run.world.empty()) rc.extra["sim_world"] = run.world;
        if (const hal::Status s = recorder.Open(rc); s.ok()) {
            recording = true;
            rover.SetRecorder(&recorder);
        } else {
            recording_open_error = s.message();
            log.Log(hal::LogLevel::kError, "run", "no raw recording: %s", s.message().c_str());
        }
    }

    if (const hal::Status s = rover.Open(); !s.ok()) {
        log.Log(hal::LogLevel::kError, "run", "cannot open the devices: %s", s.message().c_str());
        rover.Close();
        return kExitFailure;
    }
    log.Log(hal::LogLevel::kInfo, "run", "sweep pitch %.2f m, %d samples expected",
            autonomy.sweep_pitch_m(), run.autonomy.expected_samples);
    std::unique_ptr<hal::Schedule> schedule;
    try {
        schedule = std::make_unique<hal::Schedule>(RoverRateGroups(),
                                                   RoverTasks(rover.CameraNames(), true));
        rover.BindTasks(schedule.get());
        autonomy.BindTasks(schedule.get());
        schedule->CheckAllBound();
    } catch (const std::invalid_argument& e) {
        // The table is fixed at build time: this is a build defect, not a user error.
        log.Log(hal::LogLevel::kError, "run", "static schedule is inconsistent: %s", e.what());
        rover.Close();
        return kExitFailure;
    }

    hal::RunLimits limits;
    if (run.duration) {
        limits.duration = *run.duration;
    } else if (hal->clock->IsVirtual()) {
        limits.duration = FromSeconds(config.mission.sim_duration_s);
    }
    hal::Status ran;
    {
        SignalGuard guard(&rover);
        ran = hal->executor->Run(*schedule, limits);
    }
    rover.Close();
    hal::Status recording_closed = hal::Status::Ok();
    // States as they were while recording (Close turns every stream off).
    namespace recording_ns = drivers::recording;
    const recording_ns::RecorderState recorder_state = recorder.state();
    const recording_ns::StreamState lidar_state = recorder.lidar_state();
    const recording_ns::StreamState imu_state = recorder.imu_state();
    const recording_ns::StreamState can_state = recorder.can_state();
    const recording_ns::StreamState camera_state = recorder.camera_state();
    if (recording) {
        // A replay runs the schedule over the same span of time.
        recorder.SetManifestValue(kScheduleEndKey,
                                  std::to_string(hal->clock->Now().time_since_epoch().count()));
        recording_closed = recorder.Close();
    }
    if (!ran.ok()) {
        log.Log(hal::LogLevel::kError, "run", "schedule did not start: %s", ran.message().c_str());
        return kExitFailure;
    }
    const hal::ScheduleStats& stats = hal->executor->Stats();
    const std::string table = stats.FormatTable();
    std::printf("%s", table.c_str());
    WriteText(run_dir / "timing.txt", table);
    WriteText(run_dir / "timing.json", stats.ToJson() + "\n");
    const RoverStatus& st = rover.status();
    std::printf("faults during the run: %s\n", DescribeFaults(st.faults_ever).c_str());

    RunRecord record = autonomy.Record();
    record.world = run.world;
    record.seed = static_cast<std::uint64_t>(config.sim.seed);
    record.backend = config.hal.backend;
    record.git_commit = BuildCommit();
    record.mission_s = ToSeconds(stats.elapsed);
    record.wall_s = ToSeconds(stats.wall);
    record.faults_ever = DescribeFaults(st.faults_ever);
    for (const hal::TaskStats& t : stats.tasks) {
        record.tasks.push_back({t.name, ToSeconds(t.cpu_total), ToSeconds(t.execution.Max()) * 1e3,
                                t.runs, t.deadline_misses});
    }
    record.extra_json.emplace_back("streams", StreamsJson(st));
    if (run.record) {
        std::ostringstream j;
        j << "{\"folder\": \"recording\", \"recorded\": " << (recording ? "true" : "false")
          << ", \"state\": \"" << drivers::recording::ToString(recorder_state)
          << "\", \"faults\": " << st.recording_faults
          << ", \"total_bytes\": " << recorder.total_bytes()
          << ", \"open_error\": " << JsonText(recording_open_error)
          << ", \"close_error\": "
          << JsonText(recording_closed.ok() ? "" : recording_closed.message())
          << ",\n    \"lidar\": "
          << StreamJson(recorder.lidar_counters(), lidar_state, recorder.lidar_error())
          << ",\n    \"imu\": "
          << StreamJson(recorder.imu_counters(), imu_state, recorder.imu_error())
          << ",\n    \"can\": "
          << StreamJson(recorder.can_counters(), can_state, recorder.can_error())
          << ",\n    \"camera\": "
          << StreamJson(recorder.camera_counters(), camera_state,
                        recorder.camera_error())
          << "}";
        record.extra_json.emplace_back("recording", j.str());
        if (recording) {
            std::printf("recording: %s, %.1f MB (lidar %.1f, imu %.2f, can %.2f, cameras %.1f), "
                        "%llu records refused\n",
                        drivers::recording::ToString(recorder_state),
                        static_cast<double>(recorder.total_bytes()) * 1e-6,
                        static_cast<double>(recorder.lidar_counters().bytes) * 1e-6,
                        static_cast<double>(recorder.imu_counters().bytes) * 1e-6,
                        static_cast<double>(recorder.can_counters().bytes) * 1e-6,
                        static_cast<double>(recorder.camera_counters().bytes) * 1e-6,
                        static_cast<unsigned long long>(st.recording_faults));
        }
    }
    if (run.finish) run.finish(rover, &record);
    RunSummary summary;
    if (const hal::Status s = WriteRunReport(run_dir, record, &summary); !s.ok()) {
        log.Log(hal::LogLevel::kError, "run", "%s", s.message().c_str());
        return kExitFailure;
    }
    WriteText(run_dir / "drivability.pgm", autonomy.DrivabilityPgm());
    WriteText(run_dir / "drivability.yaml", autonomy.DrivabilityYaml("drivability.pgm"));
    WriteText(run_dir / "posegraph.g2o", autonomy.PoseGraphG2o());
    std::printf("mission: %s%s%s after %.1f s (%.1f s wall)\n", ToString(record.final_state),
                record.return_reason.empty() ? "" : ", returned home: ",
                record.return_reason.c_str(), summary.mission_s, record.wall_s);
    std::printf("samples found %d of %d, coverage %.1f %% (cameras; %.1f %% pitch disc), "
                "path %.0f m, ATE mean %.3f m, end %.2f m from the start, deadline misses %llu\n",
                summary.samples_found, summary.samples_placed, summary.coverage_pct,
                summary.coverage_pitch_disc_pct, summary.path_length_m, summary.ate_mean_m,
                summary.home_distance_m,
                static_cast<unsigned long long>(summary.deadline_misses));
    std::printf("outputs: %s (report.html, report.json, map.png, drivability.pgm/.yaml, "
                "path.geojson, trajectory_*.tum, posegraph.g2o, detections.csv, timing.txt%s)\n",
                std::filesystem::absolute(run_dir).c_str(), recording ? ", recording/" : "");
    return kExitOk;
}

}  // namespace forager::mission
