// forager-sim: the simulated world as a separate process that a
// `forager run --hal linux` on the same machine takes for the real rover
// (mission/sim_bridge.hpp). Runs on the real-time clock until --duration-s
// passed or SIGINT / SIGTERM, then prints what it served.
#include <atomic>
#include <csignal>
#include <cstdio>

#include "hal/linux/linux_clock.hpp"
#include "hal/sim/world/world_config.hpp"
#include "mission/args.hpp"
#include "mission/cli.hpp"
#include "mission/config/config_schema.hpp"
#include "mission/config/rover_config.hpp"
#include "mission/sim_bridge.hpp"

namespace {

using namespace forager;
using namespace forager::mission;

std::atomic<bool> g_stop{false};
extern "C" void OnStop(int) { g_stop.store(true); }

constexpr const char* kUsage =
    "usage: forager-sim [options]\n\n"
    "Serves the simulated world to a `forager run --hal linux` on this machine: lidar\n"
    "packets by UDP, the IMU on a pseudo-terminal, the motors on the CAN interface\n"
    "when it exists.\n\noptions:\n"
    "  --config FILE      the rover's configuration (default: config/rover.yaml): its\n"
    "                     lidar ports, IMU baud rate, CAN interface, vehicle and mounts\n"
    "  --set KEY=VALUE    override one configuration value (repeatable)\n"
    "  --world NAME       sim world (config/worlds/NAME.yaml or a path with a /; default sim.world)\n"
    "  --seed N           sim seed (default sim.seed)\n"
    "  --duration-s S     stop after S seconds (default: until SIGINT or SIGTERM)\n"
    "  --lidar-host IPV4  where the rover listens (default 127.0.0.1)\n"
    "  --imu-link PATH    make PATH a symlink to the IMU's pseudo-terminal, for the\n"
    "                     rover's imu.device\n"
    "  --no-can           do not bridge the motors even when the CAN interface exists\n"
    "Prints one line per device, then 'ready'; at the end what was sent and received.\n";

int Main(int argc, char** argv) {
    const std::vector<std::string> argl(argv + 1, argv + argc);
    for (const auto& a : argl) {
        if (a == "--help" || a == "-h") {
            std::printf("%s", kUsage);
            return kExitOk;
        }
    }
    RoverConfig config;
    ConfigSchema schema;
    BindRoverConfig(&config, &schema);
    SimBridgeOptions options;
    std::optional<double> duration_s;
    try {
        const Args args(argl, {"no-can"},
                        {"config", "set", "world", "seed", "duration-s", "lidar-host",
                         "imu-link"});
        if (!args.positional().empty()) {
            throw UsageError("unexpected argument '" + args.positional().front() + "'");
        }
        schema.ApplyFile(args.Value("config").value_or(DefaultConfigPath()));
        std::vector<std::string> overrides = args.Values("set");
        if (auto v = args.Value("world")) overrides.push_back("sim.world=" + *v);
        if (auto v = args.Integer("seed", 0, 1LL << 53)) {
            overrides.push_back("sim.seed=" + std::to_string(*v));
        }
        schema.ApplyOverrides(overrides);
        duration_s = args.Number("duration-s", 0.001, 1e7);
        options.lidar_host = args.Value("lidar-host").value_or(options.lidar_host);
        options.imu_link = args.Value("imu-link").value_or("");
        options.can = !args.Flag("no-can");
    } catch (const UsageError& e) {
        std::fprintf(stderr, "forager-sim: %s\n\n%s", e.what(), kUsage);
        return kExitUsage;
    } catch (const ConfigError& e) {
        std::fprintf(stderr, "forager-sim: configuration error:\n%s\n", e.what());
        return kExitUsage;
    }

    SimBridge bridge;
    try {
        if (const hal::Status s = bridge.Open(config, options); !s.ok()) {
            std::fprintf(stderr, "forager-sim: %s\n", s.message().c_str());
            return kExitFailure;
        }
    } catch (const hal::sim::WorldConfigError& e) {
        std::fprintf(stderr, "forager-sim: world error: %s\n", e.what());
        return kExitUsage;
    }
    std::printf("forager-sim: world %s, seed %lld\n", config.sim.world.c_str(),
                static_cast<long long>(config.sim.seed));
    for (const auto& line : bridge.description()) std::printf("%s\n", line.c_str());
    std::printf("ready\n");
    std::fflush(stdout);

    std::signal(SIGINT, OnStop);
    std::signal(SIGTERM, OnStop);
    // Bytes leave within a tick of the world's time: 1 ms is about two lidar
    // packets and a tenth of an IMU record.
    constexpr Duration kTick = std::chrono::milliseconds(1);
    hal::LinuxClock clock;
    const MonotonicTime start = clock.Now();
    const MonotonicTime sim_start = bridge.world().start_time();
    MonotonicTime next = start;
    while (!g_stop.load()) {
        const Duration elapsed = clock.Now() - start;
        if (duration_s && elapsed >= FromSeconds(*duration_s)) break;
        bridge.AdvanceTo(sim_start + elapsed);
        next += kTick;
        // Behind by more than a tick (a slow step): catch up without a burst of sleeps.
        if (next < clock.Now()) next = clock.Now();
        clock.SleepUntil(next);
    }
    const Duration ran = clock.Now() - start;
    const SimBridgeCounters& c = bridge.counters();
    std::printf("forager-sim: %.1f s; lidar packets %llu, position packets %llu, udp send "
                "errors %llu; imu bytes to rover %llu (dropped %llu), from rover %llu, baud "
                "changes %llu; can frames to rover %llu, from rover %llu\n",
                ToSeconds(ran), static_cast<unsigned long long>(c.lidar_packets),
                static_cast<unsigned long long>(c.position_packets),
                static_cast<unsigned long long>(c.udp_send_errors),
                static_cast<unsigned long long>(c.imu_bytes_to_rover),
                static_cast<unsigned long long>(c.imu_bytes_dropped),
                static_cast<unsigned long long>(c.imu_bytes_from_rover),
                static_cast<unsigned long long>(c.imu_baud_changes),
                static_cast<unsigned long long>(c.can_frames_to_rover),
                static_cast<unsigned long long>(c.can_frames_from_rover));
    return kExitOk;
}

}  // namespace

int main(int argc, char** argv) { return Main(argc, argv); }
