#include "mission/cli.hpp"

#include <cstdio>
#include <cstring>

#include "mission/build_info.hpp"
#include "mission/check_hardware_command.hpp"
#include "mission/config_command.hpp"
#include "mission/export_dataset_command.hpp"
#include "mission/detect_command.hpp"
#include "mission/pcap_info_command.hpp"
#include "mission/plan_command.hpp"
#include "mission/posegraph_command.hpp"
#include "mission/replay_command.hpp"
#include "mission/run_command.hpp"
#include "mission/train_detector_command.hpp"

namespace forager::mission {

const std::vector<Subcommand>& Subcommands() {
    static const std::vector<Subcommand> kSubcommands = {
        {"run", "run [--hal sim|linux] [--config FILE] [--set KEY=VALUE]... [options]",
         "run the rover on the static schedule (sim world or real devices)", RunHelp(),
         RunCommand},
        {"replay", "replay RUN [-o DIR] [--quiet]",
         "replay a run's raw recording through the same stack into a new run folder",
         ReplayHelp(), ReplayCommand},
        {"config", "config [--config FILE] [--set KEY=VALUE]...",
         "check a configuration and print every parameter's effective value", ConfigHelp(),
         ConfigCommand},
        {"pcap-info", "pcap-info FILE.pcap",
         "what a Velodyne capture holds: model, return mode, packets, revolutions, rate, gaps",
         PcapInfoHelp(), PcapInfoCommand},
        {"posegraph", "posegraph IN [-o OUT] [--iterations N] [--robust-width W] [--init MODE]",
         "optimise a 2-D pose-graph file (g2o or TORO); print chi-square, iterations, seconds",
         PoseGraphHelp(), PoseGraphCommand},
        {"plan", "plan MAP --pitch-m P [--boundary FILE] -o DIR [options]",
         "coverage plan of a map (YAML+PGM, image, GeoJSON/WKT polygon): GeoJSON, PNG, metrics",
         PlanHelp(), PlanCommand},
        {"check-hardware", "check-hardware [--config FILE] [--set KEY=VALUE]... [--wait-s S]",
         "list what the linux backends find (lidar, IMU, CAN motors, cameras) and what is missing",
         CheckHardwareHelp(), CheckHardwareCommand},
        {"detect", "detect IMAGE... [--models DIR] -o DIR",
         "run the sample-detection cascade on image files; detections JSON and an overlay each",
         DetectHelp(), DetectCommand},
        {"train-detector", "train-detector DATASET_DIR -o MODELS_DIR",
         "train presence detection and the sample classifier from a labelled image folder",
         TrainDetectorHelp(), TrainDetectorCommand},
        {"export-dataset",
         "export-dataset -o DIR [--seed N] [--images-per-class N] [--background N] "
         "[--environments LIST]",
         "render labelled sample and background images per environment (detector data set)",
         ExportDatasetHelp(), ExportDatasetCommand},
    };
    return kSubcommands;
}

namespace {
void PrintUsage(std::FILE* out) {
    std::fprintf(out,
                 "usage: forager <command> [options]\n"
                 "       forager --help | --version\n\ncommands:\n");
    for (const auto& c : Subcommands()) {
        std::fprintf(out, "  %-16s %s\n", c.name.c_str(), c.summary.c_str());
    }
    std::fprintf(out, "\n'forager <command> --help' describes a command's options.\n");
}
}  // namespace

int RunCommandLine(int argc, char** argv) {
    if (argc < 2) {
        PrintUsage(stderr);
        return kExitUsage;
    }
    const std::string first = argv[1];
    if (first == "--help" || first == "-h" || first == "help") {
        PrintUsage(stdout);
        return kExitOk;
    }
    if (first == "--version") {
        std::printf("forager %s (%s)\n", BuildVersion(), BuildCommit());
        return kExitOk;
    }
    std::vector<std::string> args(argv + 2, argv + argc);
    for (const auto& c : Subcommands()) {
        if (c.name != first) continue;
        for (const auto& a : args) {
            if (a == "--help" || a == "-h") {
                std::printf("usage: forager %s\n\n%s\n%s", c.synopsis.c_str(), c.summary.c_str(),
                            c.help.c_str());
                return kExitOk;
            }
        }
        return c.main(args);
    }
    std::fprintf(stderr, "forager: unknown command '%s'\n\n", first.c_str());
    PrintUsage(stderr);
    return kExitUsage;
}

}  // namespace forager::mission
